"""Every rotation form through every other, on a shared grid of orientations.

Oracles are independent of rotcli: scipy's ``Rotation`` (``from_euler('XYZ')``
is R_Ω·R_Φ·R_Κ), transforms3d, and explicit products of the seed's R_Ω, R_Φ,
R_Κ.  Angles are compared as rotations (matrices) wherever they are not
unique (gimbal lock, q versus −q, the axis of a half turn).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation as SciRot
from transforms3d.axangles import axangle2mat
from transforms3d.euler import euler2mat
from transforms3d.quaternions import quat2mat

import rotcli
from rotcli import GimbalLockWarning, Rotation, Similarity
from rotcli.math import (
    axis_angle_to_matrix,
    from_scalar_last,
    matrix_to_axis_angle,
    matrix_to_opk,
    matrix_to_quat,
    opk_to_matrix,
    quat_multiply,
    quat_to_matrix,
    to_scalar_last,
)

TOL = 1e-12


# --------------------------------------------------------------- the grid
def _seed_product(omega, phi, kappa):
    """R_Ω·R_Φ·R_Κ from the seed's three matrices (angles in radians)."""
    co, so = math.cos(omega), math.sin(omega)
    cp, sp = math.cos(phi), math.sin(phi)
    ck, sk = math.cos(kappa), math.sin(kappa)
    r_omega = np.array([[1, 0, 0], [0, co, -so], [0, so, co]])
    r_phi = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    r_kappa = np.array([[ck, -sk, 0], [sk, ck, 0], [0, 0, 1]])
    return r_omega @ r_phi @ r_kappa


EXACT_HALF_TURNS = [
    ("diag(1,-1,-1)", np.diag([1, -1, -1])),
    ("diag(-1,1,-1)", np.diag([-1, 1, -1])),
    ("diag(-1,-1,1)", np.diag([-1, -1, 1])),
    ("about (1,1,0)", [[0, 1, 0], [1, 0, 0], [0, 0, -1]]),
    ("about (1,-1,0)", [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]),
    ("about (0,1,1)", [[-1, 0, 0], [0, 0, 1], [0, 1, 0]]),
    ("about (0,1,-1)", [[-1, 0, 0], [0, 0, -1], [0, -1, 0]]),
    ("about (1,0,1)", [[0, 0, 1], [0, -1, 0], [1, 0, 0]]),
    ("about (1,0,-1)", [[0, 0, -1], [0, -1, 0], [-1, 0, 0]]),
    # 2·n·nᵀ − I for n ∝ (1,−2,0) etc.: q0 is still exactly 0 (trace −1, symmetric)
    ("about (1,-2,0)", [[-0.6, -0.8, 0], [-0.8, 0.6, 0], [0, 0, -1]]),
    ("about (0,1,-2)", [[-1, 0, 0], [0, -0.6, -0.8], [0, -0.8, 0.6]]),
    ("about (1,0,-2)", [[-0.6, 0, -0.8], [0, -1, 0], [-0.8, 0, 0.6]]),
]


def _grid():
    """(label, matrix from an independent oracle, opk in degrees or None)."""
    cases = []

    def opk(label, angles):
        m = SciRot.from_euler("XYZ", angles, degrees=True).as_matrix()
        cases.append((label, m, tuple(float(a) for a in angles)))

    def axang(label, axis, degrees):
        axis = np.asarray(axis, float)
        m = axangle2mat(axis, math.radians(degrees))  # transforms3d: normalises the axis
        cases.append((label, m, None))

    opk("identity", [0, 0, 0])
    for om, ka in [(0, 0), (10, 20), (-30, 45), (170, -120), (180, 180)]:
        opk(f"phi+90 om{om} ka{ka}", [om, 90, ka])
        opk(f"phi-90 om{om} ka{ka}", [om, -90, ka])
    for om, ka in [(10, 20), (-170, 179), (0, 0)]:
        opk(f"phi+89.5 om{om} ka{ka}", [om, 89.5, ka])
        opk(f"phi-89.5 om{om} ka{ka}", [om, -89.5, ka])
    opk("opk 180 0 0", [180, 0, 0])
    opk("opk 0 0 180", [0, 0, 180])
    opk("opk -180 0 -180", [-180, 0, -180])
    opk("opk 10 20 30", [10, 20, 30])
    opk("small opk", [1e-8, -1e-8, 1e-8])
    for name, axis in [("x", (1, 0, 0)), ("y", (0, 1, 0)), ("z", (0, 0, 1)),
                       ("-y", (0, -1, 0)),
                       ("(1,1,0)", (1, 1, 0)), ("(1,1,1)", (1, 1, 1)),
                       ("(-1,-1,0)", (-1, -1, 0)), ("(1,-2,3)", (1, -2, 3)),
                       ("(0,-1,-1)", (0, -1, -1))]:
            axang(f"half turn {name}", axis, 180.0)
    for name, axis in [("x", (1, 0, 0)), ("(1,1,1)", (1, 1, 1)), ("(1,-2,3)", (1, -2, 3))]:
        axang(f"small 1e-8 deg {name}", axis, 1e-8)
        axang(f"near half 180-1e-6 {name}", axis, 180.0 - 1e-6)
    axang("90 about (1,1,0)", (1, 1, 0), 90.0)
    # Exact half turns (integer matrices): q0 comes out exactly 0, so the canonical sign is
    # decided by the first non-zero of q1..q3 (a half turn from angles gives q0 ≈ 6e-17).
    for label, m in EXACT_HALF_TURNS:
        cases.append((f"exact half turn {label}", np.array(m, dtype=float), None))
    rng = np.random.default_rng(20240517)
    for k in range(12):
        angles = rng.uniform([-180, -90, -180], [180, 90, 180])
        opk(f"random opk {k}", angles)
    for k, m in enumerate(SciRot.random(12, random_state=7).as_matrix()):
        cases.append((f"random scipy {k}", m, None))
    return cases


