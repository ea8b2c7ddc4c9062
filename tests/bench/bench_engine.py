"""Benchmark of the point-file engine against polars (lazy), PROJ's cct and numpy.

Run:  python tests/bench/bench_engine.py [--big] [--rows N ...] [--repeat R]

Generates ``id,x,y,z`` files (x ~ U(480000, 520000), y ~ U(4.2e6, 4.3e6),
z ~ U(0, 500), 3 decimals) with 1 M rows (and 10 M with ``--big``) and applies
the forward affine ``X = T + R·x`` with ``R = R_x(1.2°)·R_y(-0.7°)·R_z(35.5°)``
and ``T = (-500000, -4250000, 0)``.  Every measured run is a child process,
wall clock including its start-up, best of R (default 1) rounds, in each of
which a job and its baselines run in turn (this machine has slow spells that
must hit them alike); peak RSS from ``os.wait4``; each run writes a file that
does not exist yet; with
``PYTHONDONTWRITEBYTECODE`` set, children get a bytecode cache (as an installed
rotcli has its .pyc files).  Jobs, each side by side with its baseline in the same run:

- ``--precision 6``: ``rotcli transform pts.csv --opk 1.2 -0.7 35.5 --translation
  -500000 -4250000 0 --precision 6 -o out.csv`` (compiled engine, then
  ``ROTCLI_ENGINE=numpy``) against polars lazy (``scan_csv`` → ``with_columns``
  → ``sink_csv(float_precision=6)``, the same products and sums);
- lossless (no ``--precision``) against polars lazy with its default float output;
- ``--precision 3`` against ``cct -d 3 +proj=affine …`` and numpy
  ``loadtxt``/``savetxt`` (1 M only unless ``--numpy-big``).

Checks: rotcli's compiled and numpy engines write the same bytes; rotcli's
numbers agree with cct's (3 decimals) and polars' (6 decimals) within the last
decimal (they round their own floats).  Not a pytest file (no ``test_`` prefix).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchutil import rotcli_script

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def rotation() -> np.ndarray:
    a, b, c = np.radians([1.2, -0.7, 35.5])
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rx @ ry @ rz


T = np.array([-500000.0, -4250000.0, 0.0])

CHILD_PRELUDE = f"""
import sys, time, numpy as np
sys.path.insert(0, {ROOT!r})
a, b, c = np.radians([1.2, -0.7, 35.5])
rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
R = rx @ ry @ rz
T = np.array([-500000.0, -4250000.0, 0.0])
RT = R.T.copy()
def affine(v):
    return v @ RT + T
src, dst = sys.argv[1], sys.argv[2]
t0 = time.perf_counter()
"""

CHILDREN = {
    "rotcli": """
from rotcli.io import process_points, PointFileOptions
process_points(src, dst, affine, options=PointFileOptions(precision=3))
""",
    "numpy loadtxt/savetxt": """
v = np.loadtxt(src, delimiter=",", skiprows=1, usecols=(1, 2, 3))
np.savetxt(dst, affine(v), fmt="%.3f", delimiter=",")
""",
    "polars": """
import polars as pl
df = pl.read_csv(src)
xyz = affine(df.select(["x", "y", "z"]).to_numpy())
df.with_columns(x=pl.Series(xyz[:, 0]), y=pl.Series(xyz[:, 1]), z=pl.Series(xyz[:, 2])) \\
  .write_csv(dst, float_precision=3)
""",
}


def generate(path_csv: str, path_ws: str, n: int, seed: int = 42) -> None:
    """Write the benchmark file (and the same points as whitespace columns for cct)."""
    rng = np.random.default_rng(seed)
    with open(path_csv, "w") as f, open(path_ws, "w") as g:
        f.write("id,x,y,z\n")
        step = 1_000_000
        for s in range(0, n, step):
            m = min(step, n - s)
            x = rng.uniform(480000, 520000, m)
            y = rng.uniform(4.2e6, 4.3e6, m)
            z = rng.uniform(0, 500, m)
            xs = [f"{a:.3f}" for a in x.tolist()]
            ys = [f"{a:.3f}" for a in y.tolist()]
            zs = [f"{a:.3f}" for a in z.tolist()]
            f.write("".join(f"P{i},{a},{b},{c}\n" for i, a, b, c in zip(range(s, s + m), xs, ys, zs)))
            g.write("".join(f"{a} {b} {c}\n" for a, b, c in zip(xs, ys, zs)))


def run_child(argv: list[str]) -> tuple[float, float, str]:
    """(seconds, peak RSS MB, stdout) of one child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out = proc.stdout.read()
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    elapsed = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise RuntimeError(f"{argv[0]} failed: {err.decode()[-2000:]}")
    return elapsed, usage.ru_maxrss / 1024, out.decode()


