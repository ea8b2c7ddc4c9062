"""Quaternions of rotation, with q0 the scalar (seed §3.5).

Conventions
-----------
- ``q = q0 + q1·i + q2·j + q3·k``, **q0 is the scalar**; Hamilton algebra:
  ``ij = −ji = k``, ``jk = −kj = i``, ``ki = −ik = j``, ``i² = j² = k² = −1``
  (the seed prints "= −i": an erratum).
- Products (seed): ``q·r = Q(q)·r`` and ``r·q = Q̄(q)·r`` with::

      Q(q) = [[q0, −q1, −q2, −q3],      Q̄(q) = [[q0, −q1, −q2, −q3],
              [q1,  q0, −q3,  q2],              [q1,  q0,  q3, −q2],
              [q2,  q3,  q0, −q1],              [q2, −q3,  q0,  q1],
              [q3, −q2,  q1,  q0]]              [q3,  q2, −q1,  q0]]

- Rotation: ``B = M(q)·A`` where ``[0, B] = q·[0, A]·q⁻¹`` and M(q) is the
  seed's matrix (``r11 = q0² + q1² − q2² − q3²``, ``r12 = 2(q1q2 − q0q3)``, …).
  Composition: ``M(q·r) = M(q)·M(r)``.
- Canonical sign: q and −q are the same rotation; rotcli writes q0 ≥ 0, and
  when q0 = 0 (a half turn) the first non-zero of q1, q2, q3 is made positive.
- Unit check: a quaternion read in must satisfy ``| ‖q‖ − 1 | ≤ 1e-6`` and is
  then renormalised; further off is an error unless ``normalize=True``; the
  zero quaternion is always an error.
- Scalar-last order (x, y, z, w) = (q1, q2, q3, q0) is used by ROS and scipy;
  :func:`from_scalar_last` / :func:`to_scalar_last` convert.
- Matrix → quaternion: Shepperd's method (pick the largest of the trace and the
  diagonal, so no square root of a small number): accurate for every rotation,
  half turns included.

The seed's last block of relations (cos φ·sin κ = …) assumes a scalar-LAST
quaternion and has a sign slip; rotcli never uses it: angles are taken from
the matrix (:func:`rotcli.math.opk.matrix_to_opk`).

Glossary
--------
q, r
    Arrays (..., 4) in scalar-first order (q0, q1, q2, q3).
matrix
    Arrays (..., 3, 3).
"""

from __future__ import annotations

import warnings

import numpy as np

from rotcli.errors import DataError, Problem, RenormalizedWarning

__all__ = [
    "UNIT_TOLERANCE",
    "quat_left_matrix",
    "quat_right_matrix",
    "quat_multiply",
    "quat_conjugate",
    "quat_inverse",
    "quat_to_matrix",
    "matrix_to_quat",
    "canonical_quat",
    "check_unit_quat",
    "quat_norm_problems",
    "describe_quat_problem",
    "from_scalar_last",
    "to_scalar_last",
]

#: A quaternion read in may be off unit length by this much (then renormalised).
UNIT_TOLERANCE = 1e-6
#: Renormalising by more than this (well above rounding of a 17-digit text) warns.
RENORMALIZE_WARN = 1e-12


def _as_quat(q, name: str = "quaternion") -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    if q.ndim < 1 or q.shape[-1] != 4:
        raise ValueError(f"{name}: expected an array of shape (..., 4), got shape {q.shape}")
    return q