GRID = _grid()
GRID_IDS = [c[0] for c in GRID]
OPK_GRID = [c for c in GRID if c[2] is not None]


def _quiet(func, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GimbalLockWarning)
        return func(*args, **kwargs)


def assert_same_rotation(a, b, tol=TOL):
    a, b = np.asarray(a), np.asarray(b)
    assert np.max(np.abs(a - b)) <= tol, f"max diff {np.max(np.abs(a - b)):.3g}\n{a}\n{b}"


# ------------------------------------------------- the oracles agree first
@pytest.mark.parametrize("label, m, angles", OPK_GRID, ids=[c[0] for c in OPK_GRID])
def test_opk_matrix_matches_scipy_seed_product_and_transforms3d(label, m, angles):
    rad = np.radians(angles)
    assert_same_rotation(m, _seed_product(*rad))
    assert_same_rotation(euler2mat(*rad, "rxyz"), m)
    assert_same_rotation(opk_to_matrix(rad), m)
    assert_same_rotation(Rotation.from_opk(angles).as_matrix(), m)


# ---------------------------------------------------- every form to every other
def _to_form(rot: Rotation, form: str):
    if form == "opk":
        return _quiet(rot.as_opk)
    if form == "opk-rad":
        return _quiet(rot.as_opk, "rad")
    if form == "opk-gon":
        return _quiet(rot.as_opk, "gon")
    if form == "quat":
        return rot.as_quat()
    if form == "quat-last":
        return rot.as_quat(scalar_last=True)
    if form == "axis-angle":
        return rot.as_axis_angle()
    if form == "matrix":
        return rot.as_matrix()
    raise AssertionError(form)


def _from_form(value, form: str) -> Rotation:
    if form == "opk":
        return Rotation.from_opk(value)
    if form == "opk-rad":
        return Rotation.from_opk(value, "rad")
    if form == "opk-gon":
        return Rotation.from_opk(value, "gon")
    if form == "quat":
        return Rotation.from_quat(value)
    if form == "quat-last":
        return Rotation.from_quat(value, scalar_last=True)
    if form == "axis-angle":
        return Rotation.from_axis_angle(*value)
    if form == "matrix":
        return Rotation.from_matrix(value)
    raise AssertionError(form)


FORMS = ["opk", "opk-rad", "opk-gon", "quat", "quat-last", "axis-angle", "matrix"]


@pytest.mark.parametrize("label, m, angles", GRID, ids=GRID_IDS)
def test_every_form_through_every_other(label, m, angles):
    start = Rotation.from_matrix(m)
    for first in FORMS:
        r1 = _from_form(_to_form(start, first), first)
        assert_same_rotation(r1.as_matrix(), m)
        for second in FORMS:
            r2 = _from_form(_to_form(r1, second), second)
            assert_same_rotation(r2.as_matrix(), m)


@pytest.mark.parametrize("label, m, angles", GRID, ids=GRID_IDS)
def test_low_level_round_trips(label, m, angles):
    assert_same_rotation(opk_to_matrix(_quiet(matrix_to_opk, m)), m)
    assert_same_rotation(quat_to_matrix(matrix_to_quat(m)), m)
    assert_same_rotation(quat_to_matrix(from_scalar_last(to_scalar_last(matrix_to_quat(m)))), m)
    axis, angle = matrix_to_axis_angle(m)
    assert_same_rotation(axis_angle_to_matrix(axis, angle), m)


