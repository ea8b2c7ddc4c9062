"""The records of the form registry (:mod:`rotcli.math.forms`): one per form.

Each record says how rows of its numbers become rotation matrices (checking
them: the one validator of single values and file rows) and back, which
modifiers it consumes, its column names and its command-line option.

Conventions
-----------
- ``opk`` (Ω, Φ, Κ), :mod:`rotcli.math.opk`; ``quat`` (q0 scalar first),
  :mod:`rotcli.math.quaternion`; ``axis-angle`` (AX, AY, AZ, θ) and
  ``rotvec`` (axis × angle, radians unless told otherwise),
  :mod:`rotcli.math.axis_angle`; ``matrix`` (row-major), :mod:`rotcli.math.matrix`;
  ``euler:SEQ`` (24 sequences and presets), :mod:`rotcli.math.euler`;
  ``angle`` (α of a plane rotation about z).

Examples
--------
>>> from rotcli.math.forms import get_form
>>> get_form("euler:ros-rpy").names(), get_form("rotvec").default_units.value
(('roll', 'pitch', 'yaw'), 'rad')
"""

from __future__ import annotations

import functools

import numpy as np

from rotcli.errors import Problem, RenormalizedWarning
from rotcli.math import axis_angle as _aa
from rotcli.math import matrix as _mx
from rotcli.math import opk as _opk
from rotcli.math import quaternion as _q
from rotcli.math.forms import FORMS, Decoded, Family, Form, register
from rotcli.math.units import AngleUnit, from_radians, to_radians

__all__ = ["angle_rows", "euler_form"]

_ANGLES_IN, _ANGLES_OUT = frozenset({"units"}), frozenset({"units", "out_units"})


def _scaled(v: np.ndarray) -> np.ndarray:
    """Rows divided by their largest |component| (when finite and non-zero), so
    that norms of huge but finite vectors do not overflow."""
    big = np.max(np.abs(v), axis=1)
    ok = np.isfinite(big) & (big > 0)
    return v / np.where(ok, big, 1.0)[:, None]


def angle_rows(values: np.ndarray, units: AngleUnit, what: str):
    """Angles (n, k) → (radians, invalid, problem): non-finite, or too large for radians.

    Invalid rows come back as zeros, so no NaN reaches the math.

    Examples
    --------
    >>> rad, bad, problem = angle_rows(np.array([[90.0], [1e308]]), AngleUnit.DEG, "angle")
    >>> rad[:, 0].tolist() == [np.pi / 2, 0.0], bad.tolist(), problem(1).text()
    (True, [False, True], 'angle: an angle is too large')
    """
    finite = np.all(np.isfinite(values), axis=1)
    with np.errstate(over="ignore", invalid="ignore"):
        rad = to_radians(values, units)
    invalid = ~np.all(np.isfinite(rad), axis=1)

    def problem(i: int) -> Problem:
        return Problem(f"{what} has a non-finite value" if not finite[i]
                       else f"{what}: an angle is too large")
    return np.where(invalid[:, None], 0.0, rad), invalid, problem


# ------------------------------------------------------------------- opk
def _decode_opk(values, options):
    rad, invalid, problem = angle_rows(values, options.read_units(FORMS["opk"]), "orientation")
    return Decoded(_opk.opk_to_matrix(rad), invalid, problem)


def _encode_opk(matrices, options):
    opk, locked = _opk.matrix_to_opk(matrices, warn=False, return_locked=True)
    return from_radians(opk, options.write_units(FORMS["opk"])), locked


register(Form(
    "opk", 3, ("omega", "phi", "kappa"), _decode_opk, _encode_opk, _ANGLES_IN, _ANGLES_OUT,
    metavar="Ω Φ Κ", option="opk", params_key="opk",
    help="Omega phi kappa: R = R_Ω·R_Φ·R_Κ (angles in --units).",
    lock_text="gimbal lock (|phi| = 90 deg): omega set to 0, kappa holds kappa +/- omega"))


