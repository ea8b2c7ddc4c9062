"""Many files and a cluster: 64 CSV tiles with ``-j 2`` against one process, and a
dask LocalCluster against the local run (per file, and one big CSV in blocks).

Run:  python tests/bench/bench_many.py [--tiles 64] [--rows 50000] [--big-rows 4000000]

Tiles are ``id,x,y,z`` files (x ~ U(480000, 520000), y ~ U(4.2e6, 4.3e6), z ~ U(0, 500),
3 decimals).  Each run is ``rotcli transform TILES... --opk 1.2 -0.7 35.5
--translation -500000 -4250000 0 --precision 3 --out-dir OUT`` (or ``-o`` for the big
file) as a child process, timed wall-clock.  The LocalCluster has 2 worker processes of
1 thread (this machine has 2 cores), started before the timing.  Every cluster output is
compared byte for byte with the local one.  Not a pytest file.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

OPK = ["--opk", "1.2", "-0.7", "35.5", "--translation", "-500000", "-4250000", "0",
       "--precision", "3"]


def write_tile(path: str, rows: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.uniform(480000, 520000, rows)
    y = rng.uniform(4.2e6, 4.3e6, rows)
    z = rng.uniform(0, 500, rows)
    with open(path, "w") as fh:
        fh.write("id,x,y,z\n")
        for start in range(0, rows, 500_000):
            sl = slice(start, start + 500_000)
            fh.write("".join(f"P{i},{a:.3f},{b:.3f},{c:.3f}\n" for i, a, b, c in
                             zip(range(start, rows), x[sl], y[sl], z[sl])))


def timed(argv: list[str]) -> float:
    start = time.perf_counter()
    res = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if res.returncode != 0:
        raise SystemExit(f"failed: {' '.join(argv[:6])}...: {res.stderr}")
    return time.perf_counter() - start


def same_dirs(a: str, b: str) -> bool:
    names = sorted(os.listdir(a))
    return names == sorted(os.listdir(b)) and all(
        filecmp.cmp(os.path.join(a, n), os.path.join(b, n), shallow=False) for n in names)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--tiles", type=int, default=64)
    parser.add_argument("--rows", type=int, default=50_000)
    parser.add_argument("--big-rows", type=int, default=4_000_000)
    args = parser.parse_args()
    rotcli = [sys.executable, "-m", "rotcli", "transform"]
    with tempfile.TemporaryDirectory() as tmp:
        tiles = []
        for i in range(args.tiles):
            tiles.append(os.path.join(tmp, f"tile{i:03d}.csv"))
            write_tile(tiles[-1], args.rows, i)
        points = args.tiles * args.rows
        mb = sum(os.path.getsize(t) for t in tiles) / 1e6
        print(f"{args.tiles} tiles x {args.rows} points ({points / 1e6:.1f} M points, {mb:.0f} MB)")
        print(f"{'':44s} {'seconds':>8s} {'M points/s':>11s}")

        def show(name, seconds, n=points):
            print(f"{name:44s} {seconds:8.1f} {n / seconds / 1e6:11.2f}")

        show("-j 1 (one process)", timed(rotcli + tiles + OPK + ["--out-dir", tmp + "/j1",
                                                                "-j", "1"]))
        show("-j 2 (two worker processes)", timed(rotcli + tiles + OPK + ["--out-dir",
                                                                         tmp + "/j2", "-j", "2"]))
        print("   -j 2 output identical to -j 1:", same_dirs(tmp + "/j1", tmp + "/j2"))

        import distributed

        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=":0", silence_logs=50) as cluster:
            address = cluster.scheduler_address
            show("--scheduler LocalCluster (2 workers)", timed(
                rotcli + tiles + OPK + ["--out-dir", tmp + "/dask", "--scheduler", address]))
            print("   cluster output identical to -j 1:", same_dirs(tmp + "/j1", tmp + "/dask"))
            big = os.path.join(tmp, "big.csv")
            write_tile(big, args.big_rows, 99)
            print(f"one big CSV: {args.big_rows / 1e6:.0f} M points, "
                  f"{os.path.getsize(big) / 1e6:.0f} MB")
            show("local, one process (engine's 2 workers)",
                 timed(rotcli + [big] + OPK + ["-o", tmp + "/big_local.csv"]), args.big_rows)
            show("--scheduler LocalCluster, 64 MiB blocks",
                 timed(rotcli + [big] + OPK + ["-o", tmp + "/big_dask.csv", "--scheduler",
                                               address]), args.big_rows)
            print("   blocked output identical to local:",
                  filecmp.cmp(tmp + "/big_local.csv", tmp + "/big_dask.csv", shallow=False))


if __name__ == "__main__":
    main()
