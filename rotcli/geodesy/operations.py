"""Which PROJ operation moves points between two CRSs, and where a CRS may be used.

PROJ knows, for a pair of CRSs, a list of coordinate operations sorted best first
(for an area: by the area they cover, then by accuracy).  When the best needs a
grid that is not installed (a geoid model, a datum shift grid) PROJ silently
falls back to the next one, often a *ballpark* operation: `reproject --to-crs
EPSG:32632+5773` from EPSG:4979 without the EGM96 grid keeps ellipsoidal
heights, some 40 m off.  This module asks pyproj's own list
(:class:`pyproj.transformer.TransformerGroup`: ``best_available``, the
operations' accuracy and grids) so that callers can refuse, or report, the
fallback.

Conventions
-----------
- The operation is judged for the *area of the points* (their bounding box in
  geographic degrees, widened to whole tenths of a degree), as PROJ itself
  picks, per point, the most accurate operation whose area contains it.  With
  no points (or none finite), for the whole area of use of the CRSs.
- Best = the first operation of PROJ's sorted list for that area; when it is
  not instantiable (a grid missing, and PROJ's network off), the operation
  PROJ falls back to is the first instantiable one.
- ``pyproj.Transformer.from_crs(..., only_best=True)`` (pyproj >= 3.5) was
  tried on pyproj 3.7.2 / PROJ 9.5.1: it does *not* raise when the EGM96 grid
  is missing (it returns the ballpark result), so rotcli does not rely on it.
- PROJ's network is never switched on here; with ``PROJ_NETWORK=ON`` grids on
  the CDN count as available (PROJ downloads them when used).
- Area of use: :attr:`pyproj.CRS.area_of_use` (west, south, east, north in
  degrees; west > east crosses the antimeridian); a CRS without one (a PROJ
  string) is never "outside".  Points are compared in geographic degrees of
  the CRS's own datum (the few metres between datums do not matter here).

Glossary
--------
lonlat
    Array (N, 2) of longitude, latitude in degrees (NaN where unknown).
bounds
    ``(west, south, east, north)`` in degrees.
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import pyproj
from pyproj.exceptions import ProjError
from pyproj.transformer import AreaOfInterest, TransformerGroup

from rotcli.errors import DataError
from rotcli.record import record

__all__ = [
    "Operation",
    "OperationNotBestError",
    "operation_for",
    "require_best",
    "geographic",
    "area_bounds",
    "outside_area",
    "bounds_text",
    "proj_versions",
    "network_enabled",
]

#: Resolution (degrees) of the area of interest an operation is judged for.
_AOI_STEP = 0.1


@record(frozen=True)
class Operation:
    """The operation PROJ uses between two CRSs for an area, and whether it is the best.

    Examples
    --------
    >>> op = operation_for("EPSG:4326", "EPSG:32633")
    >>> op.best, op.name
    (True, 'axis order change (2D) + UTM zone 33N')
    >>> op.describe()
    "'axis order change (2D) + UTM zone 33N' (accuracy 0 m)"
    """

    name: str                         #: the operation used (first instantiable)
    accuracy: float | None            #: metres; None when PROJ does not know it
    best: bool                        #: it is the best PROJ knows for the pair and area
    source: str                       #: names of the two CRSs, for messages
    target: str
    best_name: str | None = None      #: the best operation, when not available
    best_accuracy: float | None = None
    missing_grids: tuple[str, ...] = ()   #: grids the best operation lacks

    def describe(self) -> str:
        return f"{self.name!r} ({_accuracy_text(self.accuracy)})"

    def describe_best(self) -> str:
        return f"{self.best_name!r} ({_accuracy_text(self.best_accuracy)})"


class OperationNotBestError(DataError):
    """The best operation between two CRSs is not available (a grid is missing)."""

    def __init__(self, message: str, *, operation: Operation, **where):
        super().__init__(message, **where)
        self.operation = operation

    def __reduce__(self):
        return (_rebuild, (self.message, self.operation, self.__dict__))


def _rebuild(message, operation, state):
    err = OperationNotBestError(message, operation=operation)
    err.__dict__.update(state)
    return err


def _accuracy_text(acc: float | None) -> str:
    return "accuracy unknown" if acc is None else f"accuracy {acc:g} m"


def _acc(value) -> float | None:
    return None if value is None or value < 0 else float(value)


def _grid_help(grids: tuple[str, ...]) -> str:
    files = " ".join(f"--file {g}" for g in grids)
    return (f"install {'it' if len(grids) == 1 else 'them'} with `pyproj sync {files}` "
            f"(or PROJ's `projsync {files}`), or let PROJ download "
            f"{'it' if len(grids) == 1 else 'them'} with PROJ_NETWORK=ON")


@functools.lru_cache(maxsize=128)
def _group_operation(src: pyproj.CRS, dst: pyproj.CRS, aoi) -> Operation | None:
    area = AreaOfInterest(*aoi) if aoi is not None else None
    with warnings.catch_warnings():
        # pyproj warns "Best transformation is not available"; we report it ourselves
        warnings.simplefilter("ignore")
        group = TransformerGroup(src, dst, always_xy=True, area_of_interest=area)
    if not group.transformers:
        return None   # nothing instantiable: Transformer.from_crs reports it
    used = group.transformers[0]
    names = dict(source=src.name, target=dst.name)
    if group.best_available:
        return Operation(used.description, _acc(used.accuracy), True, **names)
    best = group.unavailable_operations[0]
    missing = tuple(g.short_name for g in best.grids if not g.available)
    return Operation(used.description, _acc(used.accuracy), False, **names,
                     best_name=best.name, best_accuracy=_acc(best.accuracy),
                     missing_grids=missing)


def _area_of_interest(lonlat) -> tuple[float, float, float, float] | None:
    if lonlat is None:
        return None
    ll = np.asarray(lonlat, dtype=np.float64).reshape(-1, 2)
    ok = np.all(np.isfinite(ll), axis=1) & (np.abs(ll[:, 1]) <= 90.0)
    if not ok.any():
        return None
    lon, lat = _wrap_lon(ll[ok, 0]), ll[ok, 1]
    step = _AOI_STEP
    west, east = math.floor(lon.min() / step) * step, math.ceil(lon.max() / step) * step
    south, north = math.floor(lat.min() / step) * step, math.ceil(lat.max() / step) * step
    west, east = max(west, -180.0), min(east, 180.0)
    south, north = max(south, -90.0), min(north, 90.0)
    # rounded so that nearby chunks of one file share a cache entry
    return tuple(round(v, 6) for v in (west, south, east, north))


def operation_for(from_crs, to_crs, lonlat=None) -> Operation | None:
    """The operation PROJ uses from ``from_crs`` to ``to_crs`` for points at ``lonlat``.

    Parameters
    ----------
    from_crs, to_crs : pyproj.CRS or str
    lonlat : array_like (N, 2), optional
        Where the points are (degrees); their bounding box is the area of interest.

    Returns
    -------
    Operation, or None when PROJ has no instantiable operation at all.

    Examples
    --------
    >>> op = operation_for("EPSG:4326", "EPSG:32633", [[15.0, 45.0]])
    >>> op.best, op.accuracy
    (True, 0.0)
    """
    from rotcli.geodesy.crs import parse_crs

    src = parse_crs(from_crs, option="--from-crs")
    dst = parse_crs(to_crs, option="--to-crs")
    try:
        return _group_operation(src, dst, _area_of_interest(lonlat))
    except ProjError:
        return None


def require_best(op: Operation | None) -> None:
    """Raise :class:`OperationNotBestError` when ``op`` is not the best operation.

    The message names the missing grid(s) and how to get them; it is neutral
    (the CLI adds the option that accepts the fallback).

    Examples
    --------
    >>> require_best(operation_for("EPSG:4326", "EPSG:32633"))   # nothing to say
    """
    if op is None or op.best:
        return
    grids = op.missing_grids
    need = (f"needs the grid{'s' if len(grids) != 1 else ''} {', '.join(grids)}, which "
            f"{'is' if len(grids) == 1 else 'are'} not installed" if grids
            else "is not available")
    how = f"; {_grid_help(grids)}" if grids else ""
    raise OperationNotBestError(
        f"from {op.source!r} to {op.target!r} the best operation PROJ knows, "
        f"{op.describe_best()}, {need}; PROJ would fall back to {op.describe()}{how}",
        operation=op)


# ------------------------------------------------------------------ areas of use
def _horizontal(crs: pyproj.CRS) -> pyproj.CRS:
    if crs.is_compound and crs.sub_crs_list:
        return crs.sub_crs_list[0]
    return crs


@functools.lru_cache(maxsize=64)
def _to_geographic(crs: pyproj.CRS):
    """(transformer or None for a geographic CRS, dims read) to lon/lat of crs's datum."""
    horiz = _horizontal(crs)
    if horiz.is_geographic:
        return None, 2
    geodetic = horiz.geodetic_crs
    if geodetic is None:
        return False, 0   # engineering, vertical...: no geographic position
    if horiz.is_geocentric:   # its geodetic_crs is itself: lon/lat/h on its own datum
        from pyproj.crs import GeographicCRS
        from pyproj.crs.coordinate_system import Ellipsoidal3DCS

        target = GeographicCRS(datum=horiz.datum, ellipsoidal_cs=Ellipsoidal3DCS())
        return pyproj.Transformer.from_crs(horiz, target, always_xy=True), 3
    return pyproj.Transformer.from_crs(horiz, geodetic.to_2d(), always_xy=True), 2