# ------------------------------------------------------------ quaternion
def _decode_quat(values, options):
    q = _q.from_scalar_last(values) if options.scalar_last else values
    if options.normalize:
        q = _scaled(q)   # any non-zero length is accepted: its scale does not matter
    norm = np.linalg.norm(q, axis=1)
    bad = _q.quat_norm_problems(q, normalize=options.normalize)
    unit = q / np.where(bad, 1.0, norm)[:, None]
    safe = np.where(bad[:, None], np.array([1.0, 0, 0, 0]), unit)
    # the norm as read (shown in messages and warned about), without overflow
    shown = np.max(np.abs(values), axis=1) * np.linalg.norm(_scaled(values), axis=1)
    renormalised = ~bad & np.isfinite(shown) & (np.abs(shown - 1.0) > _q.RENORMALIZE_WARN)

    def problem(i: int) -> Problem:
        return _q.describe_quat_problem(float(shown[i]))
    return Decoded(_q.quat_to_matrix(safe), bad, problem,
                   [(renormalised, "quaternion renormalised to unit length", RenormalizedWarning)])


def _encode_quat(matrices, options):
    q = _q.matrix_to_quat(matrices)
    return (_q.to_scalar_last(q) if options.scalar_last else q), None


register(Form(
    "quat", 4, ("q0", "q1", "q2", "q3"), _decode_quat, _encode_quat,
    frozenset({"scalar_last", "normalize"}), frozenset({"scalar_last"}),
    metavar="Q0 Q1 Q2 Q3", option="quat", params_key="quaternion",
    also_read=(("qw", "qx", "qy", "qz"),), scalar_last_columns=("qx", "qy", "qz", "qw"),
    help="Unit quaternion, q0 the scalar (X Y Z W with --scalar-last); R = M(q)."))


# ------------------------------------------------------------ axis–angle
def _decode_axis_angle(values, options):
    finite = np.all(np.isfinite(values), axis=1)
    axis = _scaled(values[:, :3])
    rad = to_radians(values[:, 3], options.read_units(FORMS["axis-angle"]))
    bad = _aa.axis_angle_problems(axis, rad)
    axis = np.where(bad[:, None], np.array([0.0, 0, 1]), axis)

    def problem(i: int) -> Problem:
        if not finite[i]:
            return Problem("axis-angle has a non-finite value")
        if not np.isfinite(rad[i]):
            return Problem("axis-angle: the angle is too large")
        return Problem("axis-angle: the axis is zero but the angle is not 0")
    return Decoded(_aa.axis_angle_to_matrix(axis, np.where(bad, 0.0, rad)), bad, problem)


def _encode_axis_angle(matrices, options):
    axis, angle = _aa.matrix_to_axis_angle(matrices)
    return np.column_stack([axis, from_radians(angle, options.write_units(FORMS["axis-angle"]))]), None


register(Form(
    "axis-angle", 4, ("ax", "ay", "az", "angle"), _decode_axis_angle, _encode_axis_angle,
    _ANGLES_IN, _ANGLES_OUT, metavar="AX AY AZ θ", option="axis-angle", params_key="axis_angle",
    help="Rotation by θ (in --units) about the axis (AX, AY, AZ), right-handed."))


# ---------------------------------------------------------------- matrix
def _decode_matrix(values, options):
    n = len(values)
    m = values.reshape(n, 3, 3)
    finite = np.all(np.isfinite(values), axis=1)
    if options.orthonormalize:
        safe = np.where(finite[:, None, None], m, np.eye(3))
        s = np.linalg.svd(safe, compute_uv=False)
        bad = ~finite | (s[:, -1] <= 1e-12 * np.maximum(s[:, 0], np.finfo(float).tiny))
        safe = np.where(bad[:, None, None], np.eye(3), safe)

        def problem(i: int) -> Problem:
            return Problem("matrix has a non-finite element" if not finite[i]
                           else "matrix is singular: no nearest rotation")
        return Decoded(_mx.nearest_rotation(safe), bad, problem)
    bad = _mx.matrix_problems(m)
    return Decoded(np.where(bad[:, None, None], np.eye(3), m), bad,
                   lambda i: _mx.describe_matrix_problem(m[i]))


register(Form(
    "matrix", 9, tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)), _decode_matrix,
    lambda m, o: (m.reshape(len(m), 9), None), frozenset({"orthonormalize"}),
    metavar="R11 … R33", option="matrix",
    help="Rotation matrix, row-major: R11 R12 R13 R21 R22 R23 R31 R32 R33."))


