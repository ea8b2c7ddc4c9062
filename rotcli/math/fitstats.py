"""Fit statistics for a survey report: σ₀, redundancy, parameter standard deviations, outliers.

The fits of :mod:`rotcli.math.fit` (3-D, 7 parameters) and
:mod:`rotcli.math.fit2d` (2-D, 4 parameters) are the least-squares solution
of a Gauss–Markov model: the target coordinates are the observations, with
weight wᵢ for each coordinate of pair i, the source coordinates are fixed,
and ``X = T + s·R(Ω, Φ, Κ)·x`` (``X = T + s·R(α)·x`` in 2-D).  This module
gives the a-posteriori precision of that adjustment, linearised at the
solution.

Conventions
-----------
- Redundancy r = 3n − 7 (3n − 6 without scale); 2-D: r = 2n − 4 (2n − 3).
  n counts the pairs of positive weight.
- ``σ₀ = sqrt(Σ wᵢ·|dᵢ|² / r)``, the a-posteriori standard deviation of unit
  weight (a coordinate of weight 1); weights are used as given (not
  rescaled), so with weights 1/σᵢ², σ₀ ≈ 1 means the a-priori σᵢ hold.
  r = 0: σ₀ and the standard deviations are undefined (None / NaN).
- Parameter covariance ``σ₀²·(AᵀPA)⁻¹`` with A the Jacobian of the model at
  the solution, for the parameters as printed: T (m), Ω, Φ, Κ of R (SPEC
  §1) or α (radians here; the CLI converts to the output unit), and s in
  ppm (``(s − 1)·10⁶``).  It is computed for the translation at the source
  centroid (well conditioned) and propagated to T, so T's deviation
  includes the lever arm of the rotation about the origin.
- RMSE horizontal ``sqrt(mean(dx² + dy²))``, vertical ``sqrt(mean(dz²))``,
  over every pair (unweighted, as ``rmse``).
- Outlier flag: a pair whose largest absolute residual component exceeds
  ``k·σ₀/√wᵢ`` (k·σ₀ for weight 1, and for weight-0 pairs, which take no part
  in the fit but are still compared); k = ``outlier_k``, default 3.

Glossary
--------
names
    Parameter names in order: ``tx ty tz omega phi kappa scale`` (3-D) or
    ``tx ty angle scale`` (2-D); ``scale`` is absent without scale.
std
    Standard deviations in m, radians, ppm, in the order of ``names``.

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(1)
>>> x = rng.normal(size=(10, 3)) * 100
>>> d = rng.normal(size=(10, 3)) * 0.01
>>> st = similarity_statistics(x, d, np.eye(3), 1.0)
>>> st.redundancy, st.names
(23, ('tx', 'ty', 'tz', 'omega', 'phi', 'kappa', 'scale'))
>>> bool(abs(st.sigma0 - np.sqrt((d ** 2).sum() / 23)) < 1e-15)
True
"""

from __future__ import annotations

import numpy as np

from rotcli.math.fitprep import unit_scale
from rotcli.math.opk import matrix_to_opk
from rotcli.record import field, record

__all__ = ["FitStatistics", "OUTLIER_K", "similarity_statistics", "plane_statistics"]

#: Default k of the outlier flag |d| > k·σ₀.
OUTLIER_K = 3.0


@record(frozen=True, eq=False)
class FitStatistics:
    """Precision of a fitted similarity (module docstring).

    Attributes
    ----------
    redundancy : int
    sigma0 : float or None
        None when the redundancy is 0.
    names : tuple of str
    std : ndarray (k,)
        m, radians, ppm; NaN when undetermined.
    covariance : ndarray (k, k)
    rmse_horizontal : float
    rmse_vertical : float or None
        None for 2-D fits.
    outlier_k : float
    outliers : ndarray (N,) of bool
    """

    redundancy: int
    sigma0: float | None
    names: tuple
    std: np.ndarray
    covariance: np.ndarray = field(repr=False)
    rmse_horizontal: float
    rmse_vertical: float | None
    outlier_k: float
    outliers: np.ndarray = field(repr=False)

    def std_of(self, name: str) -> float:
        """The standard deviation of one parameter by name."""
        return float(self.std[self.names.index(name)])


