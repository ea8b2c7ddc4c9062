"""Checks and repair of rotation matrices read in.

Conventions
-----------
- A matrix read in (``--matrix``, a parameter file, a batch row) must be a
  proper rotation: ``max|RᵀR − I| ≤ 1e-6`` and ``det R > 0``.
- ``--orthonormalize`` replaces it by the nearest rotation in the Frobenius
  norm: ``U·diag(1, 1, det(U·Vᵀ))·Vᵀ`` from the SVD ``M = U·S·Vᵀ``
  (never a reflection).
- Matrices are row-major: ``r11 r12 r13 r21 … r33`` is
  ``[[r11, r12, r13], [r21, r22, r23], [r31, r32, r33]]``.

Glossary
--------
matrix
    Array (..., 3, 3) (or (..., 2, 2) for plane rotations).
orthonormality_error
    ``max|RᵀR − I|`` over the elements of one matrix.
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError, Problem

__all__ = [
    "ORTHONORMAL_TOLERANCE",
    "orthonormality_error",
    "matrix_problems",
    "describe_matrix_problem",
    "check_rotation_matrix",
    "nearest_rotation",
]

#: Largest accepted ``max|RᵀR − I|`` of a matrix read in.
ORTHONORMAL_TOLERANCE = 1e-6


def _as_square(matrix) -> np.ndarray:
    m = np.asarray(matrix, dtype=np.float64)
    if m.ndim < 2 or m.shape[-1] != m.shape[-2] or m.shape[-1] not in (2, 3):
        raise ValueError(f"matrix: expected an array of shape (..., 3, 3) or (..., 2, 2), "
                         f"got shape {m.shape}")
    return m


def orthonormality_error(matrix) -> np.ndarray:
    """``max|RᵀR − I|`` per matrix, shape (...,).

    Examples
    --------
    >>> float(orthonormality_error(np.eye(3)))
    0.0
    """
    m = _as_square(matrix)
    gram = np.swapaxes(m, -1, -2) @ m
    return np.max(np.abs(gram - np.eye(m.shape[-1])), axis=(-2, -1))


def matrix_problems(matrix, *, tolerance: float = ORTHONORMAL_TOLERANCE) -> np.ndarray:
    """Boolean mask (...,): matrices that are not proper rotations.

    Examples
    --------
    >>> matrix_problems(np.stack([np.eye(3), np.diag([1.0, 1.0, -1.0])]))
    array([False,  True])
    """
    m = _as_square(matrix)
    finite = np.all(np.isfinite(m), axis=(-2, -1))
    safe = np.where(finite[..., None, None], m, 0.0)
    return ~finite | (orthonormality_error(safe) > tolerance) | (np.linalg.det(safe) <= 0)


def describe_matrix_problem(matrix) -> Problem:
    """Why a single matrix fails the checks (library or CLI wording: :class:`Problem`).

    Examples
    --------
    >>> describe_matrix_problem(np.diag([1.0, 1.0, -1.0])).text()
    'matrix is not a rotation: det = -1 (must be +1; a reflection has -1); use orthonormalize=True for the nearest rotation'
    """
    m = _as_square(matrix)
    if not np.all(np.isfinite(m)):
        return Problem("matrix has a non-finite element")
    err = float(orthonormality_error(m))
    det = float(np.linalg.det(m))
    if err > ORTHONORMAL_TOLERANCE:
        return Problem(f"matrix is not orthonormal: max|R^T R - I| = {err:.3g} "
                       f"(allowed {ORTHONORMAL_TOLERANCE:g}); use {{repair}} for the nearest rotation",
                       "orthonormalize")
    return Problem(f"matrix is not a rotation: det = {det:.9g} (must be +1; a reflection has -1); "
                   "use {repair} for the nearest rotation", "orthonormalize")


def check_rotation_matrix(matrix, *, orthonormalize: bool = False,
                          source: str | None = None) -> np.ndarray:
    """Validate rotation matrices read in; optionally repair them.

    Parameters
    ----------
    matrix : array_like (..., 3, 3)
    orthonormalize : bool
        Return the nearest rotation instead of checking (``--orthonormalize``).
        A singular matrix or non-finite values are errors even then.
    source : str, optional
        Where the matrix came from, for the error message.

    Examples
    --------
    >>> R = check_rotation_matrix([[1, 0, 0], [0, 1, 1e-3], [0, 0, 1]], orthonormalize=True)
    >>> bool(orthonormality_error(R) < 1e-15)
    True
    """
    m = _as_square(matrix)
    if orthonormalize:
        if not np.all(np.isfinite(m)):
            raise DataError("matrix has a non-finite element", source=source)
        return nearest_rotation(m, source=source)
    bad = matrix_problems(m)
    if np.any(bad):
        first = np.flatnonzero(np.ravel(bad))[0]
        flat = np.reshape(m, (-1,) + m.shape[-2:])
        raise DataError(describe_matrix_problem(flat[first]).text(), source=source)
    return m


def nearest_rotation(matrix, *, source: str | None = None) -> np.ndarray:
    """The rotation nearest to each matrix (Frobenius norm), by SVD.

    Raises DataError for a (numerically) singular matrix: no unique nearest rotation.

    Examples
    --------
    >>> R = nearest_rotation(np.diag([2.0, 2.0, 2.0]))
    >>> np.allclose(R, np.eye(3))
    True
    """
    m = _as_square(matrix)
    u, s, vt = np.linalg.svd(m)
    if np.any(s[..., -1] <= 1e-12 * np.maximum(s[..., 0], np.finfo(float).tiny)):
        raise DataError("matrix is singular: no nearest rotation", source=source)
    d = np.sign(np.linalg.det(u @ vt))
    u = u.copy()
    u[..., :, -1] *= d[..., None]
    return u @ vt
