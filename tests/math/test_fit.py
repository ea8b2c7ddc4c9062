"""Tests of rotcli.math.fit (least-squares similarity, Umeyama 1991).

The reference is an independent implementation of Horn 1987 (unit
quaternions: largest eigenvector of the 4×4 symmetric matrix N) written
here.  Horn gives two scales: the *asymmetric* one,
``s = Σ w X'·R x' / Σ w |x'|²``, is the least-squares scale in the target
frame and equals Umeyama's ``trace(D·S)/σ²_x`` to rounding; the
*symmetric* one, ``s = sqrt(Σ w |X'|² / Σ w |x'|²)``, only agrees when the
data fit exactly (checked below).
"""

from __future__ import annotations

import doctest
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import rotcli.math.fit as fit_module
from rotcli.errors import DataError
from rotcli.math.fit import SimilarityFit, fit_similarity

ROOT = Path(__file__).resolve().parents[2]   # the repository (rotcli importable from there)
UTM_T = np.array([5e5, 4.2e6, 100.0])


# ----------------------------------------------------------- Horn 1987


def quat_to_matrix(q):
    """Hamilton unit quaternion (q0 scalar) to rotation matrix."""
    q0, qx, qy, qz = q / np.linalg.norm(q)
    return np.array(
        [
            [q0 * q0 + qx * qx - qy * qy - qz * qz, 2 * (qx * qy - q0 * qz), 2 * (qx * qz + q0 * qy)],
            [2 * (qy * qx + q0 * qz), q0 * q0 - qx * qx + qy * qy - qz * qz, 2 * (qy * qz - q0 * qx)],
            [2 * (qz * qx - q0 * qy), 2 * (qz * qy + q0 * qx), q0 * q0 - qx * qx - qy * qy + qz * qz],
        ]
    )


def horn(left, right, w=None, scale="asymmetric"):
    """Horn 1987: right ≈ r0 + s·R(left).  Returns (R, r0, s, eigengap)."""
    left = np.asarray(left, float)
    right = np.asarray(right, float)
    w = np.ones(len(left)) if w is None else np.asarray(w, float)
    w = w / w.sum()
    cl = w @ left
    cr = w @ right
    lp = left - cl
    rp = right - cr
    M = (lp * w[:, None]).T @ rp  # M[a, b] = S_ab = Σ w a'_l b'_r
    (Sxx, Sxy, Sxz), (Syx, Syy, Syz), (Szx, Szy, Szz) = M
    N = np.array(
        [
            [Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx],
            [Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz],
            [Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy],
            [Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz],
        ]
    )
    evals, evecs = np.linalg.eigh(N)
    R = quat_to_matrix(evecs[:, -1])
    gap = (evals[-1] - evals[-2]) / max(abs(evals).max(), 1e-300)
    if scale == "asymmetric":
        s = np.sum(w * np.einsum("ij,ij->i", rp, lp @ R.T)) / np.sum(w * np.sum(lp**2, axis=1))
    elif scale == "symmetric":
        s = np.sqrt(np.sum(w * np.sum(rp**2, axis=1)) / np.sum(w * np.sum(lp**2, axis=1)))
    else:
        s = 1.0
    r0 = cr - s * R @ cl
    return R, r0, s, gap


def objective(x, X, R, T, s, w=None):
    d = X - (T + s * x @ R.T)
    sq = np.sum(d**2, axis=1)
    return float(sq.sum() if w is None else w @ sq)


def random_similarity(seed, big_t=True):
    rng = np.random.default_rng(seed)
    R = Rotation.random(rng=rng).as_matrix()
    s = rng.uniform(0.5, 2.0)
    T = UTM_T if big_t else rng.normal(size=3) * 10
    return rng, R, s, T


def assert_rotation(R):
    assert R.shape == (3, 3)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def assert_same_fit(f, g, *, t_scale=1.0, tol=1e-9):
    np.testing.assert_allclose(f.matrix, g.matrix, rtol=0, atol=tol)
    assert f.scale == pytest.approx(g.scale, rel=tol)
    np.testing.assert_allclose(f.translation, g.translation, rtol=0, atol=tol * t_scale)


