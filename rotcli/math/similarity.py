"""`Similarity`: a rotation with a translation and a scale, ``X = T + s·R·x``.

Conventions
-----------
- Forward ``X = T + s·R·x``, inverse ``x = Rᵀ·(X − T)/s`` (SPEC §1).
- 2-D points take a rotation about z and ``TZ = 0`` (:meth:`Similarity.check_dim`).

Glossary
--------
rotation
    A :class:`rotcli.math.rotation.Rotation` (one rotation, or N paired with N points).
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError
from rotcli.math.steps import AffineSteps, PointMap
from rotcli.record import field, record

__all__ = ["Similarity", "SimilarityMap"]


@record(frozen=True)
class Similarity:
    """``X = T + s·R·x`` (forward) and ``x = Rᵀ·(X − T)/s`` (inverse).

    Examples
    --------
    >>> from rotcli.math.rotation import Rotation
    >>> sim = Similarity(Rotation.from_opk([0, 0, 90]), translation=(10.0, 0.0, 0.0), scale=2.0)
    >>> sim.apply([[1.0, 0.0, 0.0]]).round(12) + 0.0
    array([[10.,  2.,  0.]])
    >>> sim.apply(sim.apply([[1.0, 2.0, 3.0]]), inverse=True).round(12)
    array([[1., 2., 3.]])
    """

    rotation: Rotation
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    scale: float = 1.0

    def __post_init__(self) -> None:
        t = np.asarray(self.translation, dtype=np.float64)
        if t.shape != (3,):
            raise ValueError(f"translation: expected shape (3,), got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise DataError("translation must be finite numbers, got "
                            + " ".join(repr(float(v)) for v in t))
        object.__setattr__(self, "translation", t)
        s = float(self.scale)
        if not np.isfinite(s) or s <= 0:
            raise DataError(f"scale must be a positive number, got {self.scale!r}")
        if not np.isfinite(1.0 / s):   # the inverse x = Rᵀ·(X − T)/s would be inf
            raise DataError(f"scale {s!r} is too small: its inverse 1/s overflows")
        object.__setattr__(self, "scale", s)

    def check_dim(self, dim: int, names=()) -> None:
        """Raise DataError unless points of ``dim`` coordinates can take this
        similarity: 2-D points need a rotation about z and TZ = 0.

        Examples
        --------
        >>> from rotcli.math.rotation import Rotation
        >>> try:
        ...     Similarity(Rotation.from_opk([10, 0, 0])).check_dim(2, ("E", "N"))
        ... except DataError as err:
        ...     print(err)
        2-D points (E, N) need a rotation about z: --angle, or --opk 0 0 KAPPA
        """
        if dim != 2:
            return
        shown = f" ({', '.join(map(str, names))})" if names else ""
        if not self.rotation.is_about_z:
            raise DataError(f"2-D points{shown} need a rotation about z: --angle, "
                            "or --opk 0 0 KAPPA")
        if self.translation[2] != 0:
            raise DataError("2-D points take a translation with TZ = 0")

    def steps(self, dim: int = 3, *, inverse: bool = False) -> AffineSteps | None:
        """This similarity on ``dim``-D points as :class:`~rotcli.math.steps.AffineSteps`
        (the arithmetic order every engine follows), or None for N paired rotations.

        Forward: ``M = R``, ``×s``, ``+T``; inverse: ``−T``, ``M = Rᵀ``, ``÷s``.

        Examples
        --------
        >>> from rotcli.math.rotation import Rotation
        >>> st = Similarity(Rotation.from_opk([0, 0, 90]), translation=(10.0, 0.0, 0.0)).steps()
        >>> st.post.tolist(), st.divide
        ([10.0, 0.0, 0.0], False)
        """
        rot = self.rotation
        if not rot.single:
            return None
        t = self.translation
        if dim == 2:
            self.check_dim(2)
            t = t[:2]
            r = rot.as_plane_matrix()
        else:
            r = rot.as_matrix()
        if inverse:
            return AffineSteps(r.T, pre=t, scale=self.scale, divide=True)
        return AffineSteps(r, scale=self.scale, post=t)

    def apply(self, points, *, inverse: bool = False) -> np.ndarray:
        """Forward or inverse similarity on (N, 3) or (N, 2) points.

        For 2-D points the rotation must be about z and T's z must be 0
        (:meth:`check_dim`).  One rotation: the order of :meth:`steps`.
        """
        pts = np.asarray(points, dtype=np.float64)
        dim = pts.shape[-1]
        steps = self.steps(dim, inverse=inverse) if dim in (2, 3) else None
        if steps is not None:
            return steps.apply(pts)
        t = self.translation
        if dim == 2:
            self.check_dim(2)
            t = t[:2]
        if inverse:
            shifted = pts - t
            out = self.rotation.apply(shifted, inverse=True)
            if self.scale != 1.0:
                out /= self.scale
            return out
        out = self.rotation.apply(pts)
        if self.scale != 1.0:
            out *= self.scale
        out += t
        return out


@record(frozen=True)
class SimilarityMap(PointMap):
    """``similarity.apply(values, inverse=inverse)`` as a :class:`~rotcli.math.steps.PointMap`
    (nan/inf coordinates give nan/inf without numpy warnings).

    Examples
    --------
    >>> from rotcli.math.rotation import Rotation
    >>> f = SimilarityMap(Similarity(Rotation.from_opk([0, 0, 90])), inverse=True)
    >>> f(np.array([[0.0, 1.0, 0.0]])).round(12) + 0.0
    array([[1., 0., 0.]])
    >>> f.affine_steps(3).pre.tolist()
    [0.0, 0.0, 0.0]
    """

    similarity: Similarity
    inverse: bool = False

    def __call__(self, values):
        with np.errstate(invalid="ignore", over="ignore"):
            return self.similarity.apply(values, inverse=self.inverse)

    def affine_steps(self, k: int) -> AffineSteps | None:
        if k not in (2, 3):
            return None
        try:
            return self.similarity.steps(k, inverse=self.inverse)
        except DataError:   # not for k-D points: calling the map says why, with its context
            return None
