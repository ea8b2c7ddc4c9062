"""Euler angles of every axis sequence, and the camera attitudes built on them.

Conventions
-----------
- A sequence is three axis letters as scipy spells them: upper case is
  **intrinsic** (``"XYZ"``: R = R_X(a)·R_Y(b)·R_Z(c), each turn about the
  axis as already turned), lower case is **extrinsic** (``"xyz"``:
  R = R_z(c)·R_y(b)·R_x(a), each turn about the fixed axes).  Six Tait–Bryan
  sequences (three different axes) and six proper Euler sequences (first =
  third), in each case: 24 conventions.  Elementary rotations are those of
  SPEC §1 (R_Ω, R_Φ, R_Κ), so ``"XYZ"`` is ΩΦΚ (:mod:`rotcli.math.opk`) and
  equals scipy's ``Rotation.from_euler(seq, …)`` for every ``seq``.
- Quarter turns are exact (:func:`rotcli.math.opk.sin_cos`); every other
  sequence is an axis permutation of ``XYZ`` or ``XYX`` (entries moved, never
  recomputed), so it inherits that exactness.
- Angles written: first and third in (−π, π]; middle in [−π/2, π/2]
  (Tait–Bryan) or [0, π] (proper Euler).
- Gimbal lock (middle angle at ±π/2, or at 0 or π for proper Euler; detected
  when its cosine, resp. sine, is ≤ ``GIMBAL_LOCK_COS`` = 1e-9, as for ΩΦΚ):
  the first and third angles are not unique; like scipy, the **third** is set
  to 0 and the first takes the whole turn.  (``--to opk`` keeps SPEC §1
  instead: Ω = 0.)
- Presets (:data:`PRESETS`): ``ros-rpy`` (R, P, Y) = R_z(Y)·R_y(P)·R_x(R),
  extrinsic ``xyz``; ``aerospace`` (H, P, R) = R_Z(H)·R_Y(P)·R_X(R),
  intrinsic ``ZYX``, body → north-east-down.
- Camera attitudes in the local north-east-down frame (no CRS needed here;
  the meridian convergence is :mod:`rotcli.geodesy.attitude`'s):
  *ypr* (Pix4D) is ``ZYX``: ``C_nb = R_Z(yaw)·R_Y(pitch)·R_X(roll)`` with the
  body frame b = (forward, right, down), nadir at (0, 0, 0).
  *gimbal* (DJI ``GimbalYaw/Pitch/RollDegree``) is ``ZYX`` of the gimbal
  camera frame g = (optical axis, image right, image down):
  ``C_ng = R_Z(ψ)·R_Y(θ)·R_X(φ)``; since g = b turned by −90° about y
  (``C_gb`` below), ``C_nb = C_ng·R_Y(90°)``.  So roll turns the image
  about the optical axis; at nadir (θ = −90°) that is the vertical, and
  gimbal (ψ, −90°, ρ) is (ψ + ρ, −90°, 0); with roll = 0 ypr pitch = gimbal
  pitch + 90°.

All angles are in radians; arrays (N, 3) → (N, 3, 3) and back.

Glossary
--------
seq
    An axis sequence, ``"XYZ"`` … ``"zyz"``, or a preset name.
locked
    Boolean array (N,): gimbal lock of the angles written.

Examples
--------
>>> import numpy as np
>>> R = euler_to_matrix("ZYX", np.radians([[90.0, 0.0, 0.0]]))
>>> (R[0] + 0.0).tolist()
[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
>>> angles, locked = matrix_to_euler("zxz", R)
>>> np.degrees(angles).round(12).tolist(), locked.tolist()
([[90.0, 0.0, 0.0]], [True])
"""

from __future__ import annotations

import math

import numpy as np

from rotcli.math.opk import GIMBAL_LOCK_COS, NEAR_LOCK_COS, matrix_to_opk, opk_to_matrix, sin_cos
from rotcli.math.units import wrap_half_open