# ----------------------------------------------------------- vs Horn


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 60),
    with_scale=st.booleans(),
    weighted=st.booleans(),
    noise=st.sampled_from([0.0, 1e-3, 0.1, 1.0]),
    big=st.booleans(),
)
def test_matches_horn_quaternion_method(seed, n, with_scale, weighted, noise, big):
    rng, R, s, T = random_similarity(seed, big_t=big)
    spread = rng.uniform(0.1, 1000.0)
    offset = UTM_T if big else np.zeros(3)
    x = offset + rng.normal(size=(n, 3)) * spread
    X = T + s * x @ R.T + rng.normal(size=(n, 3)) * noise * spread
    w = rng.uniform(0.1, 5.0, size=n) if weighted else None

    R_h, T_h, s_h, gap = horn(x, X, w, scale="asymmetric" if with_scale else "none")
    assume(gap > 1e-6)  # Horn's eigenvector is only well defined with a gap
    f = fit_similarity(x, X, weights=w, with_scale=with_scale)

    assert_rotation(f.matrix)
    np.testing.assert_allclose(f.matrix, R_h, rtol=0, atol=1e-9)
    assert f.scale == pytest.approx(s_h, rel=1e-9)
    t_scale = 1.0 + np.abs(T_h).max() + np.abs(X).max()
    np.testing.assert_allclose(f.translation, T_h, rtol=0, atol=1e-9 * t_scale)
    # Same minimum of the weighted sum (both are minimisers).
    fo = objective(x, X, f.matrix, f.translation, f.scale, w)
    ho = objective(x, X, R_h, T_h, s_h, w)
    assert fo <= ho * (1 + 1e-9) + 1e-18 * t_scale**2


def test_horn_symmetric_scale_matches_only_without_noise():
    rng, R, s, T = random_similarity(7)
    x = rng.normal(size=(50, 3)) * 100
    X = T + s * x @ R.T
    _, _, s_sym, _ = horn(x, X, scale="symmetric")
    assert fit_similarity(x, X).scale == pytest.approx(s_sym, rel=1e-12)

    Xn = X + rng.normal(size=X.shape) * 20.0
    _, _, s_sym, _ = horn(x, Xn, scale="symmetric")
    _, _, s_asym, _ = horn(x, Xn, scale="asymmetric")
    got = fit_similarity(x, Xn).scale
    assert got == pytest.approx(s_asym, rel=1e-12)
    assert abs(got - s_sym) > 1e-4 * s  # noise inflates the symmetric one


# ----------------------------------------------------------- recovery


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("source_offset", [np.zeros(3), np.array([4.9e5, 4.1e6, 50.0])])
def test_exact_recovery(seed, source_offset):
    rng, R, s, T = random_similarity(seed)
    x = source_offset + rng.uniform(-500, 500, size=(40, 3))
    X = T + s * x @ R.T
    f = fit_similarity(x, X)
    assert_rotation(f.matrix)
    np.testing.assert_allclose(f.matrix, R, rtol=0, atol=1e-9)
    assert f.scale == pytest.approx(s, rel=1e-9)
    # T = X̄ − s·R·x̄ is ill-conditioned when the source centroid is far
    # from the origin: rounding X to float64 (~2e-10 m at 4e6) tilts R by
    # ~1e-13, which the lever arm |x̄| ≈ 4e6 turns into ~1e-6 m in T (Horn's
    # method shows the same error).  Hence a tolerance relative to |x|.
    np.testing.assert_allclose(f.translation, T, rtol=1e-9, atol=1e-11 * np.abs(x).max())
    # The mapping itself is exact to the rounding of the inputs.
    assert f.max_residual < 1e-8
    assert f.rmse < 1e-8
    np.testing.assert_allclose(f.apply(x), X, rtol=0, atol=1e-8)
    assert f.points == 40


