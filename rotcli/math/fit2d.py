"""Closed-form least-squares 2-D similarity (4 parameters: a, b, θ, s).

``fit_plane_similarity`` finds the translation (a, b), the plane rotation
angle α (SPEC §1: ``R(α) = [[cos α, −sin α], [sin α, cos α]]``, counter-
clockwise positive) and the scale s minimising

    Σ wᵢ ‖Xᵢ − (T + s·R(α)·xᵢ)‖²

over paired plane points.  Written with complex numbers (z = x + iy), the
model is ``Z = t + m·z`` with ``m = s·e^{iα}``, and the minimiser is, after
centring both clouds on their weighted centroid,
``m = Σ wᵢ·conj(zᵢ)·Zᵢ / Σ wᵢ·|zᵢ|²``; α = arg m, s = |m| (or s = 1 for
``with_scale=False``, the rigid fit, whose α is the same arg m).  The linear
form ``X = c − d·y + a·x`` … is the textbook "4-parameter Helmert".

Conventions
-----------
As :mod:`rotcli.math.fit` (weights, residuals ``d = X − (T + s·R·x)``, RMSE
over every pair, centring in two passes), with 2-D points (N, 2).  At least 2
pairs (of positive weight); the source must not be coincident, and the
cross term m must not vanish (the clouds must be related).

Glossary
--------
angle, α
    Radians, in (−π, π].
matrix
    (2, 2) R(α).

Examples
--------
>>> import numpy as np
>>> x = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
>>> a = np.radians(30.0)
>>> R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
>>> X = [1000.0, 2000.0] + 1.5 * x @ R.T
>>> fit = fit_plane_similarity(x, X)
>>> round(float(np.degrees(fit.angle)), 9), round(fit.scale, 12), fit.translation.round(6).tolist()
(30.0, 1.5, [1000.0, 2000.0])
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError
from rotcli.math.fitprep import (
    COINCIDENT_RTOL,
    check_finite,
    normalised_weights,
    unit_scale,
    weighted_centre,
)
from rotcli.record import field, record

__all__ = ["PlaneFit", "fit_plane_similarity"]


@record(frozen=True, eq=False)
class PlaneFit:
    """Result of :func:`fit_plane_similarity`: ``X ≈ T + s·R(α)·x`` in the plane.

    Attributes
    ----------
    angle : float
        α in radians.
    matrix : ndarray (2, 2)
        R(α).
    translation : ndarray (2,)
    scale : float
    residuals : ndarray (N, 2)
    rmse, max_residual : float
    points : int
    """

    angle: float
    matrix: np.ndarray
    translation: np.ndarray
    scale: float
    residuals: np.ndarray = field(repr=False)
    rmse: float
    max_residual: float
    points: int

    def apply(self, x) -> np.ndarray:
        """``T + s·R(α)·x`` on (N, 2) points."""
        return self.translation + self.scale * (np.asarray(x, dtype=np.float64) @ self.matrix.T)


def _plane_points(a, name: str) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise DataError(f"{name} points are not a regular array of numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise DataError(f"{name} points must have shape (N, 2), got {arr.shape}")
    return arr


def fit_plane_similarity(source, target, *, weights=None, with_scale=True) -> PlaneFit:
    """Least-squares 2-D similarity ``X ≈ T + s·R(α)·x`` between paired plane points.

    Parameters
    ----------
    source, target : array_like (N, 2)
        Paired by row, N ≥ 2.
    weights : array_like (N,), optional
        Non-negative, at least 2 positive.
    with_scale : bool, default True
        When False, s = 1.

    Returns
    -------
    PlaneFit

    Raises
    ------
    DataError
        Bad shapes, non-finite values, fewer than 2 pairs, bad weights, a
        coincident source or target, unrelated clouds.

    Examples
    --------
    >>> fit_plane_similarity([[1.0, 1.0], [1.0, 1.0]], [[0.0, 0.0], [1.0, 0.0]])
    Traceback (most recent call last):
    ...
    rotcli.errors.DataError: source points are all coincident; a rotation cannot be determined
    """
    x = _plane_points(source, "source")
    X = _plane_points(target, "target")
    if x.shape != X.shape:
        raise DataError(f"source and target must have the same shape (points pair by row): "
                        f"expected target shape {x.shape}, got {X.shape}")
    n = x.shape[0]
    if n < 2:
        raise DataError(f"need at least 2 point pairs for a 2-D similarity, got {n}")
    check_finite(x, "source")
    check_finite(X, "target")
    p = normalised_weights(weights, n, minimum=2)
    mu_x, xc = weighted_centre(x, p)
    mu_X, Xc = weighted_centre(X, p)
    q = np.full(n, 1.0 / n) if p is None else p
    # at unit size (powers of two, exact): squares of 1e160 would overflow
    kx, kX = unit_scale(xc), unit_scale(Xc)
    z = (xc[:, 0] + 1j * xc[:, 1]) / kx
    Z = (Xc[:, 0] + 1j * Xc[:, 1]) / kX
    for name, c, mu in (("source", z, mu_x / kx), ("target", Z, mu_X / kX)):
        spread = float(np.sqrt(q @ (c.real**2 + c.imag**2)))
        if spread <= COINCIDENT_RTOL * max(float(np.abs(mu).max()), 1e-300):
            raise DataError(f"{name} points are all coincident; a rotation cannot be determined")
    var_x = float(q @ (z.real**2 + z.imag**2))
    cross = complex(np.sum(q * np.conj(z) * Z))
    var_X = float(q @ (Z.real**2 + Z.imag**2))
    if abs(cross) <= 1e-12 * np.sqrt(var_x * var_X):
        raise DataError("source and target are not related by a similarity (their cross "
                        "term vanishes); the rotation is not determined (check the pairing)")
    alpha = float(np.angle(cross))
    s = abs(cross) / var_x * (kX / kx) if with_scale else 1.0
    c, si = np.cos(alpha), np.sin(alpha)
    R = np.array([[c, -si], [si, c]])
    T = mu_X - s * (R @ mu_x)
    resid = Xc - s * (xc @ R.T)
    unit = resid / kX
    sq = np.einsum("ij,ij->i", unit, unit)
    for a in (R, T, resid):
        a.setflags(write=False)
    return PlaneFit(alpha, R, T, float(s), resid, float(np.sqrt(sq.mean())) * kX,
                    float(np.sqrt(sq.max())) * kX, n)
