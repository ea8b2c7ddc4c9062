"""Helmert datum transformations as published: 7 and 15 parameters, PROJ's conventions.

A Helmert transformation takes Cartesian (e.g. geocentric) points x to

    X = T + (1 + s·10⁻⁶) · M · (x − P) + P

with the translation T (metres), three small rotations rx, ry, rz (stored in
radians; published in arc seconds), the scale difference s (ppm), the pivot P
(zero for the classic Helmert / Bursa–Wolf form; the centroid of the network
for Molodensky–Badekas, EPSG method 9636) and a 3×3 matrix M built from the
rotations.  This follows PROJ's ``+proj=helmert`` / ``+proj=molobadekas``
(``src/transformations/helmert.cpp``) term for term.

Conventions
-----------
**Position vector vs coordinate frame.**  The same three published numbers
mean opposite rotations in the two conventions (EPSG methods 9606/1033/1053
"position vector", 9607/1032/1056 "coordinate frame"; PROJ ``+convention=``).
In rotcli's terms (SPEC §1, ``R = R_Ω·R_Φ·R_Κ``, counter-clockwise positive):

- position vector: ``M = R_ΩΦΚ(rx, ry, rz)`` — the point (its position
  vector) is turned by +rx, +ry, +rz;
- coordinate frame: ``M = R_ΩΦΚ(rx, ry, rz)ᵀ`` — the axes are turned by
  those angles, i.e. the point by −rx, −ry, −rz (in the reverse order).

Switching the convention is switching the sign of the three rotations (for
the small-angle matrix exactly; for the exact matrix together with the order
of the factors, i.e. a transposition).

**Exact vs small-angle matrix.**  Exact (the default, PROJ ``+exact``):
``M = R_ΩΦΚ(rx, ry, rz)`` as above, a proper rotation.  Small-angle
(``small_angle=True``, PROJ's default without ``+exact`` and EPSG's published
formula): sin r → r, cos r → 1, products of rotations dropped::

    position vector:  M = [[ 1, −rz,  ry],      coordinate frame: Mᵀ
                           [ rz,  1, −rx],
                           [−ry,  rx,  1]]

which is not exactly orthogonal (off by ~r², 0.1 mm at the Earth's radius
for 1″).  Many published parameter sets were *fitted* with this matrix, so
they must be applied with it.

**Inverse.**  ``x = Mᵀ·(X − T − P)/(1 + s·10⁻⁶) + P`` — PROJ's inverse, also
for the small-angle matrix (where Mᵀ is only approximately M⁻¹).

**Time-dependent (15 parameters).**  Each parameter p has a rate ṗ per year
and ``p(t) = p + ṗ·(t − t₀)`` at the observation epoch t (decimal year) for
the reference epoch t₀ (PROJ ``+t_epoch``; EPSG 1053/1056).  The epoch is one
number for every point or one per point; a missing epoch is an error (PROJ
silently uses t₀).

**Units.**  Here: metres, radians, ppm, years.  The CLI reads rotations in
``--units`` (arc seconds by default for ``--helmert``), see
:mod:`rotcli.math.units`.

Glossary
--------
translation, T
    (3,) metres.
rotation
    (3,) rx, ry, rz in radians, in ``convention``.
scale, s
    Scale difference in ppm: the factor is 1 + s·10⁻⁶.
pivot, P
    (3,) the Molodensky–Badekas evaluation point, or None (zero).
rates
    :class:`HelmertRates`: per-year rates of T, rotation (radians) and s (ppm).
epoch
    Decimal year, a number or an array (N,) of one per point.

Examples
--------
EPSG Guidance Note 7-2, position vector, WGS 72 → WGS 84 (published to the
centimetre: 3657660.78, 255778.43, 5201387.75; PROJ gives the same as here):

>>> from rotcli.math.units import to_radians
>>> h = Helmert([0, 0, 4.5], to_radians([0, 0, 0.554], "arcsec"), 0.219, "position-vector",
...             small_angle=True)
>>> h.apply([3657660.66, 255768.55, 5201382.11]).round(3).tolist()
[3657660.774, 255778.43, 5201387.749]
"""