def test_recovery_under_noise():
    rng, R, s, T = random_similarity(11)
    n, sigma = 500, 0.01
    x = rng.uniform(-100, 100, size=(n, 3))
    X_true = T + s * x @ R.T
    X = X_true + rng.normal(size=(n, 3)) * sigma
    f = fit_similarity(x, X)
    angle = Rotation.from_matrix(f.matrix @ R.T).magnitude()
    # Expected per axis ~ sigma / (s·r·sqrt(n)), r ≈ 80 the lever arm: ~1e-5.
    assert angle < 5e-5
    assert f.scale == pytest.approx(s, rel=1e-5)
    # Predicted points are better than the measurements themselves.
    pred_err = np.sqrt(np.mean(np.sum((f.apply(x) - X_true) ** 2, axis=1)))
    assert pred_err < sigma
    # rmse ≈ sigma·sqrt(3·(1 − 7/(3n))) for 7 parameters.
    assert f.rmse == pytest.approx(sigma * np.sqrt(3), rel=0.1)


def test_residuals_rmse_consistent_with_direct_computation():
    rng, R, s, T = random_similarity(3)
    x = rng.normal(size=(30, 3)) * 50
    X = T + s * x @ R.T + rng.normal(size=(30, 3)) * 0.5
    f = fit_similarity(x, X)
    d = X - (f.translation + f.scale * x @ f.matrix.T)
    np.testing.assert_allclose(f.residuals, d, rtol=0, atol=1e-8)
    np.testing.assert_allclose(f.residuals, X - f.apply(x), rtol=0, atol=1e-8)
    norms = np.linalg.norm(d, axis=1)
    assert f.rmse == pytest.approx(np.sqrt(np.mean(norms**2)), rel=1e-9)
    assert f.max_residual == pytest.approx(norms.max(), rel=1e-9)
    # Centred residuals sum to zero (T is the centroid difference).
    np.testing.assert_allclose(f.residuals.mean(axis=0), 0, atol=1e-9)


def test_local_optimality():
    """Nudging any parameter increases the (weighted) objective."""
    rng, R, s, T = random_similarity(5)
    x = rng.normal(size=(25, 3)) * 10
    X = T + s * x @ R.T + rng.normal(size=(25, 3))
    w = rng.uniform(0.5, 2, size=25)
    for with_scale in (True, False):
        f = fit_similarity(x, X, weights=w, with_scale=with_scale)
        base = objective(x, X, f.matrix, f.translation, f.scale, w)
        for _ in range(20):
            dR = Rotation.from_rotvec(rng.normal(size=3) * 1e-3).as_matrix()
            dT = rng.normal(size=3) * 1e-2
            ds = (1 + rng.normal() * 1e-3) if with_scale else 1.0
            assert objective(x, X, dR @ f.matrix, f.translation, f.scale, w) > base
            assert objective(x, X, f.matrix, f.translation + dT, f.scale, w) > base
            if with_scale:
                assert objective(x, X, f.matrix, f.translation, f.scale * ds, w) > base


def test_three_points_coplanar_determine_similarity():
    rng, R, s, T = random_similarity(2)
    x = np.array([[0.0, 0, 0], [10, 0, 0], [3, 7, 0]])
    f = fit_similarity(x, T + s * x @ R.T)
    np.testing.assert_allclose(f.matrix, R, atol=1e-9)
    assert f.scale == pytest.approx(s, rel=1e-9)
    np.testing.assert_allclose(f.translation, T, rtol=1e-9)


def test_coplanar_cloud():
    rng, R, s, T = random_similarity(4)
    x = np.c_[rng.normal(size=(100, 2)) * 30, np.zeros(100)]
    f = fit_similarity(x, T + s * x @ R.T)
    np.testing.assert_allclose(f.matrix, R, atol=1e-9)
    assert f.scale == pytest.approx(s, rel=1e-9)


# ----------------------------------------------------------- mirrors


