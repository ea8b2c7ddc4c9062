"""Closed-form least-squares similarity between two point clouds.

``fit_similarity`` solves the *absolute orientation* problem: find the scale
s, rotation R and translation T that minimise

    Σ wᵢ ‖Xᵢ − (T + s·R·xᵢ)‖²

over paired points, by Umeyama's method (1991): an SVD of the weighted
cross-covariance of the centred clouds, with the determinant correction that
keeps det R = +1.  It gives the same minimiser as Horn's unit-quaternion
method (1987, largest eigenvector of the 4×4 symmetric matrix N) with
Horn's *asymmetric* scale, i.e. the least-squares scale in the target
frame; both maximise trace(Rᵀ·Σ) over proper rotations.

Conventions
-----------
- Forward transform (SPEC §1): ``X = T + s·R·x``; SOURCE points ``x`` map
  onto TARGET points ``X``.  Points are rows: arrays of shape (N, 3).
- R is always a proper rotation (det R = +1), never a reflection, even when
  the target is a mirror image of the source: the result is then the best
  proper rotation, with large residuals.
- ``with_scale=False`` fixes s = 1; R and T are then the rigid least-squares
  solution.  R does not depend on s, and T is still the weighted centroid
  difference ``T = x̄_target − s·R·x̄_source``.
- Scale (Umeyama eq. 42): ``s = trace(D·S) / σ²_x`` with D the singular
  values of the cross-covariance, S = diag(1, 1, ±1) the determinant
  correction and σ²_x the weighted variance of the source.  s > 0 always.
- Weights only enter the minimised sum.  ``residuals``, ``rmse``,
  ``max_residual`` and ``points`` cover *every* pair given, including those of
  weight 0, because that is what a user compares between fits: a point
  switched off with weight 0 still shows how far off it is.
- Numerics: both clouds are centred on their weighted centroid first (two
  passes: the mean, then the tiny mean of what is left) so that UTM-size
  coordinates (~5e5, 4e6) lose no precision; the residuals are computed in
  the centred frame for the same reason.  When the *source* itself sits far
  from its origin (UTM to UTM), T = x̄_target − s·R·x̄_source inherits R's
  rounding times that lever arm (~1e-6 m at 4e6 from float64 input rounding
  alone); the mapping T + s·R·x stays exact to the rounding of the inputs.
  Each centred cloud is then divided by a power of two near its largest
  coordinate (exact), so that no second moment overflows or underflows:
  coordinates of 1e160 or 1e-160 fit like those of 1, and every number
  reported is finite and scale-equivariant (T, residuals and rmse scale with
  the data, R and s do not).
  Everything is vectorised over the points; memory is a few (N, 3) float64
  arrays (peak ≈ 1.5× the two inputs).

Degenerate input raises :class:`rotcli.errors.DataError`
--------------------------------------------------------
- source or target not of shape (N, 3), or shapes that differ;
- values that are not numbers, or not finite (NaN, ±inf) — in any row,
  also one of weight 0;
- fewer than 3 point pairs (or fewer than 3 of positive weight);
- weights of the wrong shape, not finite, negative, or all zero;
- a cloud whose points all coincide: its RMS spread is at most
  ``COINCIDENT_RTOL`` times the largest coordinate of its centroid
  (so an all-zero cloud is coincident too);
- a cloud that is collinear: the second singular value of the weighted,
  centred cloud is at most ``RANK_RTOL`` times the first (the singular values
  are the square roots of the eigenvalues of its 3×3 covariance, which
  resolves ratios down to about 1e-8; hence a relative tolerance of 1e-6);
- a cross-covariance of rank < 2 by the same tolerance (the two clouds are
  not related by any similarity, e.g. uncorrelated).  In all these cases the
  rotation is not unique.

The target is checked like the source whether or not the scale is fitted:
with a coincident or collinear target the rotation is not unique either
(and the scale would be 0).  Coplanar points are fine: three non-collinear
points already determine a similarity.  One tie remains legal: when the
determinant correction is active and the two smallest singular values of
the cross-covariance are equal, several rotations reach the same minimum;
one of them is returned.

Glossary
--------
source, x
    Array (N, 3) of points in the source frame.
target, X
    Array (N, 3) of the same points in the target frame (paired by row).
weights, w
    Array (N,) of non-negative weights, not all zero; ``None`` means all 1.
matrix, R
    (3, 3) proper rotation matrix, det R = +1.
translation, T
    (3,) translation, in target units.
scale, s
    Positive scale factor (1 when ``with_scale=False``).
residuals, d
    Array (N, 3) ``X − (T + s·R·x)``.
rmse
    ``sqrt(mean over the N pairs of |dᵢ|²)``, unweighted.
max_residual
    ``max |dᵢ|``.
points
    N, the number of pairs (weight 0 included).

References
----------
S. Umeyama, "Least-squares estimation of transformation parameters between
two point patterns", IEEE TPAMI 13(4), 376–380, 1991.
B. K. P. Horn, "Closed-form solution of absolute orientation using unit
quaternions", J. Opt. Soc. Am. A 4(4), 629–642, 1987.
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError
from rotcli.math.fitprep import (
    COINCIDENT_RTOL,
    as_float_array,
    check_finite,
    normalised_weights,
    unit_scale,
    weighted_centre,
)
from rotcli.record import field, record

__all__ = [
    "COINCIDENT_RTOL",
    "RANK_RTOL",
    "SimilarityFit",
    "check_finite",
    "fit_similarity",
    "normalised_weights",
    "weighted_centre",
    "unit_scale",
]

#: A cloud is "collinear" when its second singular value (after weighting and
#: centring) is at most this times the first.  Derived from the 3×3
#: covariance, whose eigenvalues are the squares, so ratios much below
#: sqrt(eps) ≈ 1e-8 could not be told from zero.
RANK_RTOL = 1e-6


@record(frozen=True, eq=False)
class SimilarityFit:
    """Result of :func:`fit_similarity`: ``X ≈ T + s·R·x``.

    Attributes
    ----------
    matrix : ndarray, shape (3, 3)
        Rotation R, det R = +1.
    translation : ndarray, shape (3,)
        Translation T.
    scale : float
        Scale s (1.0 when fitted with ``with_scale=False``).
    residuals : ndarray, shape (N, 3)
        ``X − (T + s·R·x)`` for every pair, weight-0 pairs included.
    rmse : float
        ``sqrt(mean(|residuals|², over the N pairs))``, unweighted.
    max_residual : float
        Largest ``|residual|``.
    points : int
        Number of pairs N.

    Arrays returned by :func:`fit_similarity` are read-only.
    Equality is identity (arrays have no single truth value).
    """

    matrix: np.ndarray
    translation: np.ndarray
    scale: float
    residuals: np.ndarray = field(repr=False)
    rmse: float
    max_residual: float
    points: int

    def apply(self, x) -> np.ndarray:
        """Apply the fitted similarity, ``T + s·R·x``, to points.

        Parameters
        ----------
        x : array_like, shape (..., 3)
            Points as rows, e.g. (N, 3) or a single point (3,).

        Returns
        -------
        ndarray, same shape as `x`, float64

        Raises
        ------
        DataError
            If the last axis of `x` is not of length 3.

        Examples
        --------
        >>> import numpy as np
        >>> fit = SimilarityFit(np.eye(3), np.array([10.0, 0.0, 0.0]), 2.0,
        ...                     np.zeros((0, 3)), 0.0, 0.0, 0)
        >>> fit.apply([[1.0, 2.0, 3.0]]).tolist()
        [[12.0, 4.0, 6.0]]
        """
        a = as_float_array(x, "points")
        if a.ndim == 0 or a.shape[-1] != 3:
            raise DataError(f"points must have shape (N, 3) or (3,), got {a.shape}")
        return self.translation + self.scale * (a @ self.matrix.T)


def fit_similarity(source, target, *, weights=None, with_scale=True) -> SimilarityFit:
    """Least-squares similarity ``X ≈ T + s·R·x`` between paired points.

    Minimises ``Σ wᵢ ‖Xᵢ − (T + s·R·xᵢ)‖²`` in closed form (Umeyama 1991,
    equivalent to Horn 1987's unit quaternions) with det R = +1 always.

    Parameters
    ----------
    source : array_like, shape (N, 3)
        Points x in the source frame, N ≥ 3.
    target : array_like, shape (N, 3)
        The same points X in the target frame, paired by row.
    weights : array_like, shape (N,), optional
        Non-negative weights, not all zero, at least 3 positive.  Only
        their ratios matter; a boolean mask works too.  Default: all equal.
    with_scale : bool, default True
        Fit the scale s; when False, s = 1 (rigid motion).

    Returns
    -------
    SimilarityFit
        R, T, s and the residuals of every pair.

    Raises
    ------
    DataError
        On degenerate input; the message says which (see the module
        docstring): bad shapes, non-finite values, fewer than 3 pairs, bad
        weights, coincident or collinear source or target.

    Examples
    --------
    A 90° turn about Z, scale 2 and a shift, recovered from 4 points:

    >>> import numpy as np
    >>> x = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    >>> Rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], float)
    >>> X = np.array([500000.0, 4200000.0, 100.0]) + 2.0 * x @ Rz.T
    >>> fit = fit_similarity(x, X)
    >>> bool(np.allclose(fit.matrix, Rz)), round(fit.scale, 12), fit.points
    (True, 2.0, 4)
    >>> fit.translation.round(6).tolist()
    [500000.0, 4200000.0, 100.0]
    >>> bool(fit.rmse < 1e-9)
    True
    >>> bool(np.allclose(fit.apply(x), X))
    True

    Points on one line do not fix the rotation about that line:

    >>> fit_similarity([[0, 0, 0], [1, 1, 1], [2, 2, 2]], X[:3])
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rotcli.errors.DataError: source points are collinear (...); the rotation about that line is not determined
    """
    x = _as_points(source, "source")
    X = _as_points(target, "target")
    if X.shape != x.shape:
        raise DataError(
            "source and target must have the same shape (points pair by row): "
            f"expected target shape {x.shape}, got {X.shape}"
        )
    n = x.shape[0]
    if n < 3:
        raise DataError(f"need at least 3 point pairs, got {n}")
    check_finite(x, "source")
    check_finite(X, "target")
    p = normalised_weights(weights, n)

    mu_x, xc = weighted_centre(x, p)
    mu_X, Xc = weighted_centre(X, p)
    # Scale each centred cloud to unit size: second moments of coordinates
    # near 1e160 (or 1e-160) would overflow (underflow); R, s and the checks
    # are then the same at every magnitude (scale-equivariant).
    kx, kX = unit_scale(xc), unit_scale(Xc)
    xc /= kx
    Xc /= kX

    # Weighted second moments: 3x3 matrices, one BLAS product each.
    if p is None:
        cov_x = (xc.T @ xc) / n
        cov_X = (Xc.T @ Xc) / n
        sigma = (Xc.T @ xc) / n  # Σ = mean of (X − X̄)(x − x̄)ᵀ
    else:
        xw = xc * p[:, None]
        cov_x = xw.T @ xc
        sigma = Xc.T @ xw
        del xw
        Xw = Xc * p[:, None]
        cov_X = Xw.T @ Xc
        del Xw

    var_x = _check_spread(cov_x, mu_x / kx, "source")
    _check_spread(cov_X, mu_X / kX, "target")

    u, d, vt = np.linalg.svd(sigma)
    if not d[1] > RANK_RTOL**2 * d[0]:
        # Both clouds are fine, yet the pairing carries no rotation.
        raise DataError(
            "source and target are not related by a similarity: their cross-covariance "
            f"has rank < 2 (singular values {_fmt(d[0])}, {_fmt(d[1])}, {_fmt(d[2])}); "
            "the rotation is not determined (check the point pairing)"
        )
    # Determinant correction: flip the weakest axis if U·Vᵀ would reflect.
    corr = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        corr[2] = -1.0
    R = (u * corr) @ vt
    # s of the unit clouds, times the ratio of the two size factors
    s = float(d @ corr / var_x) * (kX / kx) if with_scale else 1.0
    T = mu_X - s * (R @ mu_x)

    # d = X − (T + s·R·x) = (X − X̄) − s·R·(x − x̄): exact algebra, and it
    # keeps the large centroid out of the subtraction.  In target units / kX:
    resid = xc @ R.T
    resid *= -s * kx / kX
    resid += Xc
    del xc, Xc
    sq = np.einsum("ij,ij->i", resid, resid)
    rmse = float(np.sqrt(sq.mean())) * kX
    max_res = float(np.sqrt(sq.max())) * kX
    resid *= kX

    for a in (R, T, resid):
        a.setflags(write=False)
    return SimilarityFit(
        matrix=R,
        translation=T,
        scale=s,
        residuals=resid,
        rmse=rmse,
        max_residual=max_res,
        points=n,
    )


# ---------------------------------------------------------------- helpers




def _as_points(a, name: str) -> np.ndarray:
    arr = as_float_array(a, f"{name} points")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise DataError(f"{name} points must have shape (N, 3), got {arr.shape}")
    return arr




def _check_spread(cov: np.ndarray, mu: np.ndarray, name: str) -> float:
    """Raise if the cloud is coincident or collinear; return its variance."""
    var = float(np.trace(cov))
    magnitude = float(np.abs(mu).max())
    if np.sqrt(var) <= COINCIDENT_RTOL * magnitude:
        raise DataError(
            f"{name} points are all coincident (RMS spread {_fmt(np.sqrt(var))} "
            f"about the centroid {mu.tolist()}); a rotation cannot be determined"
            + ("" if name == "source" else " and the scale would be 0")
        )
    lam = np.clip(np.linalg.eigvalsh(cov), 0.0, None)  # ascending
    s1, s2 = np.sqrt(lam[2]), np.sqrt(lam[1])
    if s2 <= RANK_RTOL * s1:
        raise DataError(
            f"{name} points are collinear (singular values of the centred cloud "
            f"{_fmt(s1)}, {_fmt(s2)}: ratio {_fmt(s2 / s1)} <= {RANK_RTOL:g}); "
            "the rotation about that line is not determined"
        )
    return var


def _fmt(v: float) -> str:
    return f"{float(v):.6g}"