def python_child(code: str, src: str, dst: str) -> tuple[float, float]:
    script = CHILD_PRELUDE + code + "\nprint(time.perf_counter() - t0)\n"
    _, rss, out = run_child([sys.executable, "-c", script, src, dst])
    return float(out.strip().splitlines()[-1]), rss   # time inside the child, without start-up


def cct_child(src_ws: str, dst: str) -> tuple[float, float]:
    r = rotation()
    args = ["cct", "-d", "3", "+proj=affine"]
    args += [f"+{k}off={float(t)!r}" for k, t in zip("xyz", T)]
    args += [f"+s{i + 1}{j + 1}={float(r[i, j])!r}" for i in range(3) for j in range(3)]
    shell = " ".join(args) + f" < {src_ws} > {fresh(dst)}"
    secs, rss, _ = run_child(["/bin/sh", "-c", "exec " + shell])
    return secs, rss


def compare_with_cct(rot_out: str, cct_out: str) -> tuple[int, int, float]:
    """(values compared, values whose text differs, max |difference|)."""
    differ = total = 0
    worst = 0.0
    with open(rot_out) as f, open(cct_out) as g:
        next(f)  # header
        for a, b in zip(f, g):
            ra = a.rstrip("\n").split(",")[1:4]
            rb = b.split()[:3]
            for u, v in zip(ra, rb):
                total += 1
                if u != v:
                    differ += 1
                    worst = max(worst, abs(float(u) - float(v)))
    return total, differ, worst


def profile(src: str, dst: str) -> list[tuple[str, float]]:
    """Wall time of rotcli's stages, by wrapping the engine's internal functions."""
    sys.path.insert(0, ROOT)
    import rotcli.io.layout as lay
    import rotcli.io.numtext as nt
    import rotcli.io.vectorized as eng
    from rotcli.io import PointFileOptions, process_points

    times: dict[str, float] = {}

    def timed(name, fn):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                times[name] = times.get(name, 0.0) + time.perf_counter() - t0
        return wrapper

    saved = (eng.parse_spans, eng.format_matrix, eng.assemble_rows, eng.gather,
             lay.Reader.read, eng.NumpyPath.parse, eng.NumpyRows.rewrite)
    r = rotation()
    rt = r.T.copy()
    eng.parse_spans = timed("parse", nt.parse_spans)
    eng.format_matrix = timed("format", nt.format_matrix)
    eng.assemble_rows = timed("assemble output", saved[2])
    eng.gather = timed("assemble output", saved[3])
    lay.Reader.read = timed("read", saved[4])
    eng.NumpyPath.parse = timed("chunk total", saved[5])
    eng.NumpyRows.rewrite = timed("chunk total", saved[6])

    class TimedOut:
        def __init__(self, fh):
            self.fh = fh

        def write(self, b):
            t0 = time.perf_counter()
            n = self.fh.write(b)
            times["write"] = times.get("write", 0.0) + time.perf_counter() - t0
            return n

    tf = timed("transform", lambda v: v @ rt + T)
    t0 = time.perf_counter()
    try:
        with open(dst, "wb") as fh:
            # one thread, so that the stage times add up to the total
            process_points(src, TimedOut(fh), tf, options=PointFileOptions(precision=3),
                           _workers=0, _path="numpy")
    finally:
        (eng.parse_spans, eng.format_matrix, eng.assemble_rows, eng.gather,
         lay.Reader.read, eng.NumpyPath.parse, eng.NumpyRows.rewrite) = saved
    total = time.perf_counter() - t0
    chunk = times.pop("chunk total", 0.0)
    inner = sum(times.get(k, 0.0) for k in ("parse", "format", "assemble output", "transform"))
    times["split lines/fields, chunk glue"] = chunk - inner
    times["prologue, chunking, line count"] = (total - chunk - times.get("read", 0)
                                                - times.get("write", 0))
    return [(k, v) for k, v in times.items()] + [("total", total)]


POLARS_LAZY = """
import polars as pl
x, y, z = pl.col("x"), pl.col("y"), pl.col("z")
cols = {}
for i, name in enumerate("xyz"):
    r = R[i].tolist()
    cols[name] = ((x * r[0] + y * r[1]) + z * r[2]) + float(T[i])
lf = pl.scan_csv(src).with_columns(**cols)
if PRECISION is None:
    lf.sink_csv(dst)
else:
    lf.sink_csv(dst, float_precision=PRECISION)
"""