@pytest.mark.parametrize("seed", range(4))
def test_mirrored_data_gives_proper_rotation(seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(40, 3)) * [30, 20, 10]
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    H = np.eye(3) - 2 * np.outer(normal, normal)  # Householder reflection
    X = UTM_T + x @ H.T
    for with_scale in (True, False):
        f = fit_similarity(x, X, with_scale=with_scale)
        assert_rotation(f.matrix)
        R_h, T_h, s_h, _ = horn(x, X, scale="asymmetric" if with_scale else "none")
        np.testing.assert_allclose(f.matrix, R_h, atol=1e-9)
        assert f.scale == pytest.approx(s_h, rel=1e-9)
        assert f.rmse > 1.0  # a reflection cannot be matched by a rotation
        assert f.scale > 0


def test_mirrored_planar_data_is_a_half_turn():
    """In 3-D, mirroring a plane across a line in it is a 180° rotation."""
    rng = np.random.default_rng(9)
    x = np.c_[rng.normal(size=(20, 2)) * 10, np.zeros(20)]
    X = x * [-1, 1, 1]
    f = fit_similarity(x, X)
    assert_rotation(f.matrix)
    assert f.max_residual < 1e-9
    assert Rotation.from_matrix(f.matrix).magnitude() == pytest.approx(np.pi)


# ----------------------------------------------------------- weights


def noisy_pairs(seed, n=30, noise=0.5):
    rng, R, s, T = random_similarity(seed)
    x = UTM_T * 0.99 + rng.normal(size=(n, 3)) * 100
    X = T + s * x @ R.T + rng.normal(size=(n, 3)) * noise
    return rng, x, X


def test_zero_weight_outlier_has_no_influence():
    rng, x, X = noisy_pairs(1)
    X_out = X.copy()
    X_out[7] += [300.0, -200.0, 50.0]
    w = np.ones(len(x))
    w[7] = 0.0
    f = fit_similarity(x, X_out, weights=w)
    g = fit_similarity(np.delete(x, 7, axis=0), np.delete(X, 7, axis=0))
    assert_same_fit(f, g, t_scale=1e7, tol=1e-11)
    np.testing.assert_allclose(np.delete(f.residuals, 7, axis=0), g.residuals, atol=1e-8)
    # The outlier's own residual is reported, and counts in the rmse.
    assert f.points == len(x) and g.points == len(x) - 1
    assert np.linalg.norm(f.residuals[7]) > 300
    assert f.max_residual == pytest.approx(np.linalg.norm(f.residuals[7]))
    assert f.rmse > g.rmse
    # With weight 1 the outlier does pull the fit.
    h = fit_similarity(x, X_out)
    assert np.abs(h.translation - g.translation).max() > 1e-3


def test_integer_weights_equal_duplicated_points():
    rng, x, X = noisy_pairs(2)
    w = rng.integers(1, 5, size=len(x))
    f = fit_similarity(x, X, weights=w)
    g = fit_similarity(np.repeat(x, w, axis=0), np.repeat(X, w, axis=0))
    assert_same_fit(f, g, t_scale=1e7, tol=1e-10)


def test_boolean_mask_as_weights():
    rng, x, X = noisy_pairs(6)
    mask = np.ones(len(x), bool)
    mask[[2, 5]] = False
    f = fit_similarity(x, X, weights=mask)
    g = fit_similarity(x[mask], X[mask])
    assert_same_fit(f, g, t_scale=1e7, tol=1e-11)


def test_only_weight_ratios_matter():
    rng, x, X = noisy_pairs(3)
    w = rng.uniform(0.1, 3, size=len(x))
    f = fit_similarity(x, X, weights=w)
    g = fit_similarity(x, X, weights=w * 1e200)
    assert_same_fit(f, g, t_scale=1e7, tol=1e-12)
    h = fit_similarity(x, X, weights=np.ones(len(x)) * 7)
    assert_same_fit(h, fit_similarity(x, X), t_scale=1e7, tol=1e-12)


# ----------------------------------------------------------- no scale