__all__ = [
    "SEQUENCES",
    "PRESETS",
    "GIMBAL_LOCK_TEXT",
    "parse_sequence",
    "euler_to_matrix",
    "matrix_to_euler",
    "ypr_matrix",
    "matrix_to_ypr",
    "canonical_ypr",
    "gimbal_matrix",
    "matrix_to_gimbal",
    "gimbal_to_ypr",
    "ypr_to_gimbal",
]

_AXES = "XYZ"
_TAIT_BRYAN = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_PROPER = ("XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ")
#: The 24 sequences: 12 intrinsic (upper case) and 12 extrinsic (lower case).
SEQUENCES = (*_TAIT_BRYAN, *_PROPER, *(s.lower() for s in _TAIT_BRYAN + _PROPER))
#: Named presets: name -> (sequence, column names).
PRESETS = {"ros-rpy": ("xyz", ("roll", "pitch", "yaw")),
           "aerospace": ("ZYX", ("heading", "pitch", "roll"))}
GIMBAL_LOCK_TEXT = ("gimbal lock (middle angle at its limit): the first and third angles are "
                    "not unique; the third set to 0")


def parse_sequence(seq: str) -> str:
    """The axis sequence of ``seq`` (a sequence or a preset); ValueError otherwise.

    Examples
    --------
    >>> parse_sequence("ros-rpy"), parse_sequence("ZXZ")
    ('xyz', 'ZXZ')
    """
    if seq in PRESETS:
        return PRESETS[seq][0]
    if seq not in SEQUENCES:
        raise ValueError(f"unknown Euler sequence {seq!r}: three axes as scipy spells them, "
                         "upper case intrinsic (XYZ, ZYX, ZXZ, ...), lower case extrinsic "
                         f"(xyz, ...), or a preset ({', '.join(PRESETS)})")
    return seq


def _intrinsic(seq: str) -> tuple[tuple[int, int, int], float, bool, bool]:
    """(axes placed as x, y, z of the base, parity sign, proper, extrinsic)."""
    seq = parse_sequence(seq)
    extrinsic = seq.islower()
    letters = seq.upper()[::-1] if extrinsic else seq.upper()
    i, j = _AXES.index(letters[0]), _AXES.index(letters[1])
    proper = letters[0] == letters[2]
    k = 3 - i - j if proper else _AXES.index(letters[2])
    sign = 1.0 if (j - i) % 3 == 1 else -1.0      # cyclic (x→y→z) or not
    return (i, j, k), sign, proper, extrinsic


def _xyx_matrix(a: np.ndarray) -> np.ndarray:
    """R_X(a)·R_Y(b)·R_X(c), (N, 3) radians → (N, 3, 3)."""
    s, c = sin_cos(a)
    sa, sb, sc = s[:, 0], s[:, 1], s[:, 2]
    ca, cb, cc = c[:, 0], c[:, 1], c[:, 2]
    out = np.empty(a.shape[:1] + (3, 3))
    out[:, 0] = np.stack([cb, sb * sc, sb * cc], -1)
    out[:, 1] = np.stack([sa * sb, ca * cc - sa * cb * sc, -ca * sc - sa * cb * cc], -1)
    out[:, 2] = np.stack([-ca * sb, sa * cc + ca * cb * sc, -sa * sc + ca * cb * cc], -1)
    return out


def _place(m: np.ndarray, axes) -> np.ndarray:
    """P·M·Pᵀ with P = [e_i, e_j, e_k]: entries moved, not recomputed."""
    out = np.empty_like(m)
    idx = np.asarray(axes)
    out[:, idx[:, None], idx[None, :]] = m
    return out