@pytest.mark.parametrize("label, m, angles", GRID, ids=GRID_IDS)
def test_quat_matches_scipy_up_to_sign_and_is_canonical(label, m, angles):
    ours = Rotation.from_matrix(m).as_quat()
    theirs = SciRot.from_matrix(m).as_quat(scalar_first=True)
    assert min(np.max(np.abs(ours - theirs)), np.max(np.abs(ours + theirs))) <= TOL
    assert abs(np.linalg.norm(ours) - 1) <= 1e-15
    assert ours[0] >= 0
    if label.startswith("exact half turn"):
        assert ours[0] == 0, "an exact half turn must give q0 = 0 exactly"
    if ours[0] == 0:
        assert ours[np.flatnonzero(ours)[0]] > 0
    # transforms3d's quat2mat of our q is our matrix.
    assert_same_rotation(quat2mat(ours), m)
    # scalar-last is scipy's own order.
    last = Rotation.from_matrix(m).as_quat(scalar_last=True)
    np.testing.assert_array_equal(last, [ours[1], ours[2], ours[3], ours[0]])
    sl = SciRot.from_matrix(m).as_quat()
    assert min(np.max(np.abs(last - sl)), np.max(np.abs(last + sl))) <= TOL


@pytest.mark.parametrize("label, m, angles", GRID, ids=GRID_IDS)
def test_axis_angle_matches_scipy_rotvec(label, m, angles):
    axis, angle = Rotation.from_matrix(m).as_axis_angle("rad")
    rotvec = SciRot.from_matrix(m).as_rotvec()
    theta = np.linalg.norm(rotvec)
    assert 0.0 <= angle <= math.pi
    assert abs(np.linalg.norm(axis) - 1) <= 1e-15
    assert abs(angle - theta) <= TOL
    if theta > math.pi - 1e-6:
        # A half turn: a and −a are the same rotation.
        assert min(np.max(np.abs(axis * angle - rotvec)), np.max(np.abs(axis * angle + rotvec))) <= 1e-9
    else:
        assert np.max(np.abs(axis * angle - rotvec)) <= TOL
    if theta == 0:
        np.testing.assert_array_equal(axis, [0.0, 0.0, 1.0])
    assert_same_rotation(axangle2mat(axis, angle), m)


@pytest.mark.parametrize("label, m, angles", OPK_GRID, ids=[c[0] for c in OPK_GRID])
def test_opk_back_from_matrix(label, m, angles):
    """Outside gimbal lock the original angles come back (wrapped to the ranges)."""
    opk, locked = Rotation.from_matrix(m).as_opk(warn=False, return_locked=True)
    assert -180 < opk[0] <= 180 and -90 <= opk[1] <= 90 and -180 < opk[2] <= 180
    if abs(angles[1]) == 90:
        assert locked and opk[0] == 0.0
        return
    assert not locked
    want = [(a + 180) % 360 - 180 if a != 180 else 180.0 for a in angles]
    want = [180.0 if w == -180 else w for w in want]
    np.testing.assert_allclose(opk, want, rtol=0, atol=1e-9)


# ------------------------------------------------------ near-half-turn accuracy
@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, 1, 1),
                                  (-3, 1, 2), (1, -1e-3, 0)])
@pytest.mark.parametrize("eps", [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3])
def test_shepperd_near_half_turn_matches_scipy(axis, eps):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    m = SciRot.from_rotvec(axis * (math.pi - eps)).as_matrix()
    ours = matrix_to_quat(m)
    theirs = SciRot.from_matrix(m).as_quat(scalar_first=True)
    assert min(np.max(np.abs(ours - theirs)), np.max(np.abs(ours + theirs))) <= TOL
    assert_same_rotation(quat_to_matrix(ours), m)
    # The exact quaternion: (sin(eps/2), sin(π/2 − eps/2)·axis).
    exact = np.concatenate([[math.sin(eps / 2)], math.cos(eps / 2) * axis])
    assert min(np.max(np.abs(ours - exact)), np.max(np.abs(ours + exact))) <= TOL