from __future__ import annotations

import enum

import numpy as np

from rotcli.errors import DataError
from rotcli.math.opk import opk_to_matrix
from rotcli.record import record, replace

__all__ = ["Convention", "Helmert", "HelmertRates", "helmert_matrix"]


class Convention(str, enum.Enum):
    """Rotation convention of published Helmert parameters.

    Examples
    --------
    >>> Convention("coordinate-frame").proj
    'coordinate_frame'
    """

    POSITION_VECTOR = "position-vector"
    COORDINATE_FRAME = "coordinate-frame"

    @property
    def proj(self) -> str:
        """PROJ's spelling (``+convention=position_vector``)."""
        return self.value.replace("-", "_")

    @classmethod
    def parse(cls, text: str) -> "Convention":
        """Accept rotcli's and PROJ's spelling; anything else is a DataError."""
        try:
            return cls(str(text).replace("_", "-"))
        except ValueError:
            raise DataError(f"unknown convention {text!r}: expected position-vector or "
                            "coordinate-frame") from None

    def __str__(self) -> str:
        return self.value


def helmert_matrix(rotation, convention: Convention | str, *, small_angle: bool = False
                   ) -> np.ndarray:
    """The matrix M of ``X = T + (1 + s)·M·x`` for rotations rx, ry, rz (radians).

    Parameters
    ----------
    rotation : array_like, shape (3,) or (N, 3)
        rx, ry, rz in radians, as published in `convention`.
    convention : Convention or str
        ``position-vector`` or ``coordinate-frame``.
    small_angle : bool, default False
        PROJ's linearised matrix (no ``+exact``) instead of the exact rotation.

    Returns
    -------
    ndarray, shape (3, 3) or (N, 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> m = helmert_matrix([0.0, 0.0, 1e-3], "position-vector", small_angle=True)
    >>> m.tolist()
    [[1.0, -0.001, 0.0], [0.001, 1.0, -0.0], [-0.0, 0.0, 1.0]]
    >>> bool(np.allclose(helmert_matrix([0, 0, 1e-3], "coordinate-frame"),
    ...                  helmert_matrix([0, 0, -1e-3], "position-vector")))
    True
    """
    r = np.asarray(rotation, dtype=np.float64)
    if r.shape[-1:] != (3,) or r.ndim not in (1, 2):
        raise ValueError(f"rotation: expected shape (3,) or (N, 3), got {r.shape}")
    convention = Convention.parse(convention) if not isinstance(convention, Convention) \
        else convention
    if small_angle:
        rx, ry, rz = r[..., 0], r[..., 1], r[..., 2]
        one = np.ones_like(rx)
        m = np.stack([np.stack([one, -rz, ry], -1),
                      np.stack([rz, one, -rx], -1),
                      np.stack([-ry, rx, one], -1)], -2)
    else:
        m = opk_to_matrix(r)  # position vector: R_Ω(rx)·R_Φ(ry)·R_Κ(rz)
    if convention is Convention.COORDINATE_FRAME:
        m = np.swapaxes(m, -1, -2)
    return m


@record(frozen=True, eq=False)
class HelmertRates:
    """Per-year rates of a time-dependent Helmert transformation.

    Attributes
    ----------
    translation : ndarray (3,)
        Metres per year.
    rotation : ndarray (3,)
        Radians per year (rx, ry, rz, in the transformation's convention).
    scale : float
        ppm per year.
    """

    translation: np.ndarray
    rotation: np.ndarray
    scale: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "translation", _vector(self.translation, "rate translation"))
        object.__setattr__(self, "rotation", _vector(self.rotation, "rate rotation"))
        object.__setattr__(self, "scale", _scalar(self.scale, "rate scale"))