def test_without_scale_is_the_rigid_solution():
    rng, R, s, T = random_similarity(6)
    x = rng.normal(size=(40, 3)) * 100
    X = T + 1.3 * x @ R.T + rng.normal(size=(40, 3))
    w = rng.uniform(0.2, 2, size=40)
    f = fit_similarity(x, X, weights=w, with_scale=False)
    assert f.scale == 1.0 and isinstance(f.scale, float)
    R_h, T_h, _, _ = horn(x, X, w, scale="none")
    np.testing.assert_allclose(f.matrix, R_h, atol=1e-12)
    np.testing.assert_allclose(f.translation, T_h, rtol=1e-12)
    # T is the weighted centroid difference for s = 1.
    wn = w / w.sum()
    np.testing.assert_allclose(f.translation, wn @ X - f.matrix @ (wn @ x), rtol=1e-12)
    # R does not depend on whether the scale is fitted.
    g = fit_similarity(x, X, weights=w)
    np.testing.assert_allclose(f.matrix, g.matrix, atol=1e-13)
    assert g.scale == pytest.approx(1.3, rel=1e-3)


def test_without_scale_exact_rigid_motion():
    rng, R, _, T = random_similarity(8)
    x = UTM_T + rng.normal(size=(20, 3)) * 200
    f = fit_similarity(x, T + x @ R.T, with_scale=False)
    np.testing.assert_allclose(f.matrix, R, atol=1e-9)
    # Lever-arm conditioning of T, as in test_exact_recovery.
    np.testing.assert_allclose(f.translation, T, rtol=1e-9, atol=1e-11 * np.abs(x).max())
    assert f.max_residual < 1e-7


# ----------------------------------------------------------- result object


def test_result_object():
    rng, x, X = noisy_pairs(4)
    f = fit_similarity(x.tolist(), X.tolist())
    assert isinstance(f, SimilarityFit)
    assert f.matrix.dtype == np.float64 and f.translation.shape == (3,)
    assert f.residuals.shape == x.shape
    assert isinstance(f.rmse, float) and isinstance(f.max_residual, float)
    assert isinstance(f.points, int)
    for a in (f.matrix, f.translation, f.residuals):
        with pytest.raises(ValueError):
            a[0] = 0
    with pytest.raises(AttributeError):
        f.scale = 2.0
    assert "residuals" not in repr(f)
    np.testing.assert_allclose(f.apply(x[0]), f.apply(x[:1])[0])
    with pytest.raises(DataError, match=r"shape \(N, 3\) or \(3,\), got \(2,\)"):
        f.apply([1.0, 2.0])


def test_inputs_not_modified_and_dtypes_accepted():
    rng, x, X = noisy_pairs(5)
    x0, X0 = x.copy(), X.copy()
    f = fit_similarity(x, X)
    np.testing.assert_array_equal(x, x0)
    np.testing.assert_array_equal(X, X0)
    xi = np.round(x).astype(np.int64)
    Xi = np.round(X).astype(np.int64)
    assert fit_similarity(xi, Xi).matrix.dtype == np.float64
    # float32 input is promoted to float64 (centred first: float32 cannot
    # hold UTM coordinates to the centimetre).
    g = fit_similarity((x - x.mean(0)).astype(np.float32), X)
    assert g.matrix.dtype == np.float64
    assert_rotation(g.matrix)
    assert f.points == 30


# ----------------------------------------------------------- degenerate

GOOD = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])


