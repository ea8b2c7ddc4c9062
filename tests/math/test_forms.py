"""The form registry (rotcli.math.forms), Euler sequences and rotation vectors.

Oracles: scipy's Rotation (from_euler / as_euler for all 24 conventions,
from_rotvec / as_rotvec, from_matrix), and matrices written out from their
definitions.  Parametrised over the registry, so a new form is tested by adding it.
"""

import itertools
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot

from rotcli import GimbalLockWarning, Rotation
from rotcli.math import euler, forms

RNG = np.random.default_rng(20261221)
RANDOM = SciRot.random(200, random_state=7)
SEQS = euler.SEQUENCES
REGISTRY = [n for n, f in forms.FORMS.items() if not f.planar] + [
    f"euler:{s}" for s in SEQS] + [f"euler:{p}" for p in euler.PRESETS]


def wrapped(a, b):
    """Largest difference of angles (radians) modulo 2π."""
    return float(np.max(np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))))


@pytest.mark.parametrize("name", REGISTRY)
def test_every_form_round_trips_through_matrices(name):
    form = forms.get_form(name)
    m = RANDOM.as_matrix()
    values, locked = form.encode(m)
    assert values.shape == (len(m), form.width) and not locked.any()
    assert len(form.names()) == form.width
    back = form.decode(values)
    assert not back.invalid.any()
    np.testing.assert_allclose(back.matrices, m, rtol=0, atol=1e-13)


@pytest.mark.parametrize("name", REGISTRY)
def test_every_form_refuses_non_finite_rows_without_numpy_warnings(name):
    form = forms.get_form(name)
    good = form.encode(np.eye(3)[None])[0][0]
    rows = np.array([good] * 3)
    rows[1, 0], rows[2, -1] = np.nan, np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        decoded = form.decode(rows)
    assert decoded.invalid.tolist() == [False, True, True]
    assert "finite" in decoded.problem(1).text()
    np.testing.assert_array_equal(decoded.matrices[1:], np.stack([np.eye(3)] * 2))


@pytest.mark.parametrize("name", [n for n, f in forms.FORMS.items() if not f.planar])
def test_the_header_tells_the_form(name):
    form = forms.get_form(name)
    for scalar_last in (False, True):
        names = ["id", "X", "Y", *form.names(scalar_last)[::-1], "note"]
        found, where = forms.form_of_columns([n.upper() for n in names], scalar_last=scalar_last)
        assert found is form
        assert [names[i] for i in where] == list(form.names(scalar_last))


# ------------------------------------------------------------------ Euler angles
ANGLES = [-180.0, -135.0, -90.0, -30.0, 0.0, 45.0, 90.0, 150.0, 180.0]


def grid(seq):
    proper = seq[0].lower() == seq[2].lower()
    middle = [0.0, 10.0, 90.0, 135.0, 180.0] if proper else [-90.0, -60.0, 0.0, 30.0, 90.0]
    return np.array(list(itertools.product(ANGLES, middle, ANGLES)))


@pytest.mark.parametrize("seq", SEQS)
def test_euler_matrices_match_scipy(seq):
    g = grid(seq)
    ours = euler.euler_to_matrix(seq, np.radians(g))
    np.testing.assert_allclose(ours, SciRot.from_euler(seq, g, degrees=True).as_matrix(),
                               rtol=0, atol=1e-15)
    # quarter turns are exact: every entry of a quarter-turn grid is -1, 0 or 1
    q = np.array(list(itertools.product([-180.0, -90.0, 0.0, 90.0, 180.0], repeat=3)))
    assert set(np.unique(euler.euler_to_matrix(seq, np.radians(q)))) <= {-1.0, 0.0, 1.0}


