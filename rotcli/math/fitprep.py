"""Input checks and conditioning shared by the least-squares fits (3-D in
:mod:`rotcli.math.fit`, 2-D in :mod:`rotcli.math.fit2d`, statistics in
:mod:`rotcli.math.fitstats`): finite points, normalised weights, a two-pass
weighted centroid, and the power-of-two unit scale that makes every fit
scale-equivariant at any magnitude (1e±160 included).
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError

__all__ = [
    "COINCIDENT_RTOL",
    "as_float_array",
    "check_finite",
    "normalised_weights",
    "unit_scale",
    "weighted_centre",
]

#: A cloud is "coincident" when its RMS spread about the centroid is at most
#: this times the largest absolute coordinate of the centroid.  Far above the
#: ~1e-16 rounding of centring, far below any real survey spread.
COINCIDENT_RTOL = 1e-12


def as_float_array(a, name: str, kinds: str = "iuf") -> np.ndarray:
    """`a` as a float64 array (DataError naming `name` when it is ragged or not real numbers)."""
    try:
        arr = np.asarray(a)
    except ValueError as exc:  # ragged nested lists
        raise DataError(f"{name} are not a regular array of numbers: {exc}") from None
    if arr.dtype.kind not in kinds:
        raise DataError(f"{name} must be real numbers, got dtype {arr.dtype}")
    return arr.astype(np.float64, copy=False)


def check_finite(a: np.ndarray, name: str) -> None:
    """DataError naming the first row of `a` with a NaN or infinity."""
    if np.isfinite(a).all():
        return
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    first = int(bad[0])
    raise DataError(
        f"{name} points have non-finite values (NaN or inf) in {bad.size} row(s), "
        f"first at row {first} (0-based): {a[first].tolist()}"
    )


def normalised_weights(weights, n: int, minimum: int = 3) -> np.ndarray | None:
    """Weights scaled to sum 1, or None for equal weights (DataError on bad
    weights, or fewer than ``minimum`` positive ones).

    Examples
    --------
    >>> normalised_weights([1, 3, 0, 4], 4).tolist()
    [0.125, 0.375, 0.0, 0.5]
    """
    if weights is None:
        return None
    w = as_float_array(weights, "weights", kinds="biuf")  # bool: a mask
    if w.shape != (n,):
        raise DataError(f"weights must have shape ({n},), one per point pair, got {w.shape}")
    finite = np.isfinite(w)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        raise DataError(f"weights must be finite, got {w[i]} at row {i} (0-based)")
    neg = w < 0
    if neg.any():
        i = int(np.flatnonzero(neg)[0])
        raise DataError(f"weights must be >= 0, got {w[i]} at row {i} (0-based)")
    positive = int(np.count_nonzero(w))
    if positive == 0:
        raise DataError("weights are all zero")
    if positive < minimum:
        raise DataError(f"need at least {minimum} point pairs with positive weight, "
                        f"got {positive}")
    # Divide by the max first so that the sum cannot overflow.
    w = w / w.max()
    return w / w.sum()


def weighted_centre(a: np.ndarray, p: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Weighted centroid and the centred copy of `a` (two passes, see the module docstring).

    Examples
    --------
    >>> mu, c = weighted_centre(np.array([[1.0, 2.0], [3.0, 4.0]]), None)
    >>> mu.tolist(), c.tolist()
    ([2.0, 3.0], [[-1.0, -1.0], [1.0, 1.0]])
    """
    # A BLAS matrix-vector product: ~15x faster than a.mean(axis=0) on (N, 3).
    if p is None:
        p = np.full(a.shape[0], 1.0 / a.shape[0])
    mu = p @ a
    c = a - mu
    # Second pass: the mean of the centred cloud is small and computed
    # accurately, so folding it back removes the first pass's rounding
    # (large coordinates, long sums).
    fix = p @ c
    c -= fix
    return mu + fix, c


def unit_scale(c: np.ndarray) -> float:
    """A power of two near the largest |coordinate| of a centred cloud (1 for an
    all-zero one): dividing by it is exact and brings the cloud to unit size.

    Examples
    --------
    >>> unit_scale(np.array([[3e160, -1.0]])) > 3e160, unit_scale(np.zeros((2, 3)))
    (True, 1.0)
    """
    big = float(np.max(np.abs(c)))
    if big == 0.0 or not np.isfinite(big):
        return 1.0
    return float(np.ldexp(1.0, int(np.frexp(big)[1])))
