"""Axis–angle form of a rotation (seed §3.5, second parametrisation).

Conventions
-----------
- A rotation by θ about an axis with direction cosines (α, β, γ), positive
  counter-clockwise looking from the axis tip towards the origin (right-hand
  rule), so that the rotation about z by θ equals R_Κ(θ).
- Rodrigues: ``R = I + sin θ·K + (1 − cos θ)·K²`` with K the cross-product
  matrix of the unit axis.
- Reading: any non-zero axis vector is accepted and normalised; the zero axis
  is accepted only with θ = 0 (the identity).
- Writing: θ in [0, π] and a unit axis. For the identity (θ = 0) the axis is
  written as (0, 0, 1). For θ = π (a half turn) the axis sign is canonical:
  its first non-zero component is positive.

Glossary
--------
axis
    Array (..., 3).
angle
    Array (...,) in radians.
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError
from rotcli.math.opk import sin_cos
from rotcli.math.quaternion import matrix_to_quat

__all__ = ["IDENTITY_AXIS", "axis_angle_to_matrix", "matrix_to_axis_angle", "axis_angle_problems"]

#: The axis written for the identity rotation (θ = 0).
IDENTITY_AXIS = (0.0, 0.0, 1.0)


def axis_angle_problems(axis, angle) -> np.ndarray:
    """Boolean mask (...,): zero axis with non-zero angle, or non-finite values."""
    axis = np.asarray(axis, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)
    norm = np.linalg.norm(axis, axis=-1)
    return ~np.isfinite(norm) | ~np.isfinite(angle) | ((norm == 0) & (angle != 0))


def axis_angle_to_matrix(axis, angle, *, source: str | None = None) -> np.ndarray:
    """Rotation matrices from axes (..., 3) and angles (...,) in radians.

    Examples
    --------
    >>> import numpy as np
    >>> np.round(axis_angle_to_matrix([0, 0, 2], np.pi / 2), 12) + 0.0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    axis = np.asarray(axis, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)
    if axis.ndim < 1 or axis.shape[-1] != 3:
        raise ValueError(f"axis: expected an array of shape (..., 3), got shape {axis.shape}")
    if np.any(axis_angle_problems(axis, angle)):
        raise DataError("axis-angle: the axis is zero (or not finite) but the angle is not 0",
                        source=source)
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    unit = np.where(norm > 0, axis / np.where(norm > 0, norm, 1.0), 0.0)
    x, y, z = np.moveaxis(unit, -1, 0)
    s, c = sin_cos(angle)   # exact for quarter turns, like the ΩΦΚ matrices
    t = 1.0 - c
    out = np.empty(np.broadcast_shapes(x.shape, c.shape) + (3, 3))
    out[..., 0, 0] = c + t * x * x
    out[..., 0, 1] = t * x * y - s * z
    out[..., 0, 2] = t * x * z + s * y
    out[..., 1, 0] = t * x * y + s * z
    out[..., 1, 1] = c + t * y * y
    out[..., 1, 2] = t * y * z - s * x
    out[..., 2, 0] = t * x * z - s * y
    out[..., 2, 1] = t * y * z + s * x
    out[..., 2, 2] = c + t * z * z
    return out


def matrix_to_axis_angle(matrix) -> tuple[np.ndarray, np.ndarray]:
    """(axis (..., 3), angle (...,) in [0, π]) from rotation matrices.

    Goes through the canonical quaternion (q0 ≥ 0): ``θ = 2·atan2(‖v‖, q0)``
    and axis = v/‖v‖, which stays accurate near 0 and near π.

    Examples
    --------
    >>> import numpy as np
    >>> axis, angle = matrix_to_axis_angle(np.diag([-1.0, 1.0, -1.0]))
    >>> axis, float(np.degrees(angle))
    (array([0., 1., 0.]), 180.0)
    >>> axis, angle = matrix_to_axis_angle(axis_angle_to_matrix([0, -1, -1], np.pi))
    >>> axis.round(6) + 0.0, float(np.degrees(angle))
    (array([0.      , 0.707107, 0.707107]), 180.0)
    """
    q = matrix_to_quat(matrix)
    v = q[..., 1:]
    vnorm = np.hypot(np.hypot(v[..., 0], v[..., 1]), v[..., 2])   # no underflow for tiny angles
    angle = 2.0 * np.arctan2(vnorm, q[..., 0])
    safe = np.where(vnorm > 0, vnorm, 1.0)[..., None]
    axis = np.where(vnorm[..., None] > 0, v / safe, np.asarray(IDENTITY_AXIS))
    # A half turn: q0 is 0 only up to rounding (~1e-17, of either sign), so the
    # canonical quaternion does not fix the axis sign; where θ comes out as π,
    # make the first non-zero axis component positive (θ about a = θ about −a).
    first = np.argmax(axis != 0, axis=-1)
    lead = np.take_along_axis(axis, first[..., None], axis=-1)
    flip = (angle == np.pi)[..., None] & (lead < 0)
    axis = np.where(flip, -axis, axis)
    return axis + 0.0, angle