def geographic(points, crs) -> np.ndarray | None:
    """Longitude, latitude (degrees, the CRS's own datum) of points given in ``crs``.

    A conversion only (never a datum shift, so no grid).  Returns None for a CRS
    without a geodetic datum.  NaN rows where the input is not finite or cannot
    be converted.

    Examples
    --------
    >>> np.round(geographic([[500000.0, 4982950.4]], "EPSG:32633"), 6).tolist()
    [[15.0, 45.0]]
    """
    from rotcli.geodesy.crs import parse_crs

    crs = parse_crs(crs)
    pts = np.asarray(points, dtype=np.float64)
    pts = pts.reshape(1, -1) if pts.ndim == 1 else pts
    conv, dims = _to_geographic(crs)
    if conv is False or pts.shape[1] < dims:
        return None
    if conv is None:
        out = pts[:, :2].copy()
    else:
        bad = ~np.all(np.isfinite(pts[:, :dims]), axis=1)
        clean = np.where(bad[:, None], 0.0, pts[:, :dims])
        res = conv.transform(*(np.ascontiguousarray(clean[:, i]) for i in range(dims)),
                             errcheck=False)
        out = np.column_stack([np.asarray(res[0], float), np.asarray(res[1], float)])
        out[bad] = np.nan
    out[~np.all(np.isfinite(out), axis=1)] = np.nan
    return out


