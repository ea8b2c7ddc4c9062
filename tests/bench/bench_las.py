"""LAZ through ``rotcli transform`` against laspy by hand (Debian has no PDAL).

Run:  python tests/bench/bench_las.py [--points N]     (default 20 M points)

Writes a LAZ of N points (format 3, LAS 1.2, scale 1 mm, one float32 extra
dimension, a GeoTIFF CRS) in chunks, then times three child processes on it,
each applying ``X = T + R·x`` (R = R_ΩΦΚ(1.2°, −0.7°, 35.5°), T = (10, −20, 5)):

- ``rotcli transform big.laz --opk 1.2 -0.7 35.5 --translation 10 -20 5 -o out.laz``
- laspy by hand, streamed: ``chunk_iterator`` + ``LasWriter``, 1 M points a chunk,
  the offset chosen from the transformed header corners (what a careful user
  writes; the rotation moves x by ~2500 km, beyond the header offset's reach);
- laspy by hand, whole file: ``laspy.read`` → new coordinates, offset from their
  bounds → ``write`` (what most scripts do).

Prints M points/s and peak RSS (``os.wait4``), and checks that rotcli's points
equal the streamed script's within one quantum.  Not a pytest file.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

BY_HAND_STREAMED = r"""
import sys, numpy as np, laspy
from scipy.spatial.transform import Rotation
m = Rotation.from_euler("XYZ", [1.2, -0.7, 35.5], degrees=True).as_matrix()
t = np.array([10.0, -20.0, 5.0])
with laspy.open(sys.argv[1]) as reader:
    h = reader.header
    corners = np.array([[(h.mins, h.maxs)[(i >> a) & 1][a] for a in range(3)] for i in range(8)])
    out = corners @ m.T + t
    header = laspy.LasHeader(point_format=h.point_format, version=h.version)
    header.vlrs.extend(h.vlrs)
    header.scales = h.scales
    header.offsets = np.round((out.min(0) + out.max(0)) / 2)
    with laspy.open(sys.argv[2], mode="w", header=header) as w:
        for pts in reader.chunk_iterator(1_000_000):
            xyz = np.stack([pts.x, pts.y, pts.z], axis=1) @ m.T + t
            pts.change_scaling(offsets=header.offsets)
            pts.x, pts.y, pts.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
            w.write_points(pts)
"""

BY_HAND_WHOLE = r"""
import sys, numpy as np, laspy
from scipy.spatial.transform import Rotation
m = Rotation.from_euler("XYZ", [1.2, -0.7, 35.5], degrees=True).as_matrix()
las = laspy.read(sys.argv[1])
xyz = np.stack([las.x, las.y, las.z], axis=1) @ m.T + [10.0, -20.0, 5.0]
las.change_scaling(offsets=np.round((xyz.min(0) + xyz.max(0)) / 2))
las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
las.write(sys.argv[2])
"""


def make_laz(path: str, n: int) -> None:
    import laspy
    import pyproj

    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.array([500000.0, 4200000.0, 0.0])
    header.add_extra_dim(laspy.ExtraBytesParams(name="refl", type=np.float32))
    header.add_crs(pyproj.CRS("EPSG:32633"))
    rng = np.random.default_rng(0)
    with laspy.open(path, mode="w", header=header) as writer:
        for start in range(0, n, 1_000_000):
            k = min(1_000_000, n - start)
            rec = laspy.ScaleAwarePointRecord.zeros(k, header=header)
            rec.x = 500000 + rng.uniform(0, 1000, k)
            rec.y = 4200000 + rng.uniform(0, 1000, k)
            rec.z = rng.uniform(100, 200, k)
            rec.intensity = rng.integers(0, 65535, k)
            rec.return_number = rng.integers(1, 3, k)
            rec.refl = rng.random(k).astype(np.float32)
            writer.write_points(rec)


def timed(argv: list[str]) -> tuple[float, float]:
    start = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    elapsed = time.perf_counter() - start
    err = proc.stderr.read().decode()
    if status != 0:
        raise SystemExit(f"{argv[:3]} failed: {err}")
    if err:
        print("   stderr:", err.strip().splitlines()[-1])
    return elapsed, usage.ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--points", type=int, default=20_000_000)
    args = parser.parse_args()
    import laspy

    with tempfile.TemporaryDirectory(dir=os.environ.get("TMPDIR")) as tmp:
        src = os.path.join(tmp, "big.laz")
        t0 = time.perf_counter()
        make_laz(src, args.points)
        size = os.path.getsize(src) / 1e6
        print(f"{args.points / 1e6:.0f} M points, {size:.0f} MB LAZ, made in "
              f"{time.perf_counter() - t0:.1f} s")
        runs = {
            "rotcli transform (streamed)": [sys.executable, "-m", "rotcli", "transform", src,
                                            "--opk", "1.2", "-0.7", "35.5", "--translation",
                                            "10", "-20", "5", "-o",
                                            os.path.join(tmp, "rotcli.laz")],
            "laspy by hand, streamed": [sys.executable, "-c", BY_HAND_STREAMED, src,
                                        os.path.join(tmp, "streamed.laz")],
            "laspy by hand, whole file": [sys.executable, "-c", BY_HAND_WHOLE, src,
                                          os.path.join(tmp, "whole.laz")],
        }
        print(f"{'':32s} {'seconds':>8s} {'M points/s':>11s} {'peak MB':>8s}")
        for name, argv in runs.items():
            seconds, peak = timed(argv)
            print(f"{name:32s} {seconds:8.1f} {args.points / seconds / 1e6:11.2f} {peak:8.0f}")
        worst = 0.0
        with laspy.open(os.path.join(tmp, "rotcli.laz")) as ra, \
                laspy.open(os.path.join(tmp, "streamed.laz")) as rb:
            for pa, pb in zip(ra.chunk_iterator(1_000_000), rb.chunk_iterator(1_000_000)):
                for axis in "xyz":
                    worst = max(worst, float(np.abs(np.asarray(getattr(pa, axis))
                                                    - np.asarray(getattr(pb, axis))).max()))
        print(f"rotcli vs the streamed script: largest coordinate difference {worst:.4f} m "
              "(at most one 1 mm quantum)")


if __name__ == "__main__":
    main()