def fresh(path: str) -> str:
    """Remove an earlier run's output: replacing a big file costs the writer ~0.1 s on
    ext4 (freeing the old file), which would hit whichever tool ran second."""
    if os.path.exists(path):
        os.remove(path)
    return path


def cli_argv(src: str, dst: str, precision: int | None) -> list[str]:
    rotcli = rotcli_script()
    argv = [rotcli, "transform", src, "--opk", "1.2", "-0.7", "35.5", "--translation",
            "-500000", "-4250000", "0", "-o", fresh(dst)]
    return argv + (["--precision", str(precision)] if precision is not None else [])


def best_interleaved(fns, repeat: int) -> list[tuple[float, float]]:
    """The best (seconds, peak MB) of each of ``fns`` over ``repeat`` rounds, each round
    running every one in turn (in reverse order every other round): this machine has
    slow spells of tens of seconds, which must hit a job and its baseline alike."""
    runs: list[list] = [[] for _ in fns]
    for r in range(repeat):
        for i in (range(len(fns)) if r % 2 == 0 else reversed(range(len(fns)))):
            runs[i].append(fns[i]())
    return [min(rs, key=lambda x: x[0]) for rs in runs]


CHILD_ENV = dict(os.environ)   # main() gives the children a bytecode cache if need be


