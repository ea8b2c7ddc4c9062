"""Geodesy layer: CRSs, reprojection, local ENU frames and camera attitudes (pyproj).

This is the only package of rotcli that imports pyproj; the CLI imports it
lazily, only in ``reproject``, ``enu``, ``matrix --enu`` and
``convert --from ypr|gimbal``.  No I/O, no printing: numpy arrays in and out.

Conventions shared by every module
----------------------------------
- Axis order is always x = easting/longitude, y = northing/latitude,
  z = height (pyproj ``always_xy=True``), whatever the CRS definition says.
- Functions that move points return ``(out, invalid)``: ``invalid`` (N,) is
  True where the input was not finite or PROJ could not transform the point;
  those rows of ``out`` are NaN.  The caller decides (error naming the line,
  or ``--skip-invalid``).
- Bad CRS text and similar bad data raise :class:`rotcli.errors.DataError`.
- rotcli never enables PROJ's network access; it follows ``PROJ_NETWORK`` /
  :func:`pyproj.network.set_network_enabled` as the user set them.
- Camera attitude angles are in radians (the CLI converts units).

- Points that are moved and written (``reproject``, ``to_enu``/``from_enu``)
  use the best operation PROJ knows for their area, or raise
  :class:`~rotcli.geodesy.operations.OperationNotBestError` (a grid is
  missing) unless ``allow_ballpark=True``; camera positions read only for the
  meridian convergence accept any operation.

Modules: :mod:`~rotcli.geodesy.crs`, :mod:`~rotcli.geodesy.enu`,
:mod:`~rotcli.geodesy.attitude`, :mod:`~rotcli.geodesy.operations`.
"""

from rotcli.geodesy.attitude import (
    C_BB,
    camera_gimbal_from_opk,
    camera_opk_from_gimbal,
    camera_opk_from_ypr,
    camera_ypr_from_opk,
    canonical_ypr,
    gimbal_to_ypr,
    matrix_to_ypr,
    meridian_convergence,
    opk_to_ypr,
    positions_to_crs,
    world_from_navigation,
    ypr_matrix,
    ypr_to_gimbal,
    ypr_to_opk,
)
from rotcli.geodesy.crs import parse_crs, projected_crs, reproject, transformer
from rotcli.geodesy.enu import enu_matrix, from_enu, to_enu
from rotcli.geodesy.operations import (
    Operation,
    OperationNotBestError,
    area_bounds,
    bounds_text,
    geographic,
    network_enabled,
    operation_for,
    outside_area,
    proj_versions,
    require_best,
)

__all__ = [
    "C_BB",
    "Operation",
    "OperationNotBestError",
    "area_bounds",
    "bounds_text",
    "geographic",
    "network_enabled",
    "operation_for",
    "outside_area",
    "proj_versions",
    "require_best",
    "camera_gimbal_from_opk",
    "camera_opk_from_gimbal",
    "camera_opk_from_ypr",
    "camera_ypr_from_opk",
    "canonical_ypr",
    "enu_matrix",
    "from_enu",
    "gimbal_to_ypr",
    "matrix_to_ypr",
    "meridian_convergence",
    "opk_to_ypr",
    "parse_crs",
    "positions_to_crs",
    "projected_crs",
    "reproject",
    "to_enu",
    "transformer",
    "world_from_navigation",
    "ypr_matrix",
    "ypr_to_gimbal",
    "ypr_to_opk",
]
