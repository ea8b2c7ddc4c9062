"""Local east-north-up (ENU) frames: ``x_enu = R_enu·(X_ecef − X0)``.

Conventions
-----------
- Axis order x = east, y = north, z = up; input and output points use
  x = longitude/easting, y = latitude/northing (pyproj ``always_xy``).
- ``R_enu`` rotates ECEF (earth-centred, earth-fixed) coordinate differences
  into the local frame at geodetic longitude λ and latitude φ.  Its rows are
  the local unit vectors written in ECEF (textbook form, e.g. Hofmann-Wellenhof,
  Lichtenegger & Wasle, *GNSS*, 2008, §10.2.2)::

      e = (−sin λ,        cos λ,        0    )
      n = (−sin φ cos λ,  −sin φ sin λ,  cos φ)
      u = ( cos φ cos λ,   cos φ sin λ,  sin φ)

  φ is the *geodetic* latitude, so u is the ellipsoid normal at the origin.
- Forward: ``x_enu = R_enu·(X − X0)``; inverse: ``X = X0 + R_enuᵀ·x_enu``.
  This is PROJ's ``+proj=topocentric`` (https://proj.org/en/stable/operations/conversions/topocentric.html).
- The origin ``(lon, lat, h)`` (degrees, degrees, metres above the ellipsoid)
  and the points are on the ellipsoid of the input CRS's geodetic datum:
  WGS 84 for EPSG:4979 (geodetic 3-D) and EPSG:4978 (ECEF).  Points in any
  other CRS (projected, geographic 2-D, compound) are first moved by PROJ to
  the 3-D geographic CRS of that CRS's own datum (``crs.geodetic_crs``, made
  3-D), never across datums; the third column of a CRS without a vertical
  axis is taken as the ellipsoidal height.  A compound CRS with a vertical
  datum (e.g. ``EPSG:32633+5773``) has its heights converted to ellipsoidal
  heights by PROJ, which needs the geoid grid.
- Geodetic ↔ ECEF uses PROJ's ``+proj=cart`` on that ellipsoid.

Glossary
--------
origin
    ``(lon, lat, h)`` of the ENU frame's origin, degrees and metres.
points_enu
    Array (N, 3) of (e, n, u) in metres.
invalid
    Boolean array (N,): True where a point could not be transformed (NaN row).
"""

from __future__ import annotations

import functools

import numpy as np
import pyproj
from pyproj.exceptions import ProjError

from rotcli.errors import DataError
from rotcli.geodesy.crs import _one_line, parse_crs, reproject

__all__ = ["enu_matrix", "to_enu", "from_enu"]


def enu_matrix(lon_deg, lat_deg) -> np.ndarray:
    """ECEF → ENU rotation ``R_enu`` at geodetic (λ, φ) in degrees, shape (..., 3, 3).

    Broadcasts ``lon_deg`` against ``lat_deg``.  Rows are the east, north and
    up unit vectors in ECEF coordinates (module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> np.round(enu_matrix(0.0, 0.0), 12) + 0.0
    array([[0., 1., 0.],
           [0., 0., 1.],
           [1., 0., 0.]])
    >>> enu_matrix([10.0, 20.0], 45.0).shape
    (2, 3, 3)
    """
    lam, phi = np.broadcast_arrays(
        np.radians(np.asarray(lon_deg, dtype=np.float64)),
        np.radians(np.asarray(lat_deg, dtype=np.float64)),
    )
    sl, cl, sp, cp = np.sin(lam), np.cos(lam), np.sin(phi), np.cos(phi)
    out = np.empty(lam.shape + (3, 3))
    out[..., 0, 0] = -sl
    out[..., 0, 1] = cl
    out[..., 0, 2] = 0.0
    out[..., 1, 0] = -sp * cl
    out[..., 1, 1] = -sp * sl
    out[..., 1, 2] = cp
    out[..., 2, 0] = cp * cl
    out[..., 2, 1] = cp * sl
    out[..., 2, 2] = sp
    return out