@pytest.mark.parametrize(
    "source, target, kwargs, message",
    [
        (GOOD, GOOD[:3], {}, r"same shape .*: expected target shape \(4, 3\), got \(3, 3\)"),
        (GOOD[:, :2], GOOD[:, :2], {}, r"source points must have shape \(N, 3\), got \(4, 2\)"),
        (GOOD, GOOD[:, :2], {}, r"target points must have shape \(N, 3\), got \(4, 2\)"),
        (GOOD.ravel(), GOOD.ravel(), {}, r"source points must have shape \(N, 3\), got \(12,\)"),
        (GOOD[:2], GOOD[:2], {}, r"need at least 3 point pairs, got 2"),
        (GOOD[:0], GOOD[:0], {}, r"need at least 3 point pairs, got 0"),
        ([[0, 0, 0], [1, 2]], GOOD, {}, r"source points are not a regular array"),
        (np.array([["a", "b", "c"]] * 4), GOOD, {}, r"source points must be real numbers"),
        (GOOD + 1j, GOOD, {}, r"source points must be real numbers, got dtype complex128"),
        (np.where(np.eye(4, 3) == 1, np.nan, GOOD), GOOD, {},
         r"source points have non-finite values \(NaN or inf\) in 3 row\(s\), first at row 0"),
        (GOOD, np.vstack([GOOD[:3], [0, np.inf, 0]]), {},
         r"target points have non-finite values .* first at row 3"),
        (GOOD, GOOD, {"weights": [1, 1, 1]}, r"weights must have shape \(4,\), one per point pair, got \(3,\)"),
        (GOOD, GOOD, {"weights": [1, -1, 1, 1]}, r"weights must be >= 0, got -1.0 at row 1"),
        (GOOD, GOOD, {"weights": [1, np.nan, 1, 1]}, r"weights must be finite, got nan at row 1"),
        (GOOD, GOOD, {"weights": [0, 0, 0, 0]}, r"weights are all zero"),
        (GOOD, GOOD, {"weights": [1, 0, 0, 1]}, r"need at least 3 point pairs with positive weight, got 2"),
        (np.ones((5, 3)) * [5e5, 4.2e6, 100], GOOD[[0, 1, 2, 3, 0]], {}, r"source points are all coincident"),
        (np.zeros((4, 3)), GOOD, {}, r"source points are all coincident"),
        (GOOD, np.ones((4, 3)), {}, r"target points are all coincident"),
        (GOOD, np.ones((4, 3)), {"with_scale": False}, r"target points are all coincident"),
        (np.outer(np.arange(5.0), [1, 2, 3]) + UTM_T, GOOD[[0, 1, 2, 3, 0]], {}, r"source points are collinear"),
        (GOOD, np.outer(np.arange(4.0), [1, -1, 0.5]), {"with_scale": False}, r"target points are collinear"),
    ],
)
def test_degenerate_input_raises_data_error(source, target, kwargs, message):
    with pytest.raises(DataError, match=message):
        fit_similarity(source, target, **kwargs)


def test_collinear_after_weighting():
    # Not collinear as given; collinear once the zero-weight point is left out.
    x = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    with pytest.raises(DataError, match="source points are collinear"):
        fit_similarity(x, GOOD, weights=[1, 1, 1, 0])


def test_nearly_collinear_within_tolerance_is_an_error_beyond_is_not():
    line = np.outer(np.linspace(-500, 500, 6), [1.0, 0, 0])
    bump = np.zeros((6, 3))
    bump[2, 1] = 1.0
    rng, R, s, T = random_similarity(1)
    for eps, ok in [(1e-5, False), (1e-2, True)]:  # thickness / length ~ eps/1000
        x = line + bump * eps
        X = T + s * x @ R.T
        if ok:
            fit_similarity(x, X)
        else:
            with pytest.raises(DataError, match="collinear"):
                fit_similarity(x, X)


def test_uncorrelated_clouds_rank_deficient_cross_covariance():
    # Neither cloud is collinear, but Σ = Σ X'x'ᵀ = [[2, 2, 0], 0, 0]/4 has
    # rank 1: this pairing (a square onto a rectangle, shuffled) fixes no
    # rotation.
    x = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    X = np.array([[1.0, 0, 0], [-1, 0, 0], [1, 1, 0], [-1, 1, 0]])
    with pytest.raises(DataError, match="cross-covariance has rank < 2"):
        fit_similarity(x, X)


def test_data_error_is_a_value_error():
    with pytest.raises(ValueError):
        fit_similarity(GOOD[:2], GOOD[:2])


# ----------------------------------------------------------- module hygiene


def test_docstring_examples_run():
    result = doctest.testmod(fit_module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_no_scipy_at_runtime():
    code = "import sys, rotcli.math.fit; assert 'scipy' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_all_exports():
    assert set(fit_module.__all__) == {"COINCIDENT_RTOL", "RANK_RTOL", "SimilarityFit", "fit_similarity",
                                       "check_finite", "normalised_weights", "weighted_centre",
                                       "unit_scale"}