def _raw_weights(weights, n: int) -> np.ndarray:
    return np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)


def _adjust(jac: np.ndarray, w: np.ndarray, resid: np.ndarray, unknowns: int):
    """σ₀, redundancy and the covariance of the centred parameters.

    ``jac`` is (N, dim, k), ``w`` (N,), ``resid`` (N, dim).
    """
    dim = resid.shape[1]
    used = w > 0
    r = dim * int(np.count_nonzero(used)) - unknowns
    if r <= 0:
        return None, max(r, 0), np.full((unknowns, unknowns), np.nan)
    sigma0 = float(np.sqrt(np.einsum("i,ij,ij->", w, resid, resid) / r))
    normal = np.einsum("i,idk,idl->kl", w, jac, jac)
    scale = np.sqrt(np.diag(normal))
    scale[scale == 0] = 1.0
    scaled = normal / np.outer(scale, scale)   # Jacobi preconditioning
    if np.linalg.cond(scaled) > 1e14:
        return sigma0, r, np.full((unknowns, unknowns), np.nan)
    q = np.linalg.inv(scaled) / np.outer(scale, scale)
    return sigma0, r, sigma0**2 * q


def _outliers(resid: np.ndarray, w: np.ndarray, sigma0, k: float) -> np.ndarray:
    if sigma0 is None:
        return np.zeros(len(resid), dtype=bool)
    limit = np.where(w > 0, k * sigma0 / np.sqrt(np.where(w > 0, w, 1.0)), k * sigma0)
    return np.abs(resid).max(axis=1) > limit