@functools.lru_cache(maxsize=16)
def _cart(ellipsoid_key: tuple[float, float]) -> pyproj.Transformer:
    a, b = ellipsoid_key
    # +proj=cart: geodetic (lon, lat, h) in degrees/metres <-> ECEF on this ellipsoid.
    return pyproj.Transformer.from_pipeline(f"+proj=cart +a={a!r} +b={b!r}")


def _frame(crs: pyproj.CRS):
    """(ellipsoid key, geographic-3D CRS or None for ECEF input) of a CRS."""
    if crs.is_geocentric:
        geog3d = None
        ell = crs.ellipsoid
    else:
        geodetic = crs.geodetic_crs
        if geodetic is None:
            raise DataError(f"CRS {crs.name!r} has no geodetic datum", source="--from-crs")
        geog3d = geodetic.to_3d()
        ell = geodetic.ellipsoid
    if ell is None:
        raise DataError(f"CRS {crs.name!r} has no ellipsoid", source="--from-crs")
    return (float(ell.semi_major_metre), float(ell.semi_minor_metre)), geog3d


def _check_origin(origin) -> np.ndarray:
    o = np.asarray(origin, dtype=np.float64).reshape(-1)
    if o.shape != (3,):
        raise DataError(f"expected LON LAT H, got {o.size} values", source="--origin")
    if not np.all(np.isfinite(o)) or abs(o[1]) > 90.0:
        raise DataError(f"not a valid origin (lon, lat, h): {tuple(o.tolist())}", source="--origin")
    return o