def test_half_turn_axis_is_canonical():
    """θ = 180° about a and about −a are the same rotation: one axis is written."""
    for axis in [(1, 1, 0), (-1, -1, 0), (0, -1, 0), (0, -1, -1), (-1, 2, 3), (1, -2, -3)]:
        a, theta = Rotation.from_axis_angle(axis, 180.0).as_axis_angle()
        assert theta == 180.0
        lead = a[np.flatnonzero(a)[0]]
        assert lead > 0, (axis, a)
        np.testing.assert_allclose(np.abs(a), np.abs(axis) / np.linalg.norm(axis), atol=1e-15)


# ------------------------------------------------------------ vectorised
def test_vectorised_forms_match_scipy():
    sci = SciRot.random(200, random_state=11)
    m = sci.as_matrix()
    rot = Rotation.from_matrix(m)
    assert len(rot) == 200 and not rot.single
    q = rot.as_quat()
    sq = sci.as_quat(scalar_first=True)
    sign = np.where(np.sum(q * sq, axis=1) < 0, -1.0, 1.0)[:, None]
    assert np.max(np.abs(q - sign * sq)) <= TOL
    assert np.all(q[:, 0] >= 0)
    opk = rot.as_opk()
    assert opk.shape == (200, 3)
    assert_same_rotation(SciRot.from_euler("XYZ", opk, degrees=True).as_matrix(), m)
    axis, angle = rot.as_axis_angle("rad")
    assert_same_rotation(SciRot.from_rotvec(axis * angle[:, None]).as_matrix(), m)
    assert_same_rotation(Rotation.from_axis_angle(axis, angle, "rad").as_matrix(), m)
    assert_same_rotation(Rotation.from_quat(q).as_matrix(), m)
    assert_same_rotation(Rotation.from_opk(opk).as_matrix(), m)


def test_single_and_stack_shapes():
    r = Rotation.from_opk([1.0, 2.0, 3.0])
    assert r.single and r.as_matrix().shape == (3, 3) and r.as_quat().shape == (4,)
    axis, angle = r.as_axis_angle()
    assert axis.shape == (3,) and np.ndim(angle) == 0
    with pytest.raises(TypeError):
        len(r)
    rs = Rotation.from_opk([[1.0, 2.0, 3.0]])
    assert not rs.single and rs.as_matrix().shape == (1, 3, 3) and len(rs) == 1
    with pytest.raises(ValueError):
        Rotation.from_opk([1.0, 2.0])


# ------------------------------------------------ composition and application
def test_apply_forward_inverse_and_composition_against_scipy():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(50, 3)) * 100
    a_s, b_s = SciRot.random(random_state=1), SciRot.random(random_state=2)
    a, b = Rotation.from_matrix(a_s.as_matrix()), Rotation.from_matrix(b_s.as_matrix())
    np.testing.assert_allclose(a.apply(pts), a_s.apply(pts), rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.apply(pts, inverse=True), a_s.apply(pts, inverse=True),
                               rtol=0, atol=1e-12)
    ab = a * b
    np.testing.assert_allclose(ab.apply(pts), a.apply(b.apply(pts)), rtol=0, atol=1e-12)
    assert_same_rotation(ab.as_matrix(), (a_s * b_s).as_matrix())
    # The quaternion of the product is the Hamilton product q_a·q_b.
    qab = quat_multiply(a.as_quat(), b.as_quat())
    assert min(np.max(np.abs(ab.as_quat() - qab)), np.max(np.abs(ab.as_quat() + qab))) <= TOL
    assert_same_rotation(a.inv().as_matrix(), a_s.inv().as_matrix())
    assert_same_rotation((a * a.inv()).as_matrix(), np.eye(3))
    # X = R·x (seed §3.2) and x = Rᵀ·X.
    np.testing.assert_allclose(a.apply(pts), pts @ a.as_matrix().T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.apply(a.apply(pts), inverse=True), pts, rtol=0, atol=1e-11)


def test_many_rotations_pair_with_many_points():
    sci = SciRot.random(20, random_state=5)
    pts = np.random.default_rng(5).normal(size=(20, 3))
    rot = Rotation.from_matrix(sci.as_matrix())
    np.testing.assert_allclose(rot.apply(pts), sci.apply(pts), rtol=0, atol=1e-12)
    with pytest.raises(ValueError):
        rot.apply(pts[:3])


