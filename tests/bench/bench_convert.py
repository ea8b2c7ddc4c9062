"""Benchmark: ``rotcli convert poses.csv --from opk --to quat`` against pandas + scipy.

Run:  python tests/bench/bench_convert.py [--rows N] [--repeat R] [--keep-data DIR]

Generates ``image,omega,phi,kappa,time`` with N (default 1,000,000) camera poses
(Ω, Φ ~ U(−5°, 5°), Κ ~ U(−180°, 180°), 6 decimals as photogrammetry exports
write them, plus an image name and a timestamp text column), then times, each
in a fresh child process, wall clock, median of R (default 3) runs:

- ``rotcli convert poses.csv --from opk --to quat -o out.csv`` (the console script);
- for reference, rotcli with ``--precision 12`` (fixed decimals are formatted
  vectorised; the default shortest-exact text goes through Python's ``repr``);
- the same job written as a user would in pandas + scipy (``PANDAS_SCRIPT``
  below: read_csv, ``Rotation.from_euler('XYZ', degrees=True).as_quat(scalar_first=True)``
  with the sign made canonical (q0 ≥ 0), the quaternion put where the angles
  were, ``to_csv`` -- whose default float text is the shortest exact one, so full precision).

Peak RSS of each child comes from ``resource.getrusage(RUSAGE_CHILDREN)`` read
in a small wrapper process that runs only that child.  The outputs are checked
to agree to 1e-12 (and the passthrough columns to be identical).  Prints a table
with the ratio.  Not a pytest file (no ``test_`` prefix).
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import textwrap
import time

import numpy as np

from benchutil import pose_bench_arguments, print_table, rotcli_script, run_interleaved

PANDAS_SCRIPT = textwrap.dedent("""\
    import sys

    import pandas as pd
    from scipy.spatial.transform import Rotation

    src, dst = sys.argv[1], sys.argv[2]
    df = pd.read_csv(src)
    angles = ["omega", "phi", "kappa"]
    q = Rotation.from_euler("XYZ", df[angles].to_numpy(), degrees=True).as_quat(scalar_first=True)
    q[q[:, 0] < 0] *= -1                      # canonical sign: q0 >= 0
    at = df.columns.get_loc("omega")
    df = df.drop(columns=angles)
    for i, name in enumerate(["q0", "q1", "q2", "q3"]):
        df.insert(at + i, name, q[:, i])
    df.to_csv(dst, index=False)               # floats as the shortest exact text
""")

def make_poses(path: str, n: int, seed: int = 2026) -> None:
    rng = np.random.default_rng(seed)
    omega = rng.uniform(-5, 5, n)
    phi = rng.uniform(-5, 5, n)
    kappa = rng.uniform(-180, 180, n)
    with open(path, "w", newline="\n") as fh:
        fh.write("image,omega,phi,kappa,time\n")
        step = 100_000
        for a in range(0, n, step):
            b = min(n, a + step)
            fh.write("".join(
                f"IMG_{i:07d}.JPG,{o:.6f},{p:.6f},{k:.6f},2026-05-01T10:{(i // 60) % 60:02d}:"
                f"{i % 60:02d}Z\n"
                for i, o, p, k in zip(range(a, b), omega[a:b].tolist(), phi[a:b].tolist(),
                                      kappa[a:b].tolist())))


def read_output(path: str):
    import pandas as pd

    df = pd.read_csv(path, dtype={"image": str, "time": str})
    return df


def main() -> None:
    args = pose_bench_arguments(__doc__)

    rotcli_cmd = [rotcli_script()]
    work = args.keep_data or tempfile.mkdtemp(prefix="bench_convert_")
    os.makedirs(work, exist_ok=True)
    src = os.path.join(work, "poses.csv")
    out_r = os.path.join(work, "out.csv")
    out_p = os.path.join(work, "out_pandas.csv")
    script = os.path.join(work, "pandas_scipy.py")
    with open(script, "w") as fh:
        fh.write(PANDAS_SCRIPT)
    try:
        t0 = time.perf_counter()
        make_poses(src, args.rows)
        size = os.path.getsize(src) / 1e6
        print(f"{args.rows:,} poses, {size:.1f} MB, generated in {time.perf_counter() - t0:.1f} s "
              f"({work})")
        jobs = {
            "rotcli convert": rotcli_cmd + ["convert", src, "--from", "opk", "--to", "quat",
                                            "-o", out_r],
            "pandas + scipy": [sys.executable, script, src, out_p],
            # for reference: the same with 12 decimals (the engine's vectorised formatter)
            "rotcli -p 12": rotcli_cmd + ["convert", src, "--from", "opk", "--to", "quat",
                                          "--precision", "12", "-o", out_r + ".p12"],
        }
        results = run_interleaved(jobs, args.repeat)

        # the outputs must agree
        a, b = read_output(out_r), read_output(out_p)
        assert list(a.columns) == ["image", "q0", "q1", "q2", "q3", "time"], list(a.columns)
        assert list(a.columns) == list(b.columns), (list(a.columns), list(b.columns))
        assert len(a) == len(b) == args.rows
        assert (a["image"] == b["image"]).all() and (a["time"] == b["time"]).all()
        qa = a[["q0", "q1", "q2", "q3"]].to_numpy()
        qb = b[["q0", "q1", "q2", "q3"]].to_numpy()
        diff = float(np.abs(qa - qb).max())
        assert diff <= 1e-12, f"outputs differ by {diff}"
        q12 = read_output(out_r + ".p12")[["q0", "q1", "q2", "q3"]].to_numpy()
        diff12 = float(np.abs(q12 - qb).max())
        assert diff12 <= 5e-13 + 1e-15, f"--precision 12 output differs by {diff12}"
        with open(src, "rb") as f1, open(out_r, "rb") as f2:   # passthrough, byte for byte
            for la, lb in zip(f1, f2):
                fa, fb = la.split(b","), lb.split(b",")
                assert fa[0] == fb[0] and fa[4:] == fb[5:]

        print_table(results, args.rows, "pandas + scipy")
        print(f"\noutputs agree: max |Δq| = {diff:.2e} (≤ 1e-12; {diff12:.2e} with 12 decimals); "
              f"image and time columns "
              f"identical; median of {args.repeat}, wall clock, each run a fresh process")
        print("rotcli:", " ".join(jobs["rotcli convert"]))
    finally:
        if args.keep_data is None:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