# ------------------------------------------------------- plane rotation
def _decode_angle(values, options):
    rad, invalid, problem = angle_rows(values, options.read_units(FORMS["angle"]), "angle")
    zeros = np.zeros_like(rad[:, 0])
    return Decoded(_opk.opk_to_matrix(np.stack([zeros, zeros, rad[:, 0]], -1)), invalid, problem)


def _encode_angle(matrices, options):
    alpha = np.arctan2(matrices[:, 1, 0] + 0.0, matrices[:, 0, 0])
    return from_radians(np.where(alpha == -np.pi, np.pi, alpha), options.write_units(FORMS["angle"])), None


register(Form(
    "angle", 1, ("alpha",), _decode_angle, _encode_angle, _ANGLES_IN, _ANGLES_OUT,
    metavar="α", option="angle", planar=True,
    help="Plane rotation R(α) for 2-D points (α in --units)."))



# ------------------------------------------------------- rotation vector
def _decode_rotvec(values, options):
    rad, bad_angle, problem = angle_rows(values, options.read_units(FORMS["rotvec"]),
                                         "rotation vector")
    scaled = _scaled(rad)
    theta = np.linalg.norm(scaled, axis=1) * np.max(np.abs(rad), axis=1)
    invalid = bad_angle | ~np.isfinite(theta)
    theta = np.where(invalid, 0.0, theta)
    axis = np.where((theta > 0)[:, None], scaled, np.array([0.0, 0, 1]))

    def why(i: int) -> Problem:
        return problem(i) if bad_angle[i] else Problem("rotation vector: the angle is too large")
    return Decoded(_aa.axis_angle_to_matrix(axis, theta), invalid, why)


def _encode_rotvec(matrices, options):
    axis, angle = _aa.matrix_to_axis_angle(matrices)
    return from_radians(axis * angle[:, None], options.write_units(FORMS["rotvec"])), None


register(Form(
    "rotvec", 3, ("rx", "ry", "rz"), _decode_rotvec, _encode_rotvec, _ANGLES_IN, _ANGLES_OUT,
    metavar="X Y Z", option="rotvec", default_units=AngleUnit.RAD,
    help="Rotation vector: axis × angle, in radians (as OpenCV and OpenSfM store it) "
         "unless --units says otherwise."))


# ------------------------------------------------------- Euler sequences
@functools.lru_cache(maxsize=None)
def euler_form(arg: str) -> Form:
    """The form ``euler:ARG`` (a sequence such as ``ZYX``, or a preset).

    Raises ValueError for an unknown sequence.

    Examples
    --------
    >>> f = euler_form("zxz")
    >>> f.name, f.names(), f.encode(f.decode([[10.0, 20.0, 30.0]]).matrices)[0].round(9).tolist()
    ('euler:zxz', ('a1', 'a2', 'a3'), [[10.0, 20.0, 30.0]])
    """
    from rotcli.math import euler as _eu   # here: only an Euler form needs the module

    seq = _eu.parse_sequence(arg)
    columns = _eu.PRESETS[arg][1] if arg in _eu.PRESETS else ("a1", "a2", "a3")

    def decode(values, options):
        rad, invalid, problem = angle_rows(values, options.read_units(form), "Euler angles")
        return Decoded(_eu.euler_to_matrix(seq, rad), invalid, problem)

    def encode(matrices, options):
        angles, locked = _eu.matrix_to_euler(seq, matrices)
        return from_radians(angles, options.write_units(form)), locked

    form = Form(f"euler:{arg}", 3, columns, decode, encode, _ANGLES_IN, _ANGLES_OUT,
                metavar="SEQ A B C", family="euler", lock_text=_eu.GIMBAL_LOCK_TEXT,
                help=f"Euler angles, sequence {seq}")
    return form


register(Family(
    "euler", 3, euler_form, metavar="SEQ A B C", option="euler",
    help="Euler angles A B C (in --units) of the axis sequence SEQ as scipy spells it: "
         "intrinsic upper case (XYZ = ΩΦΚ, ZYX, ZXZ, ...), extrinsic lower case (xyz, ...); "
         "or a preset: ros-rpy (R P Y = Rz(Y)·Ry(P)·Rx(R)), aerospace (H P R = "
         "Rz(H)·Ry(P)·Rx(R), body to north-east-down)."))
