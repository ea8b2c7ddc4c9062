"""Coordinate reference systems and point reprojection (pyproj).

This package (:mod:`rotcli.geodesy`) is the only part of rotcli that imports
pyproj; the CLI imports it lazily, only in the commands that need it.

Conventions
-----------
- Axis order is always explicit and always the same: **x = easting or
  longitude, y = northing or latitude, z = height**, whatever the CRS
  definition says (pyproj ``always_xy=True``).  EPSG:4326 points are therefore
  ``(lon, lat)`` here, not the ``(lat, lon)`` of the EPSG definition.
- Angles of geographic CRSs are in degrees, lengths in the CRS's unit.
- A point is *invalid* when its input is not finite, or when PROJ cannot
  transform it (PROJ then returns ``inf``; rotcli asks pyproj for
  ``errcheck=False`` and looks at the output instead of catching one error
  per call, so that a whole array is transformed in one call).
- PROJ extends many projections well beyond their area of use without
  complaint (a UTM zone-33 easting for 100°E is finite, and wrong for any
  practical purpose); such points are *not* flagged.
- Network: rotcli never turns PROJ's network access on.  If the user enabled
  it (``PROJ_NETWORK=ON`` or :func:`pyproj.network.set_network_enabled`),
  PROJ may download transformation grids from the CDN when a transformation
  needs them; otherwise PROJ uses the grids installed locally and, when one
  is missing, may fall back to a less accurate ("ballpark") operation.

Sources
-------
pyproj: https://pyproj4.github.io/pyproj/stable/api/transformer.html
(``Transformer.from_crs``, ``always_xy``, ``errcheck``); PROJ:
https://proj.org/en/stable/usage/network.html (network settings).

Glossary
--------
crs
    Anything :meth:`pyproj.CRS.from_user_input` accepts: ``"EPSG:4326"``, a
    PROJ string (``"+proj=utm +zone=33 +datum=WGS84"``), WKT, PROJJSON, or a
    :class:`pyproj.CRS`.
points
    Array (N, 2) of (x, y) or (N, 3) of (x, y, z), float64.
invalid
    Boolean array (N,): True where the point could not be transformed; its
    output row is NaN.
"""

from __future__ import annotations

import functools

import numpy as np
import pyproj
from pyproj.exceptions import CRSError, ProjError

from rotcli.errors import DataError

__all__ = ["parse_crs", "projected_crs", "reproject", "transformer"]


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def parse_crs(text, *, option: str = "--crs") -> pyproj.CRS:
    """Parse a CRS given as text (or pass a :class:`pyproj.CRS` through).

    Parameters
    ----------
    text : str or pyproj.CRS
        ``EPSG:nnnn``, a PROJ string, WKT, PROJJSON, ...
    option : str
        Name of the option the text came from, used in the error message.

    Raises
    ------
    rotcli.errors.DataError
        ``"{option}: unknown CRS {text!r}: <pyproj's reason>"`` (exit code 1).

    Examples
    --------
    >>> parse_crs("EPSG:32633").name
    'WGS 84 / UTM zone 33N'
    >>> parse_crs("EPSG:99999", option="--to-crs")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rotcli.errors.DataError: --to-crs: unknown CRS 'EPSG:99999': ...crs not found...
    """
    if isinstance(text, pyproj.CRS):
        return text
    if not isinstance(text, str) or not text.strip():
        raise DataError(f"unknown CRS {text!r}: empty CRS definition", source=option)
    try:
        return pyproj.CRS.from_user_input(text)
    except CRSError as err:
        raise DataError(f"unknown CRS {text!r}: {_one_line(err)}", source=option) from None


def projected_crs(crs, *, option: str = "--crs") -> pyproj.CRS:
    """The projected (map) CRS of ``crs`` (the horizontal part of a compound CRS).

    Raises
    ------
    rotcli.errors.DataError
        Unknown CRS, or not a projected CRS (ΩΦΚ need map grid axes).

    Examples
    --------
    >>> projected_crs("EPSG:32633+5773").name
    'WGS 84 / UTM zone 33N'
    """
    parsed = parse_crs(crs, option=option)
    horizontal = parsed
    if parsed.is_compound:
        horizontal = next((c for c in parsed.sub_crs_list if c.is_projected), None)
    if horizontal is None or not horizontal.is_projected:
        raise DataError(
            f"{parsed.name!r} is not a projected CRS; omega/phi/kappa need a map CRS "
            "such as a UTM zone (e.g. EPSG:32633)",
            source=option,
        )
    return horizontal


