"""Pure rotation mathematics: numpy only, no I/O, no click.

Modules: :mod:`~rotcli.math.units` (deg, rad, gon, arcsec, mgon),
:mod:`~rotcli.math.opk` (R = R_Ω·R_Φ·R_Κ, the convention),
:mod:`~rotcli.math.quaternion` (q0 scalar, M(q), Q, Q̄),
:mod:`~rotcli.math.axis_angle` (and rotation vectors), :mod:`~rotcli.math.matrix`
(checks, nearest rotation), :mod:`~rotcli.math.euler` (every Euler sequence,
yaw-pitch-roll and DJI gimbal angles), :mod:`~rotcli.math.forms` (the registry of
rotation forms, one validator), :mod:`~rotcli.math.rotation` (`Rotation`),
:mod:`~rotcli.math.similarity` (`Similarity`), :mod:`~rotcli.math.fit`
(absolute orientation), :mod:`~rotcli.math.fit2d` (the 2-D 4-parameter fit),
:mod:`~rotcli.math.fitstats` (σ₀, standard deviations, outliers),
:mod:`~rotcli.math.helmert` (7/15-parameter Helmert, PROJ's conventions) and
:mod:`~rotcli.math.affine` (PROJ's affine map).
"""

from rotcli.math.axis_angle import axis_angle_to_matrix, matrix_to_axis_angle
from rotcli.math.euler import euler_to_matrix, matrix_to_euler
from rotcli.math.forms import FormOptions, get_form
from rotcli.math.matrix import check_rotation_matrix, nearest_rotation, orthonormality_error
from rotcli.math.opk import gimbal_locked, matrix_to_opk, opk_to_matrix, plane_rotation_matrix
from rotcli.math.quaternion import (
    canonical_quat,
    check_unit_quat,
    from_scalar_last,
    matrix_to_quat,
    quat_conjugate,
    quat_inverse,
    quat_left_matrix,
    quat_multiply,
    quat_right_matrix,
    quat_to_matrix,
    to_scalar_last,
)
from rotcli.math.rotation import Rotation, Similarity
from rotcli.math.units import AngleUnit, from_radians, to_radians

__all__ = [
    "AngleUnit",
    "FormOptions",
    "Rotation",
    "Similarity",
    "axis_angle_to_matrix",
    "canonical_quat",
    "euler_to_matrix",
    "get_form",
    "check_rotation_matrix",
    "check_unit_quat",
    "from_radians",
    "from_scalar_last",
    "gimbal_locked",
    "matrix_to_axis_angle",
    "matrix_to_euler",
    "matrix_to_opk",
    "matrix_to_quat",
    "nearest_rotation",
    "opk_to_matrix",
    "orthonormality_error",
    "plane_rotation_matrix",
    "quat_conjugate",
    "quat_inverse",
    "quat_left_matrix",
    "quat_multiply",
    "quat_right_matrix",
    "quat_to_matrix",
    "to_radians",
    "to_scalar_last",
]