def quat_left_matrix(q) -> np.ndarray:
    """Q(q) of the seed, shape (..., 4, 4): ``q·r = Q(q)·r``.

    Examples
    --------
    >>> import numpy as np
    >>> i, j = np.array([0., 1, 0, 0]), np.array([0., 0, 1, 0])
    >>> quat_left_matrix(i) @ j   # i·j = k
    array([0., 0., 0., 1.])
    """
    q0, q1, q2, q3 = np.moveaxis(_as_quat(q), -1, 0)
    rows = [
        [q0, -q1, -q2, -q3],
        [q1, q0, -q3, q2],
        [q2, q3, q0, -q1],
        [q3, -q2, q1, q0],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def quat_right_matrix(q) -> np.ndarray:
    """Q̄(q) of the seed, shape (..., 4, 4): ``r·q = Q̄(q)·r``.

    Examples
    --------
    >>> import numpy as np
    >>> i, j = np.array([0., 1, 0, 0]), np.array([0., 0, 1, 0])
    >>> quat_right_matrix(i) @ j   # j·i = −k
    array([ 0.,  0.,  0., -1.])
    """
    q0, q1, q2, q3 = np.moveaxis(_as_quat(q), -1, 0)
    rows = [
        [q0, -q1, -q2, -q3],
        [q1, q0, q3, -q2],
        [q2, -q3, q0, q1],
        [q3, q2, -q1, q0],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def quat_multiply(q, r) -> np.ndarray:
    """Hamilton product ``q·r`` (= Q(q)·r), broadcast over leading axes.

    Examples
    --------
    >>> quat_multiply([0., 0, 1, 0], [0., 0, 0, 1])   # j·k = i
    array([0., 1., 0., 0.])
    """
    q, r = _as_quat(q), _as_quat(r)
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    r0, r1, r2, r3 = np.moveaxis(r, -1, 0)
    return np.stack(
        [
            q0 * r0 - q1 * r1 - q2 * r2 - q3 * r3,
            q1 * r0 + q0 * r1 - q3 * r2 + q2 * r3,
            q2 * r0 + q3 * r1 + q0 * r2 - q1 * r3,
            q3 * r0 - q2 * r1 + q1 * r2 + q0 * r3,
        ],
        axis=-1,
    )


def quat_conjugate(q) -> np.ndarray:
    """(q0, −q1, −q2, −q3): the inverse of a unit quaternion (seed §3.5).

    Examples
    --------
    >>> quat_conjugate([1., 2, 3, 4])
    array([ 1., -2., -3., -4.])
    """
    q = _as_quat(q)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_inverse(q) -> np.ndarray:
    """q⁻¹ = conj(q) / ‖q‖², so that q·q⁻¹ = 1 for any non-zero q.

    Examples
    --------
    >>> quat_multiply([0., 2, 0, 0], quat_inverse([0., 2, 0, 0]))
    array([1., 0., 0., 0.])
    """
    q = _as_quat(q)
    return quat_conjugate(q) / np.sum(q * q, axis=-1, keepdims=True)


def quat_to_matrix(q) -> np.ndarray:
    """M(q) of the seed for unit quaternions (..., 4) → (..., 3, 3).

    Examples
    --------
    >>> import numpy as np
    >>> c = np.cos(np.pi / 4)
    >>> np.round(quat_to_matrix([c, 0, 0, c]), 12) + 0.0   # 90° about z
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    q0, q1, q2, q3 = np.moveaxis(_as_quat(q), -1, 0)
    out = np.empty(q0.shape + (3, 3))
    out[..., 0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    out[..., 0, 1] = 2 * (q1 * q2 - q0 * q3)
    out[..., 0, 2] = 2 * (q1 * q3 + q0 * q2)
    out[..., 1, 0] = 2 * (q1 * q2 + q0 * q3)
    out[..., 1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    out[..., 1, 2] = 2 * (q2 * q3 - q0 * q1)
    out[..., 2, 0] = 2 * (q3 * q1 - q0 * q2)
    out[..., 2, 1] = 2 * (q3 * q2 + q0 * q1)
    out[..., 2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return out


def canonical_quat(q) -> np.ndarray:
    """Choose the sign of each quaternion: q0 ≥ 0; for q0 = 0 the first
    non-zero of q1, q2, q3 positive.  −0.0 components become +0.0.

    Examples
    --------
    >>> canonical_quat([-0.5, 0.5, -0.5, 0.5])
    array([ 0.5, -0.5,  0.5, -0.5])
    >>> canonical_quat([0.0, 0.0, -1.0, 0.0])
    array([0., 0., 1., 0.])
    """
    q = _as_quat(q)
    # Sign from the first non-zero component (q0 first): positive it must be.
    nonzero = q != 0
    first = np.argmax(nonzero, axis=-1)
    lead = np.take_along_axis(q, first[..., None], axis=-1)
    sign = np.where(lead < 0, -1.0, 1.0)
    return q * sign + 0.0


def check_unit_quat(q, *, normalize: bool = False, source: str | None = None) -> np.ndarray:
    """Validate quaternions read in and return them renormalised to unit length.

    Parameters
    ----------
    q : array_like (..., 4)
    normalize : bool
        Accept any non-zero norm (``--normalize``).
    source : str, optional
        Where the quaternion came from, for the error message (``--quat``).

    Raises
    ------
    DataError
        Zero quaternion, non-finite values, or ``| ‖q‖ − 1 | > 1e-6`` without
        ``normalize``.

    Examples
    --------
    >>> check_unit_quat([1.0, 0, 0, 0])
    array([1., 0., 0., 0.])
    """
    q = _as_quat(q)
    norm = np.linalg.norm(q, axis=-1)
    bad = quat_norm_problems(q, normalize=normalize)
    if np.any(bad):
        first = np.flatnonzero(np.ravel(bad))[0]
        n = float(np.ravel(norm)[first])
        raise DataError(describe_quat_problem(n).text(), source=source)
    if np.any(np.abs(norm - 1.0) > RENORMALIZE_WARN):
        warnings.warn("quaternion renormalised to unit length", RenormalizedWarning, stacklevel=2)
    return q / norm[..., None]


def quat_norm_problems(q, *, normalize: bool = False) -> np.ndarray:
    """Boolean mask (...,): quaternions that cannot be accepted (zero or
    non-finite; or off unit length by more than UNIT_TOLERANCE unless
    ``normalize``).

    Examples
    --------
    >>> quat_norm_problems([[1.0, 0, 0, 0], [0.9, 0, 0, 0], [0.0, 0, 0, 0]])
    array([False,  True,  True])
    """
    q = _as_quat(q)
    norm = np.linalg.norm(q, axis=-1)
    bad = ~np.isfinite(norm) | (norm == 0)
    if not normalize:
        bad |= np.abs(norm - 1.0) > UNIT_TOLERANCE
    return bad


def describe_quat_problem(norm: float) -> Problem:
    """Why a quaternion of this norm is refused (see :func:`quat_norm_problems`).

    Examples
    --------
    >>> describe_quat_problem(2.0).text(cli=True)
    'quaternion is not unit: norm 2 (allowed 1 ± 1e-06); use --normalize to accept it'
    """
    if norm == 0:
        return Problem("the zero quaternion is not a rotation")
    if not np.isfinite(norm):
        return Problem("quaternion has a non-finite component")
    return Problem(f"quaternion is not unit: norm {norm:.9g} (allowed 1 ± {UNIT_TOLERANCE:g}); "
                   "use {repair} to accept it", "normalize")


def matrix_to_quat(matrix) -> np.ndarray:
    """Unit quaternions (scalar first, canonical sign) from rotation matrices.

    Shepperd's method: of 4q0² = 1 + tr R, 4q1² = 1 + r11 − r22 − r33, … the
    largest is used for the square root and the others follow from the
    off-diagonal sums and differences, so accuracy is uniform over all
    rotations, half turns included.

    Examples
    --------
    >>> import numpy as np
    >>> matrix_to_quat(np.diag([1.0, -1.0, -1.0]))   # half turn about x
    array([0., 1., 0., 0.])
    """
    m = np.asarray(matrix, dtype=np.float64)
    if m.ndim < 2 or m.shape[-2:] != (3, 3):
        raise ValueError(f"matrix: expected an array of shape (..., 3, 3), got shape {m.shape}")
    r11, r12, r13 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    r21, r22, r23 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    r31, r32, r33 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    trace = r11 + r22 + r33
    # Four candidate 4·qi² values; pick the largest per matrix.
    cand = np.stack([trace, r11, r22, r33], axis=-1)
    choice = np.argmax(cand, axis=-1)
    q = np.empty(m.shape[:-2] + (4,))

    c0 = choice == 0
    s = np.sqrt(1.0 + trace[c0]) * 2  # s = 4 q0
    q[c0] = np.stack([0.25 * s, (r32[c0] - r23[c0]) / s, (r13[c0] - r31[c0]) / s,
                      (r21[c0] - r12[c0]) / s], axis=-1)
    c1 = choice == 1
    s = np.sqrt(1.0 + r11[c1] - r22[c1] - r33[c1]) * 2  # s = 4 q1
    q[c1] = np.stack([(r32[c1] - r23[c1]) / s, 0.25 * s, (r12[c1] + r21[c1]) / s,
                      (r13[c1] + r31[c1]) / s], axis=-1)
    c2 = choice == 2
    s = np.sqrt(1.0 - r11[c2] + r22[c2] - r33[c2]) * 2  # s = 4 q2
    q[c2] = np.stack([(r13[c2] - r31[c2]) / s, (r12[c2] + r21[c2]) / s, 0.25 * s,
                      (r23[c2] + r32[c2]) / s], axis=-1)
    c3 = choice == 3
    s = np.sqrt(1.0 - r11[c3] - r22[c3] + r33[c3]) * 2  # s = 4 q3
    q[c3] = np.stack([(r21[c3] - r12[c3]) / s, (r13[c3] + r31[c3]) / s,
                      (r23[c3] + r32[c3]) / s, 0.25 * s], axis=-1)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return canonical_quat(q)


def from_scalar_last(q) -> np.ndarray:
    """(x, y, z, w) → (q0, q1, q2, q3) = (w, x, y, z).

    Examples
    --------
    >>> from_scalar_last([1., 2, 3, 4])
    array([4., 1., 2., 3.])
    """
    return np.roll(_as_quat(q), 1, axis=-1)


def to_scalar_last(q) -> np.ndarray:
    """(q0, q1, q2, q3) → (x, y, z, w) = (q1, q2, q3, q0).

    Examples
    --------
    >>> to_scalar_last([4., 1, 2, 3])
    array([1., 2., 3., 4.])
    """
    return np.roll(_as_quat(q), -1, axis=-1)