@functools.lru_cache(maxsize=64)
def _cached_transformer(from_crs: pyproj.CRS, to_crs: pyproj.CRS) -> pyproj.Transformer:
    # pyproj.CRS is hashable (by its definition), so pairs can be cached:
    # building a Transformer costs milliseconds, a streamed file calls us per chunk.
    return pyproj.Transformer.from_crs(from_crs, to_crs, always_xy=True)


def transformer(from_crs, to_crs) -> pyproj.Transformer:
    """The cached ``always_xy`` :class:`pyproj.Transformer` for a CRS pair.

    Raises
    ------
    rotcli.errors.DataError
        Unknown CRS text, or PROJ finds no operation between the two CRSs.

    Examples
    --------
    >>> t = transformer("EPSG:4326", "EPSG:32633")
    >>> t is transformer("EPSG:4326", "EPSG:32633")
    True
    """
    src = parse_crs(from_crs, option="--from-crs")
    dst = parse_crs(to_crs, option="--to-crs")
    try:
        return _cached_transformer(src, dst)
    except ProjError as err:
        raise DataError(
            f"no transformation from {src.name!r} to {dst.name!r}: {_one_line(err)}",
            source="--to-crs",
        ) from None


def _as_points(points, name: str = "points") -> np.ndarray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim == 1 and arr.shape[0] in (2, 3):
        arr = arr[np.newaxis, :]
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise ValueError(f"{name}: expected an array of shape (N, 2) or (N, 3), got shape {arr.shape}")
    return arr


def reproject(points, from_crs, to_crs, *, allow_ballpark: bool = False, on_operation=None,
              lonlat=None) -> tuple[np.ndarray, np.ndarray]:
    """Transform points from one CRS to another (x = easting/longitude first).

    One pyproj call for the whole array.  Works for 2-D (x, y) and 3-D
    (x, y, z) points; for 3-D points between CRSs without a vertical axis the
    z value passes through unchanged.  The operation is PROJ's own choice; it is
    first checked (:mod:`rotcli.geodesy.operations`) to be the best PROJ knows
    for the area of the points, else :class:`~rotcli.geodesy.operations.OperationNotBestError`
    (a grid is missing) unless ``allow_ballpark``.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Coordinates in ``from_crs``, axis order x, y[, z].
    from_crs, to_crs : str or pyproj.CRS
        Any CRS pyproj accepts (see the module glossary).
    allow_ballpark : bool
        Accept an operation that is not the best one (the caller says so).
    on_operation : callable, optional
        Called with the :class:`~rotcli.geodesy.operations.Operation` used.
    lonlat : ndarray (N, 2), optional
        The points' :func:`~rotcli.geodesy.operations.geographic` positions, when
        the caller has them already (they give the area the operation is judged for).

    Returns
    -------
    out : ndarray, shape like ``points``, float64
        Coordinates in ``to_crs``; NaN rows where ``invalid``.
    invalid : ndarray (N,), bool
        True where the input was not finite or PROJ could not transform it.

    Raises
    ------
    rotcli.errors.DataError
        Unknown CRS, or no transformation between the CRSs.
    rotcli.geodesy.operations.OperationNotBestError
        The best operation is not available and ``allow_ballpark`` is False.

    Examples
    --------
    >>> import numpy as np
    >>> out, bad = reproject([[15.0, 45.0], [15.0, 95.0]], "EPSG:4326", "EPSG:32633")
    >>> np.round(out[0], 3)
    array([ 500000. , 4982950.4])
    >>> bad
    array([False,  True])
    """
    from rotcli.geodesy.operations import geographic, operation_for, require_best

    pts = _as_points(points)
    t = transformer(from_crs, to_crs)
    if len(pts) and not (allow_ballpark and on_operation is None):
        if lonlat is None:
            lonlat = geographic(pts, from_crs)
        op = operation_for(from_crs, to_crs, lonlat)
        if not allow_ballpark:
            require_best(op)
        if on_operation is not None and op is not None:
            on_operation(op)
    bad_in = ~np.all(np.isfinite(pts), axis=1)
    # Feed finite placeholders for bad input so PROJ never sees NaN/inf.
    clean = np.where(bad_in[:, None], 0.0, pts)
    cols = [np.ascontiguousarray(clean[:, i]) for i in range(pts.shape[1])]
    try:
        res = t.transform(*cols, errcheck=False)
    except ProjError as err:  # rare with errcheck=False: e.g. a grid fetch failed
        raise DataError(f"cannot transform points: {_one_line(err)}", source="--to-crs") from None
    out = np.column_stack([np.asarray(r, dtype=np.float64) for r in res])
    invalid = bad_in | ~np.all(np.isfinite(out), axis=1)
    out[invalid] = np.nan
    return out, invalid
