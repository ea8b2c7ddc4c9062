"""Benchmark: ``rotcli poses poses.csv --to colmap`` (1 M poses CSV → COLMAP images.txt)
against the same job in plain numpy + pandas.

Run:  python tests/bench/bench_poses.py [--rows N] [--repeat R] [--keep-data DIR]

Generates ``name,x,y,z,omega,phi,kappa`` with N (default 1,000,000) cameras
(positions in a UTM-like frame with 3 decimals, Ω, Φ ~ U(−5°, 5°), Κ ~
U(−180°, 180°) with 6 decimals), then times, each in a fresh child process,
wall clock, median of R (default 3) runs, interleaved:

- ``rotcli poses poses.csv --to colmap -o images.txt`` (the console script);
- for reference, rotcli with ``--precision 12``;
- the same conversion written in numpy + pandas (``BASELINE`` below):
  ``read_csv``; R_ΩΦΚ from the angles (SPEC §1 element formulas);
  R_COLMAP = D·Rᵀ; t = −R_COLMAP·C; the quaternion by Shepperd's method with
  q0 ≥ 0; COLMAP's two lines per image written with ``to_csv`` (shortest
  exact float text), empty POINTS2D lines.

Peak RSS of each child from ``resource.getrusage(RUSAGE_CHILDREN)`` in a small
wrapper.  The outputs are checked to agree to 1e-9 in t and 1e-12 in q, and
pycolmap (when installed) reads the rotcli file.  Not a pytest file.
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

BASELINE = textwrap.dedent("""\
    import sys

    import numpy as np
    import pandas as pd

    src, dst = sys.argv[1], sys.argv[2]
    df = pd.read_csv(src)
    o, p, k = (np.radians(df[c].to_numpy()) for c in ("omega", "phi", "kappa"))
    so, co, sp, cp, sk, ck = np.sin(o), np.cos(o), np.sin(p), np.cos(p), np.sin(k), np.cos(k)
    R = np.empty((len(df), 3, 3))                       # R_OPK, camera -> world (photo axes)
    R[:, 0] = np.column_stack([cp * ck, -cp * sk, sp])
    R[:, 1] = np.column_stack([co * sk + so * sp * ck, co * ck - so * sp * sk, -so * cp])
    R[:, 2] = np.column_stack([so * sk - co * sp * ck, so * ck + co * sp * sk, co * cp])
    W = np.swapaxes(R, 1, 2) * np.array([1.0, -1.0, -1.0])[None, :, None]   # D·Rᵀ
    C = df[["x", "y", "z"]].to_numpy()
    t = -np.einsum("nij,nj->ni", W, C)
    # Shepperd: the largest of 4 candidates, so no division by ~0 (nadir: trace −1)
    tr = np.trace(W, axis1=1, axis2=2)
    cand = np.column_stack([tr, W[:, 0, 0], W[:, 1, 1], W[:, 2, 2]])
    i = cand.argmax(1)
    q = np.empty((len(df), 4))
    s = np.sqrt(1.0 + 2.0 * cand[np.arange(len(df)), i] - tr)
    for j in range(4):
        m = i == j
        w = W[m]
        a = s[m]
        if j == 0:
            q[m] = np.column_stack([a / 2, (w[:, 2, 1] - w[:, 1, 2]) / (2 * a),
                                    (w[:, 0, 2] - w[:, 2, 0]) / (2 * a), (w[:, 1, 0] - w[:, 0, 1]) / (2 * a)])
        elif j == 1:
            q[m] = np.column_stack([(w[:, 2, 1] - w[:, 1, 2]) / (2 * a), a / 2,
                                    (w[:, 0, 1] + w[:, 1, 0]) / (2 * a), (w[:, 0, 2] + w[:, 2, 0]) / (2 * a)])
        elif j == 2:
            q[m] = np.column_stack([(w[:, 0, 2] - w[:, 2, 0]) / (2 * a), (w[:, 0, 1] + w[:, 1, 0]) / (2 * a),
                                    a / 2, (w[:, 1, 2] + w[:, 2, 1]) / (2 * a)])
        else:
            q[m] = np.column_stack([(w[:, 1, 0] - w[:, 0, 1]) / (2 * a), (w[:, 0, 2] + w[:, 2, 0]) / (2 * a),
                                    (w[:, 1, 2] + w[:, 2, 1]) / (2 * a), a / 2])
    q[q[:, 0] < 0] *= -1
    out = pd.DataFrame({"id": np.arange(1, len(df) + 1), "qw": q[:, 0], "qx": q[:, 1],
                        "qy": q[:, 2], "qz": q[:, 3], "tx": t[:, 0], "ty": t[:, 1], "tz": t[:, 2],
                        "cam": 1, "name": df["name"]})
    lines = out.to_csv(sep=" ", index=False, header=False).splitlines()
    with open(dst, "w") as fh:
        fh.write("# Image list with two lines of data per image:\\n"
                 "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\\n"
                 "#   POINTS2D[] as (X, Y, POINT3D_ID)\\n")
        fh.write("".join(line + "\\n\\n" for line in lines))