def euler_to_matrix(seq: str, angles) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of Euler angles (N, 3) in radians.

    Examples
    --------
    >>> import numpy as np
    >>> euler_to_matrix("xyz", np.radians([[0.0, 0.0, 90.0]]))[0, 0].tolist()
    [0.0, -1.0, 0.0]
    """
    a = np.asarray(angles, dtype=np.float64).reshape(-1, 3)
    axes, sign, proper, extrinsic = _intrinsic(seq)
    if extrinsic:
        a = a[:, ::-1]
    base = _xyx_matrix(sign * a) if proper else opk_to_matrix(sign * a)
    return _place(base, axes) if axes != (0, 1, 2) else base


def _base_xyz(m: np.ndarray, zero_first: bool):
    if zero_first:
        return matrix_to_opk(m, warn=False, return_locked=True)
    r11, r12, r13 = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    r21, r22, r23 = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2]
    r31, r32, r33 = m[:, 2, 0], m[:, 2, 1], m[:, 2, 2]
    cos_b = np.hypot(r11, r12)
    locked = cos_b <= GIMBAL_LOCK_COS
    b = np.where(locked, np.copysign(np.pi / 2, r13), np.arctan2(r13, cos_b))
    c = np.where(locked, 0.0, np.arctan2(-r12 + 0.0, r11))
    # the first angle consistent with the third: R·R_Z(c)ᵀ = R_X(a)·R_Y(b), column 2
    sc, cc = np.sin(c), np.cos(c)
    a = np.where(cos_b < NEAR_LOCK_COS, np.arctan2(sc * r31 + cc * r32 + 0.0, sc * r21 + cc * r22),
                 np.arctan2(-r23 + 0.0, r33))
    return np.stack([wrap_half_open(a), b, wrap_half_open(c)], -1), locked


def _base_xyx(m: np.ndarray, zero_first: bool):
    r11, r12, r13 = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    r21, r22, r23 = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2]
    r31, r32, r33 = m[:, 2, 0], m[:, 2, 1], m[:, 2, 2]
    sin_b = np.hypot(r12, r13)
    locked = sin_b <= GIMBAL_LOCK_COS
    b = np.where(locked, np.where(r11 < 0, np.pi, 0.0), np.arctan2(sin_b, r11))
    near = sin_b < NEAR_LOCK_COS
    if zero_first:
        a = np.where(locked, 0.0, np.arctan2(r21 + 0.0, -r31 + 0.0))
        sa, ca = np.sin(a), np.cos(a)     # R_X(a)ᵀ·R = R_Y(b)·R_X(c), row 2
        c = np.where(near, np.arctan2(-(ca * r23 + sa * r33) + 0.0, ca * r22 + sa * r32),
                     np.arctan2(r12 + 0.0, r13 + 0.0))
    else:
        c = np.where(locked, 0.0, np.arctan2(r12 + 0.0, r13 + 0.0))
        sc, cc = np.sin(c), np.cos(c)     # R·R_X(c)ᵀ = R_X(a)·R_Y(b), column 2
        a = np.where(near, np.arctan2(cc * r32 - sc * r33 + 0.0, cc * r22 - sc * r23),
                     np.arctan2(r21 + 0.0, -r31 + 0.0))
    return np.stack([wrap_half_open(a), b, wrap_half_open(c)], -1), locked


def matrix_to_euler(seq: str, matrix) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles (N, 3) in radians and the lock mask (N,) of rotation matrices.

    Ranges and the lock rule (third angle 0) are in the module docstring.

    Examples
    --------
    >>> import numpy as np
    >>> R = euler_to_matrix("ZXZ", np.radians([[10.0, 20.0, 30.0]]))
    >>> angles, locked = matrix_to_euler("ZXZ", R)
    >>> np.degrees(angles).round(9).tolist(), locked.tolist()
    ([[10.0, 20.0, 30.0]], [False])
    """
    m = np.asarray(matrix, dtype=np.float64).reshape(-1, 3, 3)
    axes, sign, proper, extrinsic = _intrinsic(seq)
    base = m[:, np.asarray(axes)[:, None], np.asarray(axes)[None, :]]
    # the angle zeroed at a lock is the third as written: the first intrinsic one if extrinsic
    a, locked = (_base_xyx if proper else _base_xyz)(base, zero_first=extrinsic)
    if sign < 0:
        a = -a
        if proper:   # R_i(a)R_j(−b)R_i(c) = R_i(a+π)R_j(b)R_i(c+π); R_j(−π) = R_j(π)
            turn = ((a[:, 1] < 0) & (a[:, 1] > -np.pi))[:, None]
            a = np.where(turn, a + [np.pi, 0.0, np.pi], a) * [1.0, 0.0, 1.0] + [0.0, 1.0, 0.0] * np.abs(a)
        a = np.stack([wrap_half_open(a[:, 0]), a[:, 1], wrap_half_open(a[:, 2])], -1)
    if extrinsic:
        a = a[:, ::-1]
    return a + 0.0, locked