def _three_columns(points, what: str) -> np.ndarray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim == 1 and arr.shape[0] == 3:
        arr = arr[np.newaxis, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        cols = arr.shape[1] if arr.ndim == 2 else arr.shape
        raise DataError(f"{what} need three coordinates (x, y, z) per point, got {cols}")
    return arr


def _cart_transform(cart: pyproj.Transformer, points: np.ndarray, direction: str,
                    what: str) -> tuple[np.ndarray, np.ndarray]:
    """Geodetic ↔ ECEF with ``+proj=cart``: ``(out, invalid)``, invalid rows NaN."""
    bad = ~np.all(np.isfinite(points), axis=1)
    clean = np.where(bad[:, None], 0.0, points)
    try:
        a, b, c = cart.transform(clean[:, 0], clean[:, 1], clean[:, 2], direction=direction,
                                 errcheck=False)
    except ProjError as err:
        raise DataError(f"cannot convert {what}: {_one_line(err)}") from None
    out = np.column_stack([a, b, c]).astype(np.float64)
    bad |= ~np.all(np.isfinite(out), axis=1)
    out[bad] = np.nan
    return out, bad


def _geodetic_to_ecef(cart: pyproj.Transformer, llh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return _cart_transform(cart, llh, "FORWARD", "to ECEF")


def _ecef_to_geodetic(cart: pyproj.Transformer, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return _cart_transform(cart, xyz, "INVERSE", "from ECEF")


def to_enu(points, origin, from_crs="EPSG:4979", *, allow_ballpark: bool = False,
           on_operation=None) -> tuple[np.ndarray, np.ndarray]:
    """Points → local ENU at ``origin``: ``x_enu = R_enu·(X_ecef − X0)``.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        In ``from_crs``: (lon, lat, h) for EPSG:4979, (X, Y, Z) for EPSG:4978,
        (x, y, z) for any other CRS (module docstring).
    origin : sequence of 3 floats
        (lon, lat, h) of the ENU origin, degrees and metres, on the ellipsoid
        of ``from_crs``'s datum.
    from_crs : str or pyproj.CRS
        Default EPSG:4979 (WGS 84 geodetic 3-D).
    allow_ballpark, on_operation
        As for :func:`rotcli.geodesy.crs.reproject` (the move to the 3-D
        geographic CRS of the datum, when there is one).

    Returns
    -------
    enu : ndarray (N, 3)
        East, north, up in metres; NaN rows where ``invalid``.
    invalid : ndarray (N,), bool

    Raises
    ------
    rotcli.errors.DataError
        Unknown CRS, bad origin, points without three coordinates.

    Examples
    --------
    >>> import numpy as np
    >>> enu, bad = to_enu([[15.0, 45.0, 100.0], [15.001, 45.0, 0.0]], origin=(15.0, 45.0, 0.0))
    >>> (np.round(enu[0], 6) + 0.0).tolist()
    [0.0, 0.0, 100.0]
    >>> np.round(enu[1], 4).tolist()  # 78.8 m east; the tangent plane lies 0.5 mm off the parallel
    [78.8468, 0.0005, -0.0005]
    >>> bad
    array([False, False])
    """
    crs = parse_crs(from_crs, option="--from-crs")
    o = _check_origin(origin)
    pts = _three_columns(points, "enu points")
    key, geog3d = _frame(crs)
    cart = _cart(key)
    if geog3d is None:
        ecef = pts.copy()
        invalid = ~np.all(np.isfinite(ecef), axis=1)
        ecef[invalid] = np.nan
    else:
        if crs == geog3d:
            llh, invalid = pts, ~np.all(np.isfinite(pts), axis=1)
        else:
            llh, invalid = reproject(pts, crs, geog3d, allow_ballpark=allow_ballpark,
                                     on_operation=on_operation)
        ecef, bad = _geodetic_to_ecef(cart, llh)
        invalid = invalid | bad
    x0, _ = _geodetic_to_ecef(cart, o[np.newaxis, :])
    r = enu_matrix(o[0], o[1])
    # Subtract first: differences of ~1e7 m coordinates keep their mm digits.
    enu = (ecef - x0) @ r.T
    enu[invalid] = np.nan
    return enu, invalid


def from_enu(points_enu, origin, to_crs="EPSG:4979", *, allow_ballpark: bool = False,
             on_operation=None) -> tuple[np.ndarray, np.ndarray]:
    """Local ENU at ``origin`` → points: ``X = X0 + R_enuᵀ·x_enu``, then into ``to_crs``.

    The inverse of :func:`to_enu` with the same ``origin`` and CRS.

    Parameters
    ----------
    points_enu : array_like, shape (N, 3)
        East, north, up in metres.
    origin : sequence of 3 floats
        (lon, lat, h), degrees and metres, on the ellipsoid of ``to_crs``'s datum.
    to_crs : str or pyproj.CRS
        Default EPSG:4979; EPSG:4978 gives ECEF.
    allow_ballpark, on_operation
        As for :func:`to_enu`.

    Returns
    -------
    out : ndarray (N, 3)
        Points in ``to_crs``; NaN rows where ``invalid``.
    invalid : ndarray (N,), bool

    Examples
    --------
    >>> import numpy as np
    >>> out, bad = from_enu([[0.0, 0.0, 100.0]], origin=(15.0, 45.0, 0.0))
    >>> np.round(out, 9) + 0.0
    array([[ 15.,  45., 100.]])
    """
    crs = parse_crs(to_crs, option="--to-crs")
    o = _check_origin(origin)
    enu = _three_columns(points_enu, "enu points")
    key, geog3d = _frame(crs)
    cart = _cart(key)
    x0, _ = _geodetic_to_ecef(cart, o[np.newaxis, :])
    r = enu_matrix(o[0], o[1])
    invalid = ~np.all(np.isfinite(enu), axis=1)
    ecef = x0 + enu @ r
    if geog3d is None:
        out = ecef
    else:
        llh, bad = _ecef_to_geodetic(cart, ecef)
        invalid = invalid | bad
        if crs == geog3d:
            out = llh
        else:
            out, bad = reproject(llh, geog3d, crs, allow_ballpark=allow_ballpark,
                                 on_operation=on_operation)
            invalid = invalid | bad
    out = np.array(out, dtype=np.float64)
    out[invalid] = np.nan
    return out, invalid