@pytest.mark.parametrize("seq", SEQS)
def test_euler_angles_match_scipy_with_locks_and_half_turns(seq):
    g = grid(seq)
    m = SciRot.from_euler(seq, g, degrees=True).as_matrix()
    ours, locked = euler.matrix_to_euler(seq, m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # scipy's gimbal-lock warning
        theirs = SciRot.from_matrix(m).as_euler(seq)
    assert wrapped(ours, theirs) <= 1e-12
    proper = seq[0].lower() == seq[2].lower()
    middle = np.degrees(ours[:, 1])
    expect_lock = np.isin(g[:, 1], [0.0, 180.0] if proper else [-90.0, 90.0])
    np.testing.assert_array_equal(locked, expect_lock)
    assert np.all(ours[locked, 2] == 0.0)                  # the third angle, as scipy
    # ranges: first and third in (-180, 180], middle [-90, 90] or [0, 180]
    assert np.all(ours[:, [0, 2]] > -math.pi) and np.all(ours[:, [0, 2]] <= math.pi)
    assert np.all((middle >= 0) & (middle <= 180)) if proper else np.all(np.abs(middle) <= 90)
    np.testing.assert_allclose(euler.euler_to_matrix(seq, ours), m, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seq", SEQS)
def test_euler_random_rotations_match_scipy(seq):
    ours, locked = euler.matrix_to_euler(seq, RANDOM.as_matrix())
    assert not locked.any()
    assert wrapped(ours, RANDOM.as_euler(seq)) <= 1e-12


def test_opk_is_xyz_and_keeps_its_own_lock_rule():
    m = euler.euler_to_matrix("XYZ", np.radians([[10.0, 90.0, 5.0]]))
    np.testing.assert_array_equal(m, forms.get_form("opk").decode([[10.0, 90.0, 5.0]]).matrices)
    with pytest.warns(GimbalLockWarning):
        opk = Rotation.from_matrix(m[0]).as_opk()
    with pytest.warns(GimbalLockWarning):
        xyz = Rotation.from_matrix(m[0]).as_euler("XYZ")
    np.testing.assert_allclose(opk, [0.0, 90.0, 15.0], atol=1e-12)    # SPEC §1: Ω = 0
    np.testing.assert_allclose(xyz, [15.0, 90.0, 0.0], atol=1e-12)    # scipy: third = 0


def test_lock_warns_when_written_not_when_read():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = Rotation.from_euler("ZXZ", [10.0, 0.0, 20.0])
    with pytest.warns(GimbalLockWarning, match="third"):
        np.testing.assert_allclose(r.as_euler("ZXZ"), [30.0, 0.0, 0.0], atol=1e-12)


def rx(a):
    return SciRot.from_rotvec([math.radians(a), 0, 0]).as_matrix()


def ry(a):
    return SciRot.from_rotvec([0, math.radians(a), 0]).as_matrix()


def rz(a):
    return SciRot.from_rotvec([0, 0, math.radians(a)]).as_matrix()


def test_presets_are_the_matrices_they_document():
    r, p, y = 10.0, -20.0, 30.0
    np.testing.assert_allclose(Rotation.from_euler("ros-rpy", [r, p, y]).as_matrix(),
                               rz(y) @ ry(p) @ rx(r), rtol=0, atol=1e-15)
    np.testing.assert_allclose(Rotation.from_euler("aerospace", [y, p, r]).as_matrix(),
                               rz(y) @ ry(p) @ rx(r), rtol=0, atol=1e-15)
    assert forms.get_form("euler:ros-rpy").names() == ("roll", "pitch", "yaw")


def test_unknown_sequences_are_refused():
    for bad in ("XXY", "XyZ", "XY", "ABC", "xyzx"):
        with pytest.raises(ValueError, match="Euler sequence"):
            forms.get_form(f"euler:{bad}")


# ------------------------------------------------------------- rotation vectors
def test_rotvec_matches_scipy_and_is_the_shortest():
    np.testing.assert_allclose(Rotation.from_rotvec(RANDOM.as_rotvec()).as_matrix(),
                               RANDOM.as_matrix(), rtol=0, atol=1e-15)
    ours = Rotation.from_matrix(RANDOM.as_matrix()).as_rotvec()
    np.testing.assert_allclose(ours, RANDOM.as_rotvec(), rtol=0, atol=1e-13)
    long = np.array([[0.0, 0.0, 1.5 * math.pi], [3.0 * math.pi, 0, 0]])
    out = Rotation.from_rotvec(long).as_rotvec()
    np.testing.assert_allclose(out, [[0, 0, -0.5 * math.pi], [math.pi, 0, 0]], atol=1e-12)
    assert np.all(np.linalg.norm(out, axis=1) <= math.pi + 1e-15)


@pytest.mark.parametrize("tiny", [1e-9, 1e-14, 3e-300])
def test_rotvec_is_accurate_for_tiny_rotations(tiny):
    v = np.array([tiny, -2 * tiny, 0.5 * tiny])
    out = Rotation.from_rotvec(v).as_rotvec()
    np.testing.assert_allclose(out, v, rtol=1e-12, atol=0)


def test_rotvec_units_default_to_radians_and_follow_units():
    assert forms.get_form("rotvec").default_units.value == "rad"
    r = Rotation.from_rotvec([0.0, 0.0, 90.0], units="deg")
    np.testing.assert_allclose(r.as_rotvec(), [0, 0, math.pi / 2], atol=1e-15)
    np.testing.assert_allclose(r.as_rotvec(degrees=True), [0, 0, 90.0], atol=1e-12)


# --------------------------------------------------------------------- Python API
def test_indexing_len_and_concatenate_like_scipy():
    r = Rotation.from_euler("ZYX", RANDOM.as_euler("ZYX")[:5], degrees=False)
    assert len(r) == 5 and r[1].single and len(r[1:3]) == 2
    np.testing.assert_allclose(r[3].as_matrix(), RANDOM[3].as_matrix(), atol=1e-15)
    both = Rotation.concatenate([r, r[0]])
    assert len(both) == 6
    np.testing.assert_allclose(both[5].as_matrix(), r[0].as_matrix(), atol=0)
    with pytest.raises(TypeError):
        len(r[0])


def test_library_errors_are_neutral():
    with pytest.raises(ValueError, match=r"normalize=True") as err:
        Rotation.from_quat([1.0, 0, 0, 0.1])
    assert "--" not in str(err.value)


def test_attitudes_need_no_pyproj():
    # ypr <-> gimbal, the Euler module and the CLI conversion between them load no pyproj
    code = ("import sys, io\n"
            "from rotcli.math import euler, forms\n"
            "euler.gimbal_to_ypr([[1.0, -1.0, 0.5]]); forms.get_form('euler:ZYX')\n"
            "from rotcli.cli.main import main\n"
            "sys.stdin = io.TextIOWrapper(io.BytesIO(b'yaw,pitch,roll\\n10,-90,5\\n'))\n"
            "main(['convert', '--from', 'gimbal', '--to', 'ypr'])\n"
            "print('pyproj' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    header, row, imported = out.stdout.strip().splitlines()
    assert header == "yaw,pitch,roll" and imported == "False"
    np.testing.assert_allclose([float(v) for v in row.split(",")], [15.0, 0.0, 0.0], atol=1e-12)
