"""LAS/LAZ test files made by laspy itself (the format's own client)."""

import numpy as np



def make_las(path, *, n=500, version="1.2", point_format=3, crs="EPSG:32633", extra=True,
             seed=0, offsets=(500000.0, 4200000.0, 0.0), scales=(0.001, 0.001, 0.001),
             origin=(500000.0, 4200000.0, 100.0), size=1000.0):
    import laspy as lp
    import pyproj

    rng = np.random.default_rng(seed)
    header = lp.LasHeader(point_format=point_format, version=version)
    header.scales = np.array(scales)
    header.offsets = np.array(offsets)
    if extra:
        header.add_extra_dim(lp.ExtraBytesParams(name="refl", type=np.float32))
    if crs:
        header.add_crs(pyproj.CRS(crs))
    las = lp.LasData(header)
    las.x = origin[0] + rng.uniform(0, size, n)
    las.y = origin[1] + rng.uniform(0, size, n)
    las.z = origin[2] + rng.uniform(0, 100, n)
    las.intensity = rng.integers(0, 65535, n)
    las.return_number = rng.integers(1, 3, n)
    las.number_of_returns = np.full(n, 2)
    las.classification = rng.integers(0, 20, n)
    if "gps_time" in las.point_format.dimension_names:
        las.gps_time = rng.uniform(0, 1e6, n)
    if extra:
        las.refl = rng.random(n).astype(np.float32)
    las.write(str(path))
    return path


def xyz(las) -> np.ndarray:
    """float64 coordinates from the scaled integers, computed here (not by laspy's views)."""
    ints = np.stack([las.X, las.Y, las.Z], axis=1).astype(np.float64)
    return ints * np.asarray(las.header.scales) + np.asarray(las.header.offsets)
