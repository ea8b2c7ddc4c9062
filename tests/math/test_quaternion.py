"""Quaternions (seed §3.5): M(q), Q(q), Q̄(q), Hamilton algebra, unit checks, the seed errata.

Oracles: the seed's formulas written out here, Hamilton's rules on 1, i, j, k,
an independent scalar/vector product, scipy and transforms3d.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot
from transforms3d.quaternions import qmult, quat2mat

from rotcli import DataError, RenormalizedWarning, Rotation
from rotcli.math import (
    canonical_quat,
    check_unit_quat,
    from_scalar_last,
    matrix_to_opk,
    matrix_to_quat,
    opk_to_matrix,
    quat_conjugate,
    quat_inverse,
    quat_left_matrix,
    quat_multiply,
    quat_right_matrix,
    quat_to_matrix,
    to_scalar_last,
)
from rotcli.math.quaternion import UNIT_TOLERANCE

ONE = np.array([1.0, 0, 0, 0])
I = np.array([0.0, 1, 0, 0])
J = np.array([0.0, 0, 1, 0])
K = np.array([0.0, 0, 0, 1])

RNG = np.random.default_rng(42)
RANDOM_Q = RNG.normal(size=(50, 4))
RANDOM_UNIT = RANDOM_Q / np.linalg.norm(RANDOM_Q, axis=1, keepdims=True)


def seed_M(q):
    """M(q) of the seed, element by element."""
    q0, q1, q2, q3 = q
    return np.array([
        [q0**2 + q1**2 - q2**2 - q3**2, 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
        [2 * (q1 * q2 + q0 * q3), q0**2 - q1**2 + q2**2 - q3**2, 2 * (q2 * q3 - q0 * q1)],
        [2 * (q3 * q1 - q0 * q2), 2 * (q3 * q2 + q0 * q1), q0**2 - q1**2 - q2**2 + q3**2],
    ])


def seed_Q(q):
    q0, q1, q2, q3 = q
    return np.array([[q0, -q1, -q2, -q3], [q1, q0, -q3, q2], [q2, q3, q0, -q1], [q3, -q2, q1, q0]])


def seed_Qbar(q):
    q0, q1, q2, q3 = q
    return np.array([[q0, -q1, -q2, -q3], [q1, q0, q3, -q2], [q2, -q3, q0, q1], [q3, q2, -q1, q0]])


def hamilton(a, b):
    """Independent product: (a0·b0 − a·b, a0·b + b0·a + a × b)."""
    a0, av = a[0], np.asarray(a[1:])
    b0, bv = b[0], np.asarray(b[1:])
    return np.concatenate([[a0 * b0 - av @ bv], a0 * bv + b0 * av + np.cross(av, bv)])


def same_up_to_sign(a, b, tol=1e-12):
    return min(np.max(np.abs(a - b)), np.max(np.abs(a + b))) <= tol


# -------------------------------------------------------------- the algebra
@pytest.mark.parametrize("a, b, want", [
    (I, J, K), (J, K, I), (K, I, J),          # ij = k, jk = i, ki = j
    (J, I, -K), (K, J, -I), (I, K, -J),       # ji = −k, kj = −i, ik = −j
    (I, I, -ONE), (J, J, -ONE), (K, K, -ONE),  # i² = j² = k² = −1
    (ONE, I, I), (J, ONE, J),
])
def test_hamilton_rules(a, b, want):
    np.testing.assert_array_equal(quat_multiply(a, b), want)
    np.testing.assert_array_equal(quat_left_matrix(a) @ b, want)   # a·b = Q(a)·b
    np.testing.assert_array_equal(quat_right_matrix(b) @ a, want)  # a·b = Q̄(b)·a


def test_i_squared_is_minus_one_not_minus_i():
    """Seed erratum: it prints i² = j² = k² = −i; the algebra has −1."""
    for u in (I, J, K):
        sq = quat_multiply(u, u)
        np.testing.assert_array_equal(sq, -ONE)
        assert not np.array_equal(sq, -I)
    np.testing.assert_array_equal(quat_multiply(quat_multiply(I, J), K), -ONE)  # ijk = −1


def test_Q_and_Qbar_are_the_seeds_matrices():
    for q in RANDOM_Q[:10]:
        np.testing.assert_array_equal(quat_left_matrix(q), seed_Q(q))
        np.testing.assert_array_equal(quat_right_matrix(q), seed_Qbar(q))
        # "the first row and column are equal and the remaining sub-matrices transposed":
        # of rotcli's matrices, and of the seed's as written out here.
        for Q, Qb in [(quat_left_matrix(q), quat_right_matrix(q)), (seed_Q(q), seed_Qbar(q))]:
            np.testing.assert_array_equal(Q[0], Qb[0])
            np.testing.assert_array_equal(Q[:, 0], Qb[:, 0])
            np.testing.assert_array_equal(Q[1:, 1:], Qb[1:, 1:].T)
            assert not np.array_equal(Q, Qb)  # not the same matrix (q has a vector part)
    stacked = quat_left_matrix(RANDOM_Q)
    assert stacked.shape == (50, 4, 4)
    np.testing.assert_array_equal(stacked[7], seed_Q(RANDOM_Q[7]))


def test_products_match_seed_matrices_and_independent_product():
    for q, r in zip(RANDOM_Q[:25], RANDOM_Q[25:]):
        want = hamilton(q, r)
        np.testing.assert_allclose(quat_multiply(q, r), want, rtol=0, atol=1e-14)
        np.testing.assert_allclose(seed_Q(q) @ r, want, rtol=0, atol=1e-14)   # q·r = Q(q)·r
        np.testing.assert_allclose(quat_left_matrix(q) @ r, want, rtol=0, atol=1e-14)
        np.testing.assert_allclose(seed_Qbar(q) @ r, hamilton(r, q), rtol=0, atol=1e-14)  # r·q
        np.testing.assert_allclose(quat_right_matrix(q) @ r, hamilton(r, q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(qmult(q, r), want, rtol=0, atol=1e-14)  # transforms3d
    # Broadcast over leading axes.
    np.testing.assert_allclose(quat_multiply(RANDOM_Q[:25], RANDOM_Q[25:]),
                               [hamilton(q, r) for q, r in zip(RANDOM_Q[:25], RANDOM_Q[25:])],
                               rtol=0, atol=1e-14)


def test_Q_matrices_are_orthogonal_for_unit_q():
    for q in RANDOM_UNIT[:10]:
        for mat in (quat_left_matrix(q), quat_right_matrix(q)):
            np.testing.assert_allclose(mat.T @ mat, np.eye(4), rtol=0, atol=1e-15)


# ------------------------------------------------------------------ M(q)
def test_M_is_the_seeds_matrix_element_by_element():
    for q in RANDOM_UNIT:
        np.testing.assert_allclose(quat_to_matrix(q), seed_M(q), rtol=0, atol=1e-15)
        np.testing.assert_allclose(quat2mat(q), seed_M(q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(SciRot.from_quat(q, scalar_first=True).as_matrix(), seed_M(q),
                                   rtol=0, atol=1e-14)
    np.testing.assert_allclose(quat_to_matrix(RANDOM_UNIT), [seed_M(q) for q in RANDOM_UNIT],
                               rtol=0, atol=1e-15)


def test_Qbar_transpose_Q_is_diag_1_M():
    """Seed: q·[0, A]·q⁻¹ = Q̄(q)ᵀ·Q(q)·[0, A] = diag(1, M(q))·[0, A]."""
    for q in RANDOM_UNIT:
        prod = quat_right_matrix(q).T @ quat_left_matrix(q)
        want = np.zeros((4, 4))
        want[0, 0] = 1.0
        want[1:, 1:] = seed_M(q)
        np.testing.assert_allclose(prod, want, rtol=0, atol=1e-14)
        a = RNG.normal(size=3)
        z = np.concatenate([[0.0], a])
        b = quat_multiply(quat_multiply(q, z), quat_inverse(q))
        assert abs(b[0]) <= 1e-14
        np.testing.assert_allclose(b[1:], seed_M(q) @ a, rtol=0, atol=1e-13)


def test_M_of_product_is_product_of_M():
    for q, r in zip(RANDOM_UNIT[:25], RANDOM_UNIT[25:]):
        np.testing.assert_allclose(quat_to_matrix(quat_multiply(q, r)),
                                   quat_to_matrix(q) @ quat_to_matrix(r), rtol=0, atol=1e-14)


def test_M_of_minus_q_is_M_of_q_and_rotation_is_right_handed():
    for q in RANDOM_UNIT[:10]:
        np.testing.assert_array_equal(quat_to_matrix(-q), quat_to_matrix(q))
    c = math.cos(math.pi / 4)
    # 90° about z: x → y, counter-clockwise seen from +z, equal to R_Κ(90°).
    np.testing.assert_allclose(quat_to_matrix([c, 0, 0, c]) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(quat_to_matrix([c, 0, 0, c]),
                               opk_to_matrix(np.radians([0, 0, 90])), rtol=0, atol=1e-15)


def test_inverse_and_conjugate():
    for q in RANDOM_Q[:10]:
        np.testing.assert_array_equal(quat_conjugate(q), q * [1, -1, -1, -1])
        np.testing.assert_allclose(quat_multiply(q, quat_inverse(q)), ONE, rtol=0, atol=1e-14)
        np.testing.assert_allclose(quat_multiply(quat_inverse(q), q), ONE, rtol=0, atol=1e-14)
    for q in RANDOM_UNIT[:10]:
        # For a unit q the inverse is the conjugate (seed), and M(q⁻¹) = M(q)ᵀ.
        np.testing.assert_allclose(quat_inverse(q), quat_conjugate(q), rtol=0, atol=1e-15)
        np.testing.assert_allclose(quat_to_matrix(quat_conjugate(q)), quat_to_matrix(q).T,
                                   rtol=0, atol=1e-15)


def test_rotation_composition_is_quaternion_product():
    for q, r in zip(RANDOM_UNIT[:10], RANDOM_UNIT[10:20]):
        rq, rr = Rotation.from_quat(q), Rotation.from_quat(r)
        assert same_up_to_sign((rq * rr).as_quat(), hamilton(q, r))
        assert same_up_to_sign(rq.inv().as_quat(), quat_conjugate(q))
        # scipy composes the same way.
        sci = SciRot.from_quat(q, scalar_first=True) * SciRot.from_quat(r, scalar_first=True)
        assert same_up_to_sign((rq * rr).as_quat(), sci.as_quat(scalar_first=True))


# -------------------------------------------------------------- matrix → q
def test_matrix_to_quat_matches_scipy_and_transforms3d():
    sci = SciRot.random(100, random_state=3)
    ours = matrix_to_quat(sci.as_matrix())
    theirs = sci.as_quat(scalar_first=True)
    for a, b in zip(ours, theirs):
        assert same_up_to_sign(a, b)
    assert np.all(ours[:, 0] >= 0)


@pytest.mark.parametrize("m, want", [
    (np.eye(3), [1, 0, 0, 0]),
    (np.diag([1.0, -1, -1]), [0, 1, 0, 0]),
    (np.diag([-1.0, 1, -1]), [0, 0, 1, 0]),
    (np.diag([-1.0, -1, 1]), [0, 0, 0, 1]),
])
def test_matrix_to_quat_exact_cases(m, want):
    np.testing.assert_array_equal(matrix_to_quat(m), want)


# ------------------------------------------------------------ canonical sign
def test_canonical_sign_rule():
    np.testing.assert_array_equal(canonical_quat([-0.5, 0.5, -0.5, 0.5]), [0.5, -0.5, 0.5, -0.5])
    np.testing.assert_array_equal(canonical_quat([0.0, 0.0, -1.0, 0.0]), [0.0, 0.0, 1.0, 0.0])
    np.testing.assert_array_equal(canonical_quat([0.0, -0.6, 0.8, 0.0]), [0.0, 0.6, -0.8, 0.0])
    np.testing.assert_array_equal(canonical_quat([0.0, 0.0, 0.0, -1.0]), [0.0, 0.0, 0.0, 1.0])
    out = canonical_quat([-1.0, 0.0, -0.0, 0.0])
    np.testing.assert_array_equal(out, [1.0, 0.0, 0.0, 0.0])
    assert not np.any(np.signbit(out))  # no −0.0 written
    batch = canonical_quat(RANDOM_UNIT)
    assert np.all(batch[:, 0] >= 0)
    for a, b in zip(batch, RANDOM_UNIT):
        assert same_up_to_sign(a, b, tol=0)
        np.testing.assert_allclose(quat_to_matrix(a), quat_to_matrix(b), atol=1e-15)


def test_half_turn_quaternions_from_rotation_are_canonical():
    for axis in [(1, 0, 0), (0, -1, 0), (0, 0, -1), (-1, 1, 0)]:
        m = SciRot.from_rotvec(np.pi * np.asarray(axis, float) / np.linalg.norm(axis)).as_matrix()
        q = Rotation.from_matrix(m).as_quat()
        assert q[0] >= 0
        if q[0] == 0:
            assert q[np.flatnonzero(q)[0]] > 0


# Exact half turns (integer matrices) and the axis of each: q0 is exactly 0 here, so the
# sign rule's second clause (first non-zero of q1..q3 positive) is what decides.
EXACT_HALF_TURNS = [
    (np.diag([1, -1, -1]), (1, 0, 0)),
    (np.diag([-1, 1, -1]), (0, 1, 0)),
    (np.diag([-1, -1, 1]), (0, 0, 1)),
    ([[0, 1, 0], [1, 0, 0], [0, 0, -1]], (1, 1, 0)),
    ([[0, -1, 0], [-1, 0, 0], [0, 0, -1]], (1, -1, 0)),
    ([[-1, 0, 0], [0, 0, 1], [0, 1, 0]], (0, 1, 1)),
    ([[-1, 0, 0], [0, 0, -1], [0, -1, 0]], (0, 1, -1)),
    ([[0, 0, 1], [0, -1, 0], [1, 0, 0]], (1, 0, 1)),
    ([[0, 0, -1], [0, -1, 0], [-1, 0, 0]], (1, 0, -1)),
    # Shepperd's method picks the larger q2 (q3) positive, so q1 (q2) comes out negative
    # before the sign rule: only the first-non-zero clause makes these canonical.
    ([[-0.6, -0.8, 0], [-0.8, 0.6, 0], [0, 0, -1]], (1, -2, 0)),
    ([[-1, 0, 0], [0, -0.6, -0.8], [0, -0.8, 0.6]], (0, 1, -2)),
    ([[-0.6, 0, -0.8], [0, -1, 0], [-0.8, 0, 0.6]], (1, 0, -2)),
]


@pytest.mark.parametrize("m, axis", EXACT_HALF_TURNS)
def test_exact_half_turn_quaternions_are_canonical(m, axis):
    m = np.array(m, dtype=float)
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    want = np.concatenate([[0.0], axis])   # the axis as written has its first non-zero > 0
    for q in (Rotation.from_matrix(m).as_quat(), matrix_to_quat(m)):
        assert q[0] == 0
        assert q[np.flatnonzero(q)[0]] > 0
        np.testing.assert_allclose(q, want, rtol=0, atol=1e-15)
        assert same_up_to_sign(q, SciRot.from_matrix(m).as_quat(scalar_first=True), tol=1e-15)
        np.testing.assert_allclose(quat_to_matrix(q), m, rtol=0, atol=1e-15)


# ------------------------------------------------------------- unit checks
@pytest.mark.parametrize("delta", [0.0, 1e-13, -1e-9, 5e-7, -9e-7])
def test_nearly_unit_accepted_and_renormalised(delta):
    q = RANDOM_UNIT[0] * (1 + delta)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = check_unit_quat(q)
    assert abs(np.linalg.norm(out) - 1) <= 1e-15
    np.testing.assert_allclose(out, RANDOM_UNIT[0], rtol=0, atol=1e-15)
    renorm = [w for w in caught if issubclass(w.category, RenormalizedWarning)]
    if abs(delta) >= 1e-9:  # notably off: warned
        assert renorm
    if delta == 0.0:
        assert not renorm


@pytest.mark.parametrize("delta", [1e-5, -1e-5, 1.2e-6, 0.5])
def test_off_unit_is_an_error_suggesting_normalize(delta):
    q = RANDOM_UNIT[1] * (1 + delta)
    with pytest.raises(DataError, match="normalize=True"):
        check_unit_quat(q, source="--quat")
    with pytest.raises(DataError) as err:
        Rotation.from_quat(q, source="--quat")
    assert str(err.value).startswith("--quat: ")
    with pytest.warns(RenormalizedWarning):
        out = check_unit_quat(q, normalize=True)
    np.testing.assert_allclose(out, RANDOM_UNIT[1], rtol=0, atol=1e-15)


def test_tolerance_is_one_in_a_million():
    assert UNIT_TOLERANCE == 1e-6


@pytest.mark.parametrize("normalize", [False, True])
def test_zero_and_nonfinite_quaternions_are_always_errors(normalize):
    with pytest.raises(DataError, match="zero quaternion"):
        check_unit_quat([0.0, 0, 0, 0], normalize=normalize)
    with pytest.raises(DataError, match="non-finite"):
        check_unit_quat([math.nan, 0, 0, 0], normalize=normalize)
    with pytest.raises(DataError):
        check_unit_quat([math.inf, 0, 0, 0], normalize=normalize)
    with pytest.raises(DataError):
        Rotation.from_quat([[1.0, 0, 0, 0], [0.0, 0, 0, 0]], normalize=normalize)


def test_batch_check_reports_the_bad_one():
    qs = np.array([[1.0, 0, 0, 0], [0.5, 0.5, 0.5, 0.5], [0.9, 0, 0, 0]])
    with pytest.raises(DataError, match="0.9"):
        check_unit_quat(qs)


# ------------------------------------------------------------- scalar last
def test_scalar_last_order():
    np.testing.assert_array_equal(from_scalar_last([1.0, 2, 3, 4]), [4.0, 1, 2, 3])
    np.testing.assert_array_equal(to_scalar_last([4.0, 1, 2, 3]), [1.0, 2, 3, 4])
    np.testing.assert_array_equal(from_scalar_last(to_scalar_last(RANDOM_Q)), RANDOM_Q)
    # scipy's default order is scalar last (x, y, z, w).
    for q in RANDOM_UNIT[:10]:
        xyzw = to_scalar_last(q)
        np.testing.assert_allclose(SciRot.from_quat(xyzw).as_matrix(), seed_M(q), atol=1e-14)
        np.testing.assert_allclose(Rotation.from_quat(xyzw, scalar_last=True).as_matrix(),
                                   seed_M(q), atol=1e-15)


# ------------------------------------------------------------ seed errata
def seed_last_block(q0, q1, q2, q3, *, fixed=False):
    """The seed's last relations exactly as printed (fixed=True: + q2² in the ω line)."""
    cosphi_sinkappa = -2 * (q0 * q1 - q2 * q3)
    cosphi_coskappa = q3**2 + q0**2 - q1**2 - q2**2
    cosphi_sinomega = 2 * (q0 * q3 - q1 * q2)
    if fixed:
        cosphi_cosomega = q3**2 - q0**2 - q1**2 + q2**2
    else:
        cosphi_cosomega = q3**2 - q0**2 - q1**2 - q2**2  # as printed
    sinphi = 2 * (q0 * q2 + q1 * q3)
    return cosphi_sinkappa, cosphi_coskappa, cosphi_sinomega, cosphi_cosomega, sinphi


