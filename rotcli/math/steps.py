"""The arithmetic order of a point map, written down once for every engine.

Conventions
-----------
An :class:`AffineSteps` maps each point ``x`` (k coordinates) to ``m`` values
in exactly this order of IEEE double operations, each rounded once::

    d_j = x_j − a_j                                   (only when ``pre`` is given)
    p_i = ((M_i0·d_0 + M_i1·d_1) + M_i2·d_2) + …      (left to right)
    q_i = p_i · s   or   p_i / s                      (only when s ≠ 1)
    y_i = q_i + b_i                                   (only when ``post`` is given)

so the forward similarity ``X = T + s·R·x`` is ``M = R``, ``post = T``, ``×s``,
and its inverse ``x = Rᵀ·(X − T)/s`` is ``pre = T``, ``M = Rᵀ``, ``÷s``.  The
numpy code here (:meth:`AffineSteps.apply`, :func:`matrix_product`) and the C
kernel (``rotcli/io/csrc/affine.c``, built without fused multiply-add) perform the
same operations in the same order, so every engine gives the same bits, and a
point's result does not depend on how many points come with it.  (``pts @ M.T``
does not guarantee that: BLAS kernels fuse multiply-adds for some batch sizes
and not for others.)

Glossary
--------
k, m
    Coordinates read per point, values written per point.
pre, a
    (k,) subtracted first, or None.
matrix, M
    (m, k).
scale, s; divide
    ``q = p·s`` (``divide`` False) or ``q = p/s`` (True); nothing when s = 1.
post, b
    (m,) added last, or None.
"""

from __future__ import annotations

import numpy as np

from rotcli.record import record

__all__ = ["AffineSteps", "PointMap", "matrix_product"]


def matrix_product(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``M·x`` for every point, summed left to right: ``(M_i0·x_0 + M_i1·x_1) + M_i2·x_2``.

    ``matrix`` (m, k), ``points`` (..., k); returns (..., m).

    Examples
    --------
    >>> matrix_product(np.array([[0.0, -1.0], [1.0, 0.0]]), np.array([[1.0, 2.0]]))
    array([[-2.,  1.]])
    """
    m, k = matrix.shape
    cols = [points[..., j] for j in range(k)]
    out = np.empty(points.shape[:-1] + (m,), dtype=np.float64)
    term = np.empty(points.shape[:-1], dtype=np.float64)
    for i in range(m):
        acc = out[..., i]
        np.multiply(cols[0], matrix[i, 0], out=acc)
        for j in range(1, k):
            np.multiply(cols[j], matrix[i, j], out=term)
            np.add(acc, term, out=acc)
    return out


class PointMap:
    """A vectorised point map ``f(values (n, k)) -> (n, m)`` that can say whether
    it is affine: then an engine may run :meth:`affine_steps` itself (the C kernel
    does, in one pass over the text) instead of calling ``f``.

    Examples
    --------
    >>> PointMap().affine_steps(3) is None
    True
    """

    def __call__(self, values):
        raise NotImplementedError

    def affine_steps(self, k: int) -> "AffineSteps | None":
        """The map on ``k``-coordinate points as AffineSteps, or None (not affine)."""
        return None


@record(frozen=True, eq=False)
class AffineSteps(PointMap):
    """``y = ((M·(x − a)) ∘ s) + b`` in the order of the module conventions.

    Examples
    --------
    >>> st = AffineSteps(np.eye(3), post=np.array([10.0, 0.0, 0.0]), scale=2.0)
    >>> st.apply(np.array([[1.0, 2.0, 3.0]]))
    array([[12.,  4.,  6.]])
    >>> st.k, st.m
    (3, 3)
    """

    matrix: np.ndarray
    pre: np.ndarray | None = None
    scale: float = 1.0
    divide: bool = False
    post: np.ndarray | None = None

    def __post_init__(self) -> None:
        mat = np.array(self.matrix, dtype=np.float64)
        if mat.ndim != 2 or 0 in mat.shape:
            raise ValueError(f"matrix: expected shape (m, k), got shape {mat.shape}")
        m, k = mat.shape
        object.__setattr__(self, "matrix", mat)
        for name, size in (("pre", k), ("post", m)):
            vec = getattr(self, name)
            if vec is not None:
                vec = np.array(vec, dtype=np.float64)
                if vec.shape != (size,):
                    raise ValueError(f"{name}: expected shape ({size},), got shape {vec.shape}")
                object.__setattr__(self, name, vec)
        object.__setattr__(self, "scale", float(self.scale))

    @property
    def k(self) -> int:
        """Coordinates read per point."""
        return self.matrix.shape[1]

    @property
    def m(self) -> int:
        """Values written per point."""
        return self.matrix.shape[0]

    def apply(self, points) -> np.ndarray:
        """The map on (N, k) or (k,) points; nan/inf propagate without numpy warnings."""
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[-1:] != (self.k,):
            raise ValueError(f"points: expected shape (N, {self.k}), got shape {pts.shape}")
        with np.errstate(invalid="ignore", over="ignore"):
            if self.pre is not None:
                pts = pts - self.pre
            out = matrix_product(self.matrix, pts)
            if self.scale != 1.0:
                if self.divide:
                    out /= self.scale
                else:
                    out *= self.scale
            if self.post is not None:
                out += self.post
        return out

    __call__ = apply

    def affine_steps(self, k: int) -> "AffineSteps | None":
        """Itself, for ``k`` equal to :attr:`k`."""
        return self if k == self.k else None