# ------------------------------------------------------------ camera attitudes
#: R_Y(90°): the gimbal camera frame g (optical axis, right, down) of DJI in the
#: body frame b (forward, right, down) at gimbal pitch −90°: C_nb = C_ng·R_Y(90°).
_RY_90 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def ypr_matrix(ypr) -> np.ndarray:
    """Pix4D ``C_nb = R_Z(yaw)·R_Y(pitch)·R_X(roll)``: body → north-east-down, (N, 3, 3).

    Examples
    --------
    >>> import numpy as np
    >>> (ypr_matrix(np.radians([[90.0, 0.0, 0.0]]))[0] @ [1.0, 0.0, 0.0]).tolist()
    [0.0, 1.0, 0.0]
    """
    return euler_to_matrix("ZYX", ypr)


def matrix_to_ypr(c_nb) -> tuple[np.ndarray, np.ndarray]:
    """(yaw, pitch, roll) of C_nb, and the lock mask (|pitch| = 90°: roll = 0)."""
    return matrix_to_euler("ZYX", c_nb)


def canonical_ypr(ypr) -> tuple[np.ndarray, np.ndarray]:
    """The same attitudes with yaw, roll in (−π, π] and pitch in [−π/2, π/2]; and the lock mask.

    Examples
    --------
    >>> import numpy as np
    >>> ypr, locked = canonical_ypr(np.radians([[10.0, 120.0, 0.0]]))
    >>> np.degrees(ypr).round(9).tolist()
    [[-170.0, 60.0, 180.0]]
    """
    return matrix_to_ypr(ypr_matrix(ypr))


def gimbal_matrix(gimbal) -> np.ndarray:
    """C_nb (body → NED, as for ypr) of DJI gimbal angles: ``R_Z(ψ)·R_Y(θ)·R_X(φ)·R_Y(90°)``.

    Examples
    --------
    >>> import numpy as np
    >>> bool(np.allclose(gimbal_matrix(np.radians([[30.0, -90.0, 5.0]])),
    ...                  ypr_matrix(np.radians([[35.0, 0.0, 0.0]]))))
    True
    """
    return euler_to_matrix("ZYX", gimbal) @ _RY_90


def matrix_to_gimbal(c_nb) -> tuple[np.ndarray, np.ndarray]:
    """DJI gimbal angles of C_nb: yaw, roll in (−π, π], pitch in [−π/2, π/2]; and the
    lock mask (pitch ±90°, nadir or zenith: roll = 0 and yaw holds the whole turn)."""
    m = np.asarray(c_nb, dtype=np.float64).reshape(-1, 3, 3)
    return matrix_to_euler("ZYX", m @ _RY_90.T)


def gimbal_to_ypr(gimbal) -> tuple[np.ndarray, np.ndarray]:
    """DJI gimbal (yaw, pitch, roll) → Pix4D ypr, and the ypr lock mask.

    Examples
    --------
    >>> import numpy as np
    >>> ypr, locked = gimbal_to_ypr(np.radians([[45.0, -90.0, 10.0]]))
    >>> np.degrees(ypr).round(9).tolist()
    [[55.0, 0.0, 0.0]]
    """
    return matrix_to_ypr(gimbal_matrix(gimbal))


def ypr_to_gimbal(ypr) -> tuple[np.ndarray, np.ndarray]:
    """Pix4D ypr → DJI gimbal (yaw, pitch, roll), and the gimbal lock mask.

    Examples
    --------
    >>> import numpy as np
    >>> g, locked = ypr_to_gimbal(np.radians([[45.0, 30.0, 0.0]]))
    >>> np.degrees(g).round(9).tolist(), locked.tolist()
    ([[45.0, -60.0, 0.0]], [False])
    """
    return matrix_to_gimbal(ypr_matrix(ypr))
