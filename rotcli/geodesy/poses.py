"""Camera poses from a geocentric or topocentric world into a CRS's grid frame.

Conventions
-----------
A pose is the camera→world rotation R (photogrammetric camera axes) and the
centre C (:mod:`rotcli.math.pose`).  Worlds that are not a map:

- **geocentric** (Metashape, georeferenced chunk): C and the columns of R
  are in the ECEF frame of the datum of the chunk's reference CRS (WGS 84's
  EPSG:4978 when that CRS is unknown);
- **topocentric** (OpenSfM with ``reference_lla``): east, north, up at the
  reference point on WGS 84: ``X_ecef = X0 + R_enu(λ0, φ0)ᵀ·x``.

Into ``crs``, at each camera (as ``convert --from ypr`` does; see
:mod:`rotcli.geodesy.attitude`):

1. to ECEF (topocentric: ``R_ecef = R_enu(λ0, φ0)ᵀ·R``);
2. to the local east-north-up frame at the camera's own geodetic (λ, φ):
   ``R_enu(λ, φ)·R_ecef`` (:func:`rotcli.geodesy.enu.enu_matrix`);
3. for a projected ``crs``, about the vertical by the meridian convergence
   γ at the camera: ``C_En(γ)·SWAP·R_enu·R_ecef`` with
   :func:`~rotcli.geodesy.attitude.world_from_navigation` (the grid frame:
   grid east, grid north, up).  A geographic ``crs`` (lon, lat, h) keeps the
   local ENU frame at the camera; a geocentric one keeps ECEF.

C goes to ``crs`` with PROJ (:func:`rotcli.geodesy.crs.reproject`).

Glossary
--------
world
    ``{"kind": "geocentric", "crs_wkt": str | None}`` or
    ``{"kind": "topocentric", "origin": (N, 3) lon, lat, h}`` (degrees, metres).
"""

from __future__ import annotations

import numpy as np
import pyproj

from rotcli.errors import DataError
from rotcli.geodesy.attitude import SWAP_NED_ENU, meridian_convergence, world_from_navigation
from rotcli.geodesy.crs import parse_crs, reproject
from rotcli.geodesy.enu import enu_matrix, from_enu

__all__ = ["geocentric_crs", "poses_to_crs"]

_ECEF_AXES = {"subtype": "Cartesian", "axis": [
    {"name": f"Geocentric {a}", "abbreviation": a, "direction": f"geocentric{a}", "unit": "metre"}
    for a in "XYZ"]}
_LLH_AXES = {"subtype": "ellipsoidal", "axis": [
    {"name": "Geodetic longitude", "abbreviation": "Lon", "direction": "east", "unit": "degree"},
    {"name": "Geodetic latitude", "abbreviation": "Lat", "direction": "north", "unit": "degree"},
    {"name": "Ellipsoidal height", "abbreviation": "h", "direction": "up", "unit": "metre"}]}


def _on_datum(crs, kind: str, axes: dict, suffix: str) -> pyproj.CRS:
    geod = parse_crs(crs).geodetic_crs
    if geod is None:
        raise DataError(f"{parse_crs(crs).name!r} has no geodetic datum", source="--crs")
    d = geod.to_json_dict()
    key = "datum_ensemble" if "datum_ensemble" in d else "datum"
    return pyproj.CRS.from_json_dict({"type": kind, "name": f"{d['name']} ({suffix})",
                                      key: d[key], "coordinate_system": axes})


def geocentric_crs(crs) -> pyproj.CRS:
    """The geocentric (ECEF) CRS on the datum of ``crs``.

    Examples
    --------
    >>> geocentric_crs("EPSG:32633").equals(pyproj.CRS("EPSG:4978"))
    True
    """
    return _on_datum(crs, "GeodeticCRS", _ECEF_AXES, "geocentric")


def _to_ecef(rotation, center, world):
    kind = world.get("kind")
    if kind == "geocentric":
        wkt = world.get("crs_wkt")
        ecef = geocentric_crs(wkt) if wkt else pyproj.CRS("EPSG:4978")
        return rotation, center, np.zeros(len(center), bool), ecef
    if kind == "topocentric":
        origins = np.asarray(world["origin"], dtype=np.float64).reshape(-1, 3)
        origins = np.broadcast_to(origins, center.shape)
        out = np.empty_like(center)
        invalid = np.zeros(len(center), bool)
        rot = np.empty_like(rotation)
        for origin in np.unique(origins, axis=0):
            sel = np.all(origins == origin, axis=1)
            out[sel], invalid[sel] = from_enu(center[sel], origin, to_crs="EPSG:4978")
            rot[sel] = np.swapaxes(enu_matrix(origin[0], origin[1]), -1, -2) @ rotation[sel]
        return rot, out, invalid, pyproj.CRS("EPSG:4978")
    raise ValueError(f"unknown world {kind!r}")


def poses_to_crs(rotation, center, world: dict, crs, *, allow_ballpark: bool = False,
                 on_operation=None):
    """Rotations (N, 3, 3) and centres (N, 3) of a geocentric/topocentric world into ``crs``.

    Returns ``(rotation, center, invalid)``; ``invalid`` rows (PROJ could not
    transform the centre) are NaN.  The centres are written, so their operation
    must be the best PROJ knows (``allow_ballpark``, ``on_operation``: as for
    :func:`rotcli.geodesy.crs.reproject`).

    Examples
    --------
    A nadir camera 100 m above the origin of a topocentric world on the
    central meridian of UTM 33 is still nadir in the grid frame:

    >>> r, c, bad = poses_to_crs(np.eye(3)[None], [[0.0, 0.0, 100.0]],
    ...                          {"kind": "topocentric", "origin": [[15.0, 45.0, 0.0]]}, "EPSG:32633")
    >>> np.round(r[0], 9) + 0.0, float(np.round(c[0, 2], 6)), bool(bad[0])
    (array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]]), 100.0, False)
    """
    rotation = np.asarray(rotation, dtype=np.float64).reshape(-1, 3, 3)
    center = np.asarray(center, dtype=np.float64).reshape(-1, 3)
    target = parse_crs(crs, option="--crs")
    r_ecef, c_ecef, invalid, ecef = _to_ecef(rotation, center, world)
    out, bad = reproject(c_ecef, ecef, target, allow_ballpark=allow_ballpark,
                         on_operation=on_operation)
    invalid = invalid | bad
    if target.is_geocentric:
        return r_ecef, out, invalid
    geog = _on_datum(ecef, "GeographicCRS", _LLH_AXES, "geographic 3D")
    # the same datum (a conversion): only for the frames of the rotations
    llh, bad = reproject(c_ecef, ecef, geog, allow_ballpark=True)
    invalid = invalid | bad
    lon = np.where(invalid, 0.0, llh[:, 0])
    lat = np.where(invalid, 0.0, llh[:, 1])
    r = enu_matrix(lon, lat) @ r_ecef
    horizontal = target
    if target.is_compound:
        horizontal = next((c for c in target.sub_crs_list if c.is_projected), None) or target
    if horizontal.is_projected:
        gamma = meridian_convergence(horizontal, lon, lat, position_crs=geog)
        invalid = invalid | ~np.isfinite(gamma)
        r = world_from_navigation(np.where(invalid, 0.0, gamma)) @ SWAP_NED_ENU @ r
    r[invalid] = np.nan
    out[invalid] = np.nan
    return r, out, invalid