def _angles_from_block(block):
    sk, ck, so, co, sp = block
    return np.array([math.atan2(so, co), math.asin(max(-1.0, min(1.0, sp))), math.atan2(sk, ck)])


OPK_CASES = [(10.0, 20.0, 30.0), (-35.0, 12.0, 150.0), (80.0, -40.0, -100.0), (5.0, 60.0, -7.0)]


@pytest.mark.parametrize("opk_deg", OPK_CASES)
def test_seed_last_block_with_q0_scalar_is_not_rotclis_convention(opk_deg):
    """Reading the seed's last block with q0 as the scalar (as M(q) above it does)
    gives angles that disagree with matrix_to_opk: rotcli never uses it."""
    opk = np.radians(opk_deg)
    q = matrix_to_quat(opk_to_matrix(opk))  # rotcli: q0 is the scalar
    wrong = _angles_from_block(seed_last_block(*q, fixed=True))
    assert np.max(np.abs(wrong - matrix_to_opk(opk_to_matrix(opk)))) > 1e-2


@pytest.mark.parametrize("opk_deg", OPK_CASES)
def test_seed_last_block_is_scalar_last_with_a_sign_slip(opk_deg):
    """With (q0, q1, q2, q3) of the block = (x, y, z, w), q3 the scalar, every line
    but 'cos φ·cos ω' agrees with R = M(q); that line needs + q2², not − q2²."""
    opk = np.radians(opk_deg)
    m = opk_to_matrix(opk)
    xyzw = to_scalar_last(matrix_to_quat(m))
    omega, phi, kappa = opk
    exact = (math.cos(phi) * math.sin(kappa), math.cos(phi) * math.cos(kappa),
             math.cos(phi) * math.sin(omega), math.cos(phi) * math.cos(omega), math.sin(phi))
    printed = seed_last_block(*xyzw)
    fixed = seed_last_block(*xyzw, fixed=True)
    for k in (0, 1, 2, 4):
        assert abs(printed[k] - exact[k]) <= 1e-14
    assert abs(printed[3] - exact[3]) > 1e-3           # the printed slip
    assert abs(fixed[3] - exact[3]) <= 1e-14            # corrected: + q2²
    assert abs(printed[3] - fixed[3] + 2 * xyzw[2] ** 2) <= 1e-14
    np.testing.assert_allclose(_angles_from_block(fixed), matrix_to_opk(m), rtol=0, atol=1e-12)
    np.testing.assert_allclose(_angles_from_block(fixed), opk, rtol=0, atol=1e-12)