def timed_child(argv, env=None) -> tuple[float, float]:
    """(wall seconds incl. start-up, peak RSS MB) of one child."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            env=CHILD_ENV if env is None else env)
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    secs = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status):
        raise RuntimeError(f"{argv[:3]} failed: {err.decode()[-2000:]}")
    return secs, usage.ru_maxrss / 1024


def polars_child(src: str, dst: str, precision: int | None) -> tuple[float, float]:
    script = CHILD_PRELUDE.replace("t0 = time.perf_counter()\n", "") + \
        f"PRECISION = {precision!r}\n" + POLARS_LAZY
    return timed_child([sys.executable, "-c", script, src, fresh(dst)])


def compare_columns(a_path: str, b_path: str) -> tuple[int, int, float]:
    """(values, texts that differ, max |difference|) of the x,y,z of two CSV outputs."""
    differ = total = 0
    worst = 0.0
    with open(a_path) as f, open(b_path) as g:
        next(f), next(g)
        for a, b in zip(f, g):
            for u, v in zip(a.rstrip("\n").split(",")[1:4], b.rstrip("\n").split(",")[1:4]):
                total += 1
                if u != v:
                    differ += 1
                    worst = max(worst, abs(float(u) - float(v)))
    return total, differ, worst


def same_bytes(a: str, b: str) -> bool:
    with open(a, "rb") as f, open(b, "rb") as g:
        while True:
            x, y = f.read(1 << 20), g.read(1 << 20)
            if x != y:
                return False
            if not x:
                return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", action="store_true", help="also 10 M points")
    ap.add_argument("--rows", type=int, nargs="*", help="row counts (default 1e6 [1e7])")
    ap.add_argument("--repeat", type=int, default=1,
                    help="rounds (in each, a job and its baselines run in turn; the best is kept)")
    ap.add_argument("--numpy-big", action="store_true", help="numpy loadtxt/savetxt at 10 M too")
    ap.add_argument("--keep", help="directory for the files (default: a temporary one)")
    ap.add_argument("--generate", nargs=3, metavar=("CSV", "XYZ", "N"), help=argparse.SUPPRESS)
    ap.add_argument("--profile", nargs=2, metavar=("CSV", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.generate:
        generate(args.generate[0], args.generate[1], int(args.generate[2]))
        return
    if args.profile:
        rows = profile(*args.profile)
        total = rows[-1][1]
        for k, v in rows:
            print(f"  {k:34s} {v:7.3f} s {100 * v / total:5.1f} %")
        return
    sizes = args.rows or ([1_000_000, 10_000_000] if args.big else [1_000_000])
    tmp = args.keep or tempfile.mkdtemp(prefix="rotcli-bench-")
    have_cct = shutil.which("cct") is not None
    try:
        import polars  # noqa: F401
        have_polars = True
    except ImportError:
        have_polars = False
    if CHILD_ENV.pop("PYTHONDONTWRITEBYTECODE", None):
        # as an installed rotcli runs: pip writes its .pyc (numpy's and polars' are there)
        CHILD_ENV["PYTHONPYCACHEPREFIX"] = os.path.join(tmp, "pycache")
        print("PYTHONDONTWRITEBYTECODE is set here: the children run with a bytecode cache "
              "(PYTHONPYCACHEPREFIX), as an installed rotcli does")
    numpy_env = dict(CHILD_ENV, ROTCLI_ENGINE="numpy")
    engine = subprocess.run([rotcli_script(), "--version"], capture_output=True, env=CHILD_ENV,
                            text=True).stdout.splitlines()[1]
    print(f"rotcli {engine}; {os.cpu_count()} CPUs; best of {args.repeat} interleaved rounds")
    try:
        for n in sizes:
            src = os.path.join(tmp, f"pts{n}.csv")
            ws = os.path.join(tmp, f"pts{n}.xyz")
            if not os.path.exists(src):
                print(f"generating {n:,} points ...", flush=True)
                # in a child, so that this process stays small: a child's peak RSS
                # can include the parent's pages it was forked from
                subprocess.run([sys.executable, __file__, "--generate", src, ws, str(n)], check=True)
            warm = os.path.join(tmp, "warm.csv")
            with open(warm, "w") as f:
                f.write("id,x,y,z\nP,1,2,3\n")
            for prec in (None, 6):   # the bytecode cache filled before anything is timed
                for env in (CHILD_ENV, numpy_env):
                    timed_child(cli_argv(warm, warm + ".out", prec), env)
            mb = os.path.getsize(src) / 1e6
            print(f"\n== {n:,} points ({mb:.0f} MB) ==")
            print(f"{'job':44s} {'M pts/s':>8s} {'seconds':>8s} {'peak MB':>8s} {'ratio':>7s}")
            out = {k: os.path.join(tmp, f"out_{k}.csv") for k in
                   ("c6", "n6", "p6", "cl", "nl", "pl", "c3", "cct", "np3")}

            def row(label, secs_rss, base=None):
                secs, rss = secs_rss
                ratio = f"{base / secs:6.2f}x" if base else ""
                print(f"{label:44s} {n / secs / 1e6:8.2f} {secs:8.2f} {rss:8.0f} {ratio:>7s}",
                      flush=True)
                return secs

            for prec, tag in ((6, "6"), (None, "l")):
                what = f"--precision {prec}" if prec is not None else "lossless"
                jobs = [lambda: timed_child(cli_argv(src, out["c" + tag], prec)),
                        lambda: timed_child(cli_argv(src, out["n" + tag], prec), numpy_env)]
                if have_polars:
                    jobs.append(lambda: polars_child(src, out["p" + tag], prec))
                compiled, numpy_engine, *polars = best_interleaved(jobs, args.repeat)
                base = None
                if have_polars:
                    base = row(f"polars lazy ({'float_precision=6' if prec else 'default floats'})",
                               polars[0])
                row(f"rotcli transform {what} (compiled)", compiled, base)
                row(f"rotcli transform {what} (numpy engine)", numpy_engine, base)
                assert same_bytes(out["c" + tag], out["n" + tag]), "the engines disagree"
                if have_polars and prec is not None:
                    total, differ, worst = compare_columns(out["c" + tag], out["p" + tag])
                    print(f"  rotcli vs polars: {total:,} values, {differ:,} texts differ "
                          f"(max |diff| {worst:.2g})")
                    assert worst <= 1.0001e-6, "rotcli and polars disagree beyond the last decimal"
            jobs = [lambda: timed_child(cli_argv(src, out["c3"], 3))]
            if have_cct:
                jobs.append(lambda: cct_child(ws, out["cct"]))
            rotcli3, *cct = best_interleaved(jobs, args.repeat)
            base = row("cct -d 3 (PROJ)", cct[0]) if have_cct else None
            c3 = row("rotcli transform --precision 3 (compiled)", rotcli3, base)
            if have_cct:
                total, differ, worst = compare_with_cct(out["c3"], out["cct"])
                print(f"  rotcli vs cct: {total:,} values, {differ:,} texts differ "
                      f"(max |diff| {worst:.3f}; cct rounds its own float result)")
                assert worst <= 0.0010001, "rotcli and cct disagree beyond the last decimal"
            if n <= 1_000_000 or args.numpy_big:
                secs, rss = python_child(CHILDREN["numpy loadtxt/savetxt"], src, out["np3"])
                print(f"{'numpy loadtxt/savetxt %.3f (in-process time)':44s} {n / secs / 1e6:8.2f} "
                      f"{secs:8.2f} {rss:8.0f} {secs / c3:6.2f}x")
            for path in out.values():
                if os.path.exists(path):
                    os.remove(path)
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