def area_bounds(crs) -> tuple[float, float, float, float] | None:
    """``(west, south, east, north)`` of the CRS's area of use, or None.

    Examples
    --------
    >>> area_bounds("EPSG:32633")
    (12.0, 0.0, 18.0, 84.0)
    >>> area_bounds("+proj=utm +zone=33 +datum=WGS84") is None
    True
    """
    from rotcli.geodesy.crs import parse_crs

    crs = parse_crs(crs)
    area = crs.area_of_use or _horizontal(crs).area_of_use
    if area is None:
        return None
    return (float(area.west), float(area.south), float(area.east), float(area.north))


def _wrap_lon(lon: np.ndarray) -> np.ndarray:
    return np.where((lon >= -180.0) & (lon <= 180.0), lon, (lon + 180.0) % 360.0 - 180.0)


def outside_area(lonlat, bounds) -> np.ndarray:
    """True where a position (lon, lat in degrees) lies outside ``bounds`` (edges are inside).

    NaN positions are not flagged (they are reported as invalid elsewhere).

    Examples
    --------
    >>> outside_area([[15.0, 45.0], [45.0, 15.0], [np.nan, 0.0]], (12.0, 0.0, 18.0, 84.0))
    array([False,  True, False])
    >>> outside_area([[179.5, 0.0], [0.0, 0.0]], (170.0, -10.0, -170.0, 10.0))  # across 180°
    array([False,  True])
    """
    ll = np.asarray(lonlat, dtype=np.float64).reshape(-1, 2)
    if bounds is None:
        return np.zeros(len(ll), bool)
    west, south, east, north = bounds
    lat = ll[:, 1]
    lon = _wrap_lon(ll[:, 0])
    if west <= east:
        in_lon = (lon >= west) & (lon <= east)
    else:
        in_lon = (lon >= west) | (lon <= east)
    inside = in_lon & (lat >= south) & (lat <= north)
    known = np.all(np.isfinite(ll), axis=1)
    return known & ~inside


def bounds_text(bounds) -> str:
    """``12°E..18°E, 0°N..84°N`` for messages.

    Examples
    --------
    >>> bounds_text((-8.5, -60.25, 12.0, 84.0))
    '8.5°W..12°E, 60.25°S..84°N'
    """
    west, south, east, north = bounds

    def lon(v):
        return f"{abs(v):g}°{'W' if v < 0 else 'E'}"

    def lat(v):
        return f"{abs(v):g}°{'S' if v < 0 else 'N'}"
    return f"{lon(west)}..{lon(east)}, {lat(south)}..{lat(north)}"


def proj_versions() -> list[tuple[str, str]]:
    """``(name, text)`` of pyproj, PROJ, PROJ's data directory and network setting.

    Examples
    --------
    >>> [name for name, _ in proj_versions()]
    ['pyproj', 'PROJ']
    """
    network = "on" if network_enabled() else "off"
    try:
        data = pyproj.datadir.get_data_dir()
    except pyproj.exceptions.DataDirError:
        data = "not found"
    return [("pyproj", pyproj.__version__),
            ("PROJ", f"{pyproj.proj_version_str} (data {data}; network {network})")]


def network_enabled() -> bool:
    """Whether PROJ may download grids (``PROJ_NETWORK=ON``); rotcli never turns it on.

    Examples
    --------
    >>> isinstance(network_enabled(), bool)
    True
    """
    import pyproj.network

    return bool(pyproj.network.is_network_enabled())