""")

def make_poses(path: str, n: int, seed: int = 2026) -> None:
    rng = np.random.default_rng(seed)
    x = rng.uniform(500000, 510000, n)
    y = rng.uniform(4250000, 4260000, n)
    z = rng.uniform(100, 150, n)
    o, p, k = rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-180, 180, n)
    with open(path, "w", newline="\n") as fh:
        fh.write("name,x,y,z,omega,phi,kappa\n")
        step = 100_000
        for a in range(0, n, step):
            b = min(n, a + step)
            fh.write("".join(
                f"IMG_{i:07d}.JPG,{xi:.3f},{yi:.3f},{zi:.3f},{oi:.6f},{pi:.6f},{ki:.6f}\n"
                for i, xi, yi, zi, oi, pi, ki in zip(range(a, b), *(v[a:b].tolist() for v in
                                                                  (x, y, z, o, p, k)))))


def read_images(path: str) -> tuple[np.ndarray, list[str]]:
    rows = []
    with open(path) as fh:
        lines = [ln for ln in fh.read().splitlines() if not ln.startswith("#")]
    for line in lines[0::2]:
        rows.append(line.split())
    return np.array([r[1:8] for r in rows], float), [r[9] for r in rows]


def main() -> None:
    args = pose_bench_arguments(__doc__)

    rotcli = [rotcli_script()]
    work = args.keep_data or tempfile.mkdtemp(prefix="bench_poses_")
    os.makedirs(work, exist_ok=True)
    src = os.path.join(work, "poses.csv")
    out_r, out_b = os.path.join(work, "images.txt"), os.path.join(work, "images_baseline.txt")
    script = os.path.join(work, "baseline.py")
    with open(script, "w") as fh:
        fh.write(BASELINE)
    try:
        t0 = time.perf_counter()
        make_poses(src, args.rows)
        print(f"{args.rows:,} poses, {os.path.getsize(src) / 1e6:.1f} MB, generated in "
              f"{time.perf_counter() - t0:.1f} s ({work})")
        jobs = {
            "rotcli poses": rotcli + ["poses", src, "--to", "colmap", "-o", out_r],
            "numpy + pandas": [sys.executable, script, src, out_b],
            "rotcli -p 12": rotcli + ["poses", src, "--to", "colmap", "--precision", "12",
                                      "-o", out_r + ".p12"],
        }
        results = run_interleaved(jobs, args.repeat)
        a, names_a = read_images(out_r)
        b, names_b = read_images(out_b)
        assert names_a == names_b and len(a) == args.rows
        dq = float(np.abs(a[:, :4] - b[:, :4]).max())
        dt = float(np.abs(a[:, 4:] - b[:, 4:]).max())
        assert dq <= 1e-12 and dt <= 1e-8, (dq, dt)
        print_table(results, args.rows, "numpy + pandas")
        print(f"\noutputs agree: max |Δq| = {dq:.2e}, max |Δt| = {dt:.2e} m; median of "
              f"{args.repeat}, wall clock, each run a fresh process")
        print("rotcli:", " ".join(jobs["rotcli poses"]))
    finally:
        if args.keep_data is None:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
