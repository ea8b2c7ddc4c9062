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

from rotcli.lazy import lazy_attributes

# Public name -> the submodule that defines it, imported on first use (module
# __getattr__): a command loads only the modules it runs (``convert --opk`` needs
# no Euler sequences), and ``import rotcli`` alone needs no numpy.
_EXPORTS = {
    "axis_angle_to_matrix": "axis_angle",
    "matrix_to_axis_angle": "axis_angle",
    "euler_to_matrix": "euler",
    "matrix_to_euler": "euler",
    "FormOptions": "forms",
    "get_form": "forms",
    "check_rotation_matrix": "matrix",
    "nearest_rotation": "matrix",
    "orthonormality_error": "matrix",
    "gimbal_locked": "opk",
    "matrix_to_opk": "opk",
    "opk_to_matrix": "opk",
    "plane_rotation_matrix": "opk",
    "canonical_quat": "quaternion",
    "check_unit_quat": "quaternion",
    "from_scalar_last": "quaternion",
    "matrix_to_quat": "quaternion",
    "quat_conjugate": "quaternion",
    "quat_inverse": "quaternion",
    "quat_left_matrix": "quaternion",
    "quat_multiply": "quaternion",
    "quat_right_matrix": "quaternion",
    "quat_to_matrix": "quaternion",
    "to_scalar_last": "quaternion",
    "Rotation": "rotation",
    "Similarity": "rotation",
    "AngleUnit": "units",
    "from_radians": "units",
    "to_radians": "units",
}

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


__getattr__, __dir__ = lazy_attributes(
    __name__, {name: f"rotcli.math.{module}" for name, module in _EXPORTS.items()})
