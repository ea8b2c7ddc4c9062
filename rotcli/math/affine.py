"""A general 3-D affine map ``X = A·x + b`` (PROJ's ``+proj=affine``).

Conventions
-----------
- ``matrix`` A is (3, 3) row-major, PROJ's ``s11 … s33``; ``offset`` b is
  PROJ's ``xoff, yoff, zoff``.
- Inverse ``x = A⁻¹·(X − b)`` (A must be invertible).
- When A is a scaled rotation (``A = k·R``, R proper), the map is a
  similarity and :meth:`Affine.as_similarity_parts` returns (R, b, k).

Glossary
--------
matrix, A
    (3, 3) float64.
offset, b
    (3,) float64.
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError
from rotcli.record import record

__all__ = ["Affine"]

#: How close A/k must be to a rotation (max |RᵀR − I|) to count as a similarity.
SIMILARITY_TOLERANCE = 1e-9


@record(frozen=True, eq=False)
class Affine:
    """``X = A·x + b``.

    Examples
    --------
    >>> a = Affine([[2, 0, 0], [0, 2, 0], [0, 0, 2]], [1, 0, 0])
    >>> a.apply([[1.0, 1.0, 1.0]]).tolist(), a.apply([[3.0, 2.0, 2.0]], inverse=True).tolist()
    ([[3.0, 2.0, 2.0]], [[1.0, 1.0, 1.0]])
    >>> r, b, k = a.as_similarity_parts()
    >>> round(k, 12)
    2.0
    """

    matrix: np.ndarray
    offset: np.ndarray

    def __post_init__(self) -> None:
        m = np.array(self.matrix, dtype=np.float64)
        b = np.array(self.offset, dtype=np.float64)
        if m.shape != (3, 3) or b.shape != (3,):
            raise DataError(f"affine: expected a 3×3 matrix and 3 offsets, got {m.shape}, {b.shape}")
        if not (np.all(np.isfinite(m)) and np.all(np.isfinite(b))):
            raise DataError("affine: expected finite numbers")
        if abs(np.linalg.det(m)) <= 1e-300 or np.linalg.cond(m) > 1e12:
            raise DataError("affine: the matrix is singular (the map has no inverse)")
        m.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, "matrix", m)
        object.__setattr__(self, "offset", b)

    def apply(self, points, *, inverse: bool = False) -> np.ndarray:
        """Forward ``A·x + b`` or inverse ``A⁻¹·(X − b)`` on (N, 3) or (3,) points."""
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[-1:] != (3,):
            raise DataError(f"affine: points must have 3 coordinates, got shape {pts.shape}")
        if inverse:
            return np.linalg.solve(self.matrix, (pts - self.offset).T).T
        return pts @ self.matrix.T + self.offset

    def as_similarity_parts(self):
        """(R, b, k) when ``A = k·R`` with R a proper rotation, else None.

        Examples
        --------
        >>> Affine([[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0]).as_similarity_parts() is None
        True
        """
        det = float(np.linalg.det(self.matrix))
        if det <= 0:
            return None
        k = float(np.cbrt(det))
        r = self.matrix / k
        if float(np.max(np.abs(r.T @ r - np.eye(3)))) > SIMILARITY_TOLERANCE:
            return None
        return r, self.offset, k