def test_similarity_forward_and_inverse_formulas():
    rot = Rotation.from_opk([12.0, -7.0, 140.0])
    t, s = np.array([500000.0, 4250000.0, 120.0]), 1.0003
    sim = Similarity(rot, t, s)
    pts = np.random.default_rng(9).normal(size=(10, 3)) * 1000
    m = SciRot.from_euler("XYZ", [12.0, -7.0, 140.0], degrees=True).as_matrix()
    forward = t + s * pts @ m.T
    np.testing.assert_allclose(sim.apply(pts), forward, rtol=1e-15, atol=1e-8)
    np.testing.assert_allclose(sim.apply(forward, inverse=True), (forward - t) @ m / s,
                               rtol=0, atol=1e-8)
    np.testing.assert_allclose(sim.apply(sim.apply(pts), inverse=True), pts, rtol=0, atol=1e-8)
    with pytest.raises(rotcli.DataError):
        Similarity(rot, t, 0.0)
    with pytest.raises(rotcli.DataError):
        Similarity(rot, t, -1.0)


def test_plane_rotation_is_kappa_and_2d_points():
    r = Rotation.from_angle(30.0)
    assert r.planar
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    assert_same_rotation(r.as_plane_matrix(), [[c, -s], [s, c]])
    assert_same_rotation(r.as_matrix(), Rotation.from_opk([0, 0, 30]).as_matrix())
    np.testing.assert_allclose(r.apply([[1.0, 0.0]]), [[c, s]], rtol=0, atol=1e-15)
    assert abs(r.as_angle() - 30.0) <= 1e-12
    assert Rotation.from_angle(-180.0).as_angle() == 180.0
    with pytest.raises(rotcli.DataError):
        Rotation.from_opk([1.0, 0.0, 0.0]).as_plane_matrix()


# ------------------------------------------------------------ hypothesis
finite_angle = st.floats(-720.0, 720.0, allow_nan=False, allow_infinity=False)
component = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(st.tuples(finite_angle, st.floats(-90.0, 90.0), finite_angle))
def test_hypothesis_opk_round_trip(angles):
    m = SciRot.from_euler("XYZ", angles, degrees=True).as_matrix()
    rot = Rotation.from_opk(angles)
    assert_same_rotation(rot.as_matrix(), m)
    opk = _quiet(rot.as_opk)
    assert -180 < opk[0] <= 180 and -90 <= opk[1] <= 90 and -180 < opk[2] <= 180
    # Inside the documented lock band (cos Φ ≤ 1e-9) Ω := 0 costs up to ~cos Φ.
    assert_same_rotation(Rotation.from_opk(opk).as_matrix(), m, tol=3e-9)
    assert_same_rotation(Rotation.from_quat(rot.as_quat()).as_matrix(), m)
    assert_same_rotation(Rotation.from_axis_angle(*rot.as_axis_angle()).as_matrix(), m)


@settings(max_examples=60, deadline=None)
@given(st.tuples(component, component, component, component).filter(
    lambda q: 1e-3 < math.sqrt(sum(c * c for c in q))))
def test_hypothesis_quat_round_trip(q):
    q = np.asarray(q) / np.linalg.norm(q)
    m = SciRot.from_quat(q, scalar_first=True).as_matrix()
    rot = Rotation.from_quat(q)
    assert_same_rotation(rot.as_matrix(), m)
    back = rot.as_quat()
    assert back[0] >= 0
    assert min(np.max(np.abs(back - q)), np.max(np.abs(back + q))) <= TOL
    assert_same_rotation(Rotation.from_opk(_quiet(rot.as_opk)).as_matrix(), m, tol=3e-9)
    axis, angle = rot.as_axis_angle()
    assert 0 <= angle <= 180
    assert_same_rotation(Rotation.from_axis_angle(axis, angle).as_matrix(), m)
    assert_same_rotation(Rotation.from_quat(to_scalar_last(q), scalar_last=True).as_matrix(), m)


def test_one_rotation_gives_each_point_the_same_bits_in_any_batch():
    # BLAS (x @ R.T) rounds one row and many rows differently (fused multiply-adds in some
    # kernels): a point's digits would then depend on the chunk it was read in.
    from rotcli.math.rotation import Rotation, Similarity

    rng = np.random.default_rng(12)
    pts = rng.uniform(0, 1e6, (997, 3)) + [500000, 4250000, 0]
    sim = Similarity(Rotation.from_opk([1.2, -0.7, 35.5]), translation=(-5e5, -4.25e6, 0))
    whole = sim.apply(pts)
    for step in (1, 7, 64):
        parts = np.concatenate([sim.apply(pts[i:i + step]) for i in range(0, len(pts), step)])
        assert np.array_equal(parts, whole)
    r = sim.rotation.as_matrix()
    expect = np.stack([(r[i, 0] * pts[:, 0] + r[i, 1] * pts[:, 1]) + r[i, 2] * pts[:, 2]
                       for i in range(3)], axis=1)
    assert np.array_equal(sim.rotation.apply(pts), expect)
