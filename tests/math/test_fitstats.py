"""Fit statistics and the 2-D fit against independent adjustments written here.

3-D: a Gauss–Markov adjustment of ``X = T + s·R·x`` (parameters T, Ω, Φ, Κ,
s in ppm) by Gauss–Newton with a numerical Jacobian, R from scipy's
``Rotation.from_euler('XYZ', …)`` (rotcli's R_Ω·R_Φ·R_Κ), uncentred.
2-D: the linear 4-parameter model ``X = c + a·x − b·y, Y = d + b·x + a·y``
solved directly with numpy's lstsq, its covariance propagated to α and s.
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot

import rotcli.math.fit2d as fit2d_module
import rotcli.math.fitstats as fitstats_module
from rotcli.errors import DataError
from rotcli.math.fit import fit_similarity
from rotcli.math.fit2d import fit_plane_similarity
from rotcli.math.fitstats import plane_statistics, similarity_statistics


def gauss_markov_3d(x, X, w, p0, with_scale=True):
    """Independent GM adjustment; returns params, σ₀, std (m, rad, ppm), redundancy."""

    def model(p):
        R = SciRot.from_euler("XYZ", p[3:6]).as_matrix()
        s = 1.0 + (p[6] * 1e-6 if with_scale else 0.0)
        return (p[:3] + s * x @ R.T).reshape(-1)

    k = 7 if with_scale else 6
    p = np.array(p0[:k], dtype=float)
    P = np.repeat(w, 3)
    steps = np.array([1.0] * 3 + [1e-7] * 3 + [0.1])[:k]   # central differences
    sw = np.sqrt(P)[:, None]
    for _ in range(20):
        f0 = model(p)
        A = np.column_stack([(model(p + e) - model(p - e)) / (2 * h)
                             for e, h in ((np.eye(k)[i] * steps[i], steps[i]) for i in range(k))])
        l = X.reshape(-1) - f0
        # QR (lstsq) on the column-scaled, weighted design: the uncentred
        # normal equations would square a condition number of ~1e4 at UTM size
        cn = np.linalg.norm(A * sw, axis=0)
        dp = np.linalg.lstsq(A * sw / cn, sw[:, 0] * l, rcond=None)[0] / cn
        p = p + dp
    v = X.reshape(-1) - model(p)
    r = 3 * int(np.count_nonzero(w)) - k
    sigma0 = np.sqrt(v @ (P * v) / r)
    q, rr = np.linalg.qr(A * sw / cn)
    rinv = np.linalg.inv(rr)
    cov = sigma0**2 * (rinv @ rinv.T) / np.outer(cn, cn)
    return p, sigma0, np.sqrt(np.diag(cov)), r


@pytest.mark.parametrize("offset", [np.zeros(3), np.array([5e5, 4.2e6, 300.0])])
@pytest.mark.parametrize("with_scale", [True, False])
@pytest.mark.parametrize("weighted", [False, True])
def test_sigma0_and_std_devs_match_gauss_markov(offset, with_scale, weighted):
    rng = np.random.default_rng(7)
    n = 12
    x = rng.uniform(-500, 500, size=(n, 3)) + offset
    R = SciRot.from_euler("XYZ", [0.02, -0.01, 0.7]).as_matrix()
    X = np.array([100.0, -200.0, 50.0]) + 1.0002 * x @ R.T + rng.normal(size=(n, 3)) * 0.02
    w = rng.uniform(0.5, 2.0, size=n) if weighted else np.ones(n)
    fit = fit_similarity(x, X, weights=w if weighted else None, with_scale=with_scale)
    st = similarity_statistics(x, fit.residuals, fit.matrix, fit.scale,
                               weights=w if weighted else None, with_scale=with_scale)
    opk = SciRot.from_matrix(fit.matrix).as_euler("XYZ")
    p0 = [*fit.translation, *opk, (fit.scale - 1) * 1e6]
    p, sigma0, std, r = gauss_markov_3d(x, X, w, p0, with_scale)
    # the closed form is the GM minimum: the same parameters to 1e-4 of their
    # standard deviations (at UTM size T's is tens of metres, the lever arm of
    # the rotation about the origin, and the uncentred GM iteration only
    # settles to ~1e-4 m along that flat direction)
    assert np.all(np.abs(p - p0[:len(p)]) <= 1e-4 * std + 1e-9)
    assert st.redundancy == r == 3 * n - (7 if with_scale else 6)
    assert st.sigma0 == pytest.approx(sigma0, rel=1e-6)
    assert st.std == pytest.approx(std, rel=1e-4)
    assert st.names[-1] == ("scale" if with_scale else "kappa")


def test_outlier_flag_and_rmse_split():
    rng = np.random.default_rng(3)
    x = rng.uniform(-100, 100, size=(15, 3))
    X = x + rng.normal(size=(15, 3)) * 0.005
    X[4, 2] += 0.5                                  # one blunder in height
    fit = fit_similarity(x, X)
    st = similarity_statistics(x, fit.residuals, fit.matrix, fit.scale)
    assert st.outliers.tolist() == [i == 4 for i in range(15)]
    d = fit.residuals
    assert st.rmse_horizontal == pytest.approx(np.sqrt(np.mean(d[:, 0]**2 + d[:, 1]**2)))
    assert st.rmse_vertical == pytest.approx(np.sqrt(np.mean(d[:, 2]**2)))
    assert np.hypot(st.rmse_horizontal, st.rmse_vertical) == pytest.approx(fit.rmse)
    loose = similarity_statistics(x, d, fit.matrix, fit.scale, outlier_k=1e6)
    assert not loose.outliers.any()


def test_zero_redundancy_2d():
    st = plane_statistics([[0.0, 0.0], [1.0, 0.0]], np.zeros((2, 2)), 0.3, 2.0)
    assert st.redundancy == 0 and st.sigma0 is None and np.isnan(st.std).all()
    assert not st.outliers.any()


# --------------------------------------------------------------- 2-D


def linear_4param(x, X, w):
    """Direct linear solve of X = c + a·x − b·y, Y = d + b·x + a·y (weighted)."""
    n = len(x)
    A = np.zeros((2 * n, 4))
    A[0::2] = np.column_stack([np.ones(n), np.zeros(n), x[:, 0], -x[:, 1]])
    A[1::2] = np.column_stack([np.zeros(n), np.ones(n), x[:, 1], x[:, 0]])
    l = X.reshape(-1)
    sw = np.sqrt(np.repeat(w, 2))
    sol, *_ = np.linalg.lstsq(A * sw[:, None], l * sw, rcond=None)
    v = l - A @ sol
    r = 2 * n - 4
    sigma0 = np.sqrt(np.sum(np.repeat(w, 2) * v**2) / r)
    cov = sigma0**2 * np.linalg.inv(A.T @ (A * np.repeat(w, 2)[:, None]))
    c, d, a, b = sol
    alpha, s = np.arctan2(b, a), np.hypot(a, b)
    # (c, d, a, b) -> (c, d, α, s in ppm)
    J = np.zeros((4, 4))
    J[0, 0] = J[1, 1] = 1
    J[2, 2], J[2, 3] = -b / s**2, a / s**2
    J[3, 2], J[3, 3] = a / s * 1e6, b / s * 1e6
    return (c, d), alpha, s, sigma0, np.sqrt(np.diag(J @ cov @ J.T))


@pytest.mark.parametrize("offset", [np.zeros(2), np.array([5e5, 4.2e6])])
@pytest.mark.parametrize("weighted", [False, True])
def test_plane_fit_matches_direct_linear_solve(offset, weighted):
    rng = np.random.default_rng(11)
    n = 9
    x = rng.uniform(-300, 300, size=(n, 2)) + offset
    a = np.radians(-37.0)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    X = np.array([1234.5, -987.6]) + 0.9996 * x @ R.T + rng.normal(size=(n, 2)) * 0.01
    w = rng.uniform(0.5, 2, size=n) if weighted else np.ones(n)
    fit = fit_plane_similarity(x, X, weights=w if weighted else None)
    t, alpha, s, sigma0, std = linear_4param(x, X, w)
    st = plane_statistics(x, fit.residuals, fit.angle, fit.scale,
                          weights=w if weighted else None)
    # the same solution, to 1e-4 of each parameter's standard deviation (the
    # uncentred direct solve loses digits at UTM size: ~1e-5 of them)
    got = np.array([*fit.translation, fit.angle, (fit.scale - 1) * 1e6])
    want = np.array([*t, alpha, (s - 1) * 1e6])
    assert np.all(np.abs(got - want) <= 1e-4 * std + 1e-12)
    assert st.redundancy == 2 * n - 4
    assert st.sigma0 == pytest.approx(sigma0, rel=1e-6)
    assert st.std == pytest.approx(std, rel=1e-4)


def test_plane_fit_rigid_and_errors():
    x = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 5.0]])
    X = x @ np.array([[0.0, -1.0], [1.0, 0.0]]).T * 3.0
    rigid = fit_plane_similarity(x, X, with_scale=False)
    assert rigid.scale == 1.0 and rigid.angle == pytest.approx(np.pi / 2)
    with pytest.raises(DataError, match="at least 2"):
        fit_plane_similarity(x[:1], X[:1])
    with pytest.raises(DataError, match="shape"):
        fit_plane_similarity(np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(DataError, match="non-finite"):
        fit_plane_similarity([[0, 0], [1, np.nan]], [[0, 0], [1, 1]])


@pytest.mark.parametrize("module", [fit2d_module, fitstats_module])
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