def _skew_apply(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.cross(a, v)


def similarity_statistics(source, residuals, matrix, scale, *, weights=None, with_scale=True,
                          outlier_k: float = OUTLIER_K) -> FitStatistics:
    """Statistics of a 3-D fit ``X = T + s·R·x`` (module docstring).

    Parameters
    ----------
    source : array_like (N, 3)
        The source points of the fit.
    residuals : array_like (N, 3)
        ``X − (T + s·R·x)``.
    matrix : array_like (3, 3)
        The fitted R.
    scale : float
        The fitted s.
    weights : array_like (N,), optional
        As given to the fit (unit weight 1).
    with_scale : bool
        Whether s was estimated.
    outlier_k : float
        k of the outlier flag.

    Returns
    -------
    FitStatistics
    """
    x = np.asarray(source, dtype=np.float64)
    d = np.asarray(residuals, dtype=np.float64)
    # Work at unit size (powers of two, exact): sums of squares of coordinates
    # near 1e160 would overflow.  Source units / kx, target units / kX.
    kx, kX = unit_scale(x - x.mean(axis=0)), unit_scale(d)
    st = _similarity_statistics(x / kx, d / kX, matrix, scale * kx / kX, weights, with_scale,
                                outlier_k)
    return _scaled_back(st, kx, kX, [kX] * 3 + [1.0] * 3 + ([kX / kx] if with_scale else []))


def _similarity_statistics(x, d, matrix, scale, weights, with_scale, outlier_k):
    R = np.asarray(matrix, dtype=np.float64)
    n = len(x)
    w = _raw_weights(weights, n)
    omega, phi, _ = matrix_to_opk(R, warn=False)
    axes = np.array([[1.0, 0.0, 0.0],
                     [0.0, np.cos(omega), np.sin(omega)],
                     R[:, 2]])                   # dR/dθ_k = [a_k]× · R
    wsum = w.sum() if w.sum() > 0 else 1.0
    centroid = (w @ x) / wsum
    rx = (x - centroid) @ R.T                      # R·(x − x̄)
    cols = [np.broadcast_to(np.eye(3), (n, 3, 3))]
    cols.append(np.stack([scale * _skew_apply(a, rx) for a in axes], axis=-1))
    if with_scale:
        cols.append(1e-6 * rx[:, :, None])
    jac = np.concatenate(cols, axis=-1)            # (N, 3, k)
    k = jac.shape[-1]
    sigma0, r, cov_c = _adjust(jac, w, d, k)
    # T = T_c − s·R·x̄: propagate from the centred translation T_c.
    rc = R @ centroid
    g = np.eye(k)
    for j, a in enumerate(axes):
        g[:3, 3 + j] = -scale * np.cross(a, rc)
    if with_scale:
        g[:3, 6] = -1e-6 * rc
    cov = g @ cov_c @ g.T
    names = ("tx", "ty", "tz", "omega", "phi", "kappa") + (("scale",) if with_scale else ())
    return FitStatistics(r, sigma0, names, np.sqrt(np.diag(cov)), cov,
                         float(np.sqrt(np.mean(d[:, 0]**2 + d[:, 1]**2))),
                         float(np.sqrt(np.mean(d[:, 2]**2))), float(outlier_k),
                         _outliers(d, w, sigma0, outlier_k))


def plane_statistics(source, residuals, angle, scale, *, weights=None, with_scale=True,
                     outlier_k: float = OUTLIER_K) -> FitStatistics:
    """Statistics of a 2-D fit ``X = T + s·R(α)·x`` (module docstring).

    Parameters are as :func:`similarity_statistics`, with (N, 2) points and
    the angle α in radians.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0], [100.0, 100.0]])
    >>> d = np.array([[0.01, 0.0], [-0.01, 0.0], [0.0, 0.01], [0.0, -0.01]])
    >>> st = plane_statistics(x, d, 0.0, 1.0)
    >>> st.redundancy, st.names, st.rmse_vertical
    (4, ('tx', 'ty', 'angle', 'scale'), None)
    """
    x = np.asarray(source, dtype=np.float64)
    d = np.asarray(residuals, dtype=np.float64)
    kx, kX = unit_scale(x - x.mean(axis=0)), unit_scale(d)   # unit size, as in 3-D
    st = _plane_statistics(x / kx, d / kX, angle, scale * kx / kX, weights, with_scale,
                           outlier_k)
    return _scaled_back(st, kx, kX, [kX] * 2 + [1.0] + ([kX / kx] if with_scale else []))


def _scaled_back(st: FitStatistics, kx: float, kX: float, factors) -> FitStatistics:
    factors = np.asarray(factors, dtype=np.float64)
    with np.errstate(over="ignore"):   # a variance of (1e157 m)² is not a float: inf
        cov = st.covariance * np.outer(factors, factors)
    return FitStatistics(st.redundancy, None if st.sigma0 is None else st.sigma0 * kX,
                         st.names, st.std * factors, cov, st.rmse_horizontal * kX,
                         None if st.rmse_vertical is None else st.rmse_vertical * kX,
                         st.outlier_k, st.outliers)


def _plane_statistics(x, d, angle, scale, weights, with_scale, outlier_k):
    n = len(x)
    w = _raw_weights(weights, n)
    c, s_ = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s_], [s_, c]])
    wsum = w.sum() if w.sum() > 0 else 1.0
    centroid = (w @ x) / wsum
    rx = (x - centroid) @ R.T
    turned = np.column_stack([-rx[:, 1], rx[:, 0]])   # dR/dα·x = J·R·x
    cols = [np.broadcast_to(np.eye(2), (n, 2, 2)), scale * turned[:, :, None]]
    if with_scale:
        cols.append(1e-6 * rx[:, :, None])
    jac = np.concatenate(cols, axis=-1)
    k = jac.shape[-1]
    sigma0, r, cov_c = _adjust(jac, w, d, k)
    rc = R @ centroid
    g = np.eye(k)
    g[:2, 2] = -scale * np.array([-rc[1], rc[0]])
    if with_scale:
        g[:2, 3] = -1e-6 * rc
    cov = g @ cov_c @ g.T
    names = ("tx", "ty", "angle") + (("scale",) if with_scale else ())
    return FitStatistics(r, sigma0, names, np.sqrt(np.diag(cov)), cov,
                         float(np.sqrt(np.mean(d[:, 0]**2 + d[:, 1]**2))), None,
                         float(outlier_k), _outliers(d, w, sigma0, outlier_k))