@record(frozen=True, eq=False)
class Helmert:
    """A 7-parameter (or, with rates, 15-parameter) Helmert transformation.

    ``X = T + (1 + s·10⁻⁶)·M·(x − P) + P`` (module docstring for M).

    Parameters
    ----------
    translation : array_like (3,)
        T in metres.
    rotation : array_like (3,)
        rx, ry, rz in radians, in `convention`.
    scale : float
        s in ppm.
    convention : Convention or str
        ``position-vector`` or ``coordinate-frame``.
    small_angle : bool, default False
        Use PROJ's linearised matrix.
    pivot : array_like (3,), optional
        Molodensky–Badekas evaluation point P.
    rates : HelmertRates, optional
        Per-year rates; then `reference_epoch` is required.
    reference_epoch : float, optional
        t₀, decimal year.

    Examples
    --------
    EPSG GN 7-2 Molodensky–Badekas, La Canoa → REGVEN (coordinate frame;
    published to the centimetre: 2550138.45, −5749799.87, 1054530.82):

    >>> from rotcli.math.units import to_radians
    >>> h = Helmert([-270.933, 115.599, -360.226], to_radians([-5.266, -1.238, 2.381], "arcsec"),
    ...             -5.109, "coordinate-frame", small_angle=True,
    ...             pivot=[2464351.59, -5783466.61, 974809.81])
    >>> h.apply([2550408.96, -5749912.26, 1054891.11]).round(3).tolist()
    [2550138.455, -5749799.87, 1054530.815]
    """

    translation: np.ndarray
    rotation: np.ndarray
    scale: float
    convention: Convention
    small_angle: bool = False
    pivot: np.ndarray | None = None
    rates: HelmertRates | None = None
    reference_epoch: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "translation", _vector(self.translation, "translation"))
        object.__setattr__(self, "rotation", _vector(self.rotation, "rotation"))
        object.__setattr__(self, "scale", _scalar(self.scale, "scale"))
        conv = self.convention
        object.__setattr__(self, "convention",
                           conv if isinstance(conv, Convention) else Convention.parse(conv))
        object.__setattr__(self, "small_angle", bool(self.small_angle))
        if self.pivot is not None:
            object.__setattr__(self, "pivot", _vector(self.pivot, "pivot"))
        if self.rates is not None and self.reference_epoch is None:
            raise DataError("rates need a reference epoch")
        if self.reference_epoch is not None:
            object.__setattr__(self, "reference_epoch",
                               _scalar(self.reference_epoch, "reference epoch"))
        if not 1.0 + self.scale * 1e-6 > 0:
            raise DataError(f"scale difference {self.scale!r} ppm makes the scale factor ≤ 0")

    @property
    def time_dependent(self) -> bool:
        """True when the transformation has rates (and so needs an epoch)."""
        return self.rates is not None

    def at_epoch(self, epoch: float) -> "Helmert":
        """The 7 parameters at one epoch (no rates left).

        Examples
        --------
        >>> h = Helmert([0, 0, 0], [0, 0, 0], 1.0, "position-vector",
        ...             rates=HelmertRates([0.001, 0, 0], [0, 0, 0], 0.5), reference_epoch=2000)
        >>> g = h.at_epoch(2010.0)
        >>> g.translation.tolist(), g.scale, g.time_dependent
        ([0.01, 0.0, 0.0], 6.0, False)
        """
        if self.rates is None:
            return self
        t, r, s = self._parameters(_scalar(epoch, "epoch"))
        return replace(self, translation=t, rotation=r, scale=float(s), rates=None,
                       reference_epoch=None)

    def _parameters(self, epoch):
        """T (…, 3), rotation (…, 3), s (…) at ``epoch`` (a number or (N,))."""
        if self.rates is None:
            return self.translation, self.rotation, self.scale
        dt = np.asarray(epoch, dtype=np.float64) - self.reference_epoch
        d = dt[..., None]
        return (self.translation + self.rates.translation * d,
                self.rotation + self.rates.rotation * d,
                self.scale + self.rates.scale * dt)

    def matrix(self, epoch=None) -> np.ndarray:
        """M at ``epoch`` (needed when time-dependent): (3, 3), or (N, 3, 3)."""
        _, r, _ = self._parameters(self._epoch(epoch, None))
        return helmert_matrix(r, self.convention, small_angle=self.small_angle)

    def _epoch(self, epoch, n: int | None):
        if self.rates is None:
            return None
        if epoch is None:
            raise DataError("a time-dependent Helmert transformation needs the epoch of "
                            "the points")
        e = np.asarray(epoch, dtype=np.float64)
        if e.ndim > 1 or (e.ndim == 1 and n is not None and e.shape != (n,)):
            raise DataError(f"epochs: expected one number or one per point ({n}), "
                            f"got shape {e.shape}")
        bad = ~np.isfinite(e)
        if np.any(bad):
            i = int(np.flatnonzero(np.atleast_1d(bad))[0])
            raise DataError(f"missing or non-finite epoch {np.atleast_1d(e)[i]!r} "
                            f"(point {i + 1})")
        return e

    def apply(self, points, *, epoch=None, inverse: bool = False) -> np.ndarray:
        """Forward ``T + (1+s)·M·(x − P) + P`` or PROJ's inverse, on (N, 3) or (3,) points.

        Parameters
        ----------
        points : array_like, shape (N, 3) or (3,)
        epoch : float or array_like (N,), optional
            Observation epoch(s); required for a time-dependent transformation.
        inverse : bool, default False
            ``x = Mᵀ·(X − T − P)/(1 + s) + P``.

        Returns
        -------
        ndarray, the shape of `points`

        Examples
        --------
        >>> h = Helmert([1.0, 2.0, 3.0], [0, 0, 0], 1e6, "position-vector")
        >>> h.apply([[1.0, 1.0, 1.0]]).tolist(), h.apply([[3.0, 4.0, 5.0]], inverse=True).tolist()
        ([[3.0, 4.0, 5.0]], [[1.0, 1.0, 1.0]])
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[-1:] != (3,) or pts.ndim not in (1, 2):
            raise DataError(f"points must have shape (N, 3) or (3,), got {pts.shape}")
        n = pts.shape[0] if pts.ndim == 2 else None
        t, r, s = self._parameters(self._epoch(epoch, n))
        m = helmert_matrix(r, self.convention, small_angle=self.small_angle)
        factor = 1.0 + np.asarray(s) * 1e-6
        p = np.zeros(3) if self.pivot is None else self.pivot
        if inverse:
            d = (pts - t - p) / factor[..., None] if np.ndim(factor) else (pts - t - p) / factor
            out = _matvec(np.swapaxes(m, -1, -2), d)
            return out + p
        rotated = _matvec(m, pts - p)
        rotated *= factor[..., None] if np.ndim(factor) else factor
        return rotated + t + p

    def similarity_parts(self, epoch=None) -> tuple[np.ndarray, np.ndarray, float]:
        """(M, T', k) with ``X = T' + k·M·x`` — the pivot folded into T'.

        Only for one epoch (a number) or a static transformation.

        Examples
        --------
        >>> h = Helmert([0, 0, 0], [0, 0, 0], 0.0, "position-vector", pivot=[1.0, 2.0, 3.0])
        >>> m, t, k = h.similarity_parts()
        >>> t.tolist(), k
        ([0.0, 0.0, 0.0], 1.0)
        """
        if self.time_dependent and epoch is None:
            self._epoch(None, None)  # raises: the epoch is needed
        h = self.at_epoch(epoch)
        m = helmert_matrix(h.rotation, h.convention, small_angle=h.small_angle)
        k = 1.0 + h.scale * 1e-6
        t = h.translation.copy()
        if h.pivot is not None:
            t = t + h.pivot - k * (m @ h.pivot)
        return m, t, k


def _matvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    if m.ndim == 2:
        return v @ m.T
    return np.einsum("nij,nj->ni", m, v)


def _vector(value, name: str) -> np.ndarray:
    arr = np.array(value, dtype=np.float64)
    if arr.shape != (3,):
        raise DataError(f"{name}: expected 3 numbers, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"{name}: expected finite numbers, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _scalar(value, name: str) -> float:
    v = float(value)
    if not np.isfinite(v):
        raise DataError(f"{name}: expected a finite number, got {v!r}")
    return v
