"""Helmert transformations and PROJ strings against PROJ's own test cases and EPSG GN 7-2.

Oracles: PROJ's published test cases (test/gie/more_builtins.gie and GDA.gie of
OSGeo/PROJ, with their stated tolerances), EPSG Guidance Note 7-2's worked
examples (published to the centimetre / millimetre), pyproj's
``Transformer.from_pipeline`` for random parameters and for the PROJ strings
rotcli writes, and PROJ's ``cct`` where it is installed.
"""

from __future__ import annotations

import doctest
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rotcli.io.projstring as projstring_module
import rotcli.math.affine as affine_module
import rotcli.math.helmert as helmert_module
from rotcli.errors import DataError
from rotcli.io.projstring import parse_proj, to_proj
from rotcli.math.affine import Affine
from rotcli.math.helmert import Helmert, HelmertRates, helmert_matrix
from rotcli.math.rotation import Rotation, Similarity
from rotcli.math.units import to_radians

pyproj = pytest.importorskip("pyproj")


def proj_transform(text, points, epochs=None, inverse=False):
    """PROJ's answer, through pyproj (the oracle)."""
    from pyproj.enums import TransformDirection

    t = pyproj.Transformer.from_pipeline(text)
    p = np.atleast_2d(np.asarray(points, dtype=float))
    direction = TransformDirection.INVERSE if inverse else TransformDirection.FORWARD
    if epochs is None:
        out = t.transform(p[:, 0], p[:, 1], p[:, 2], direction=direction)
    else:
        tt = np.broadcast_to(np.asarray(epochs, dtype=float), (len(p),))
        out = t.transform(p[:, 0], p[:, 1], p[:, 2], tt, direction=direction)[:3]
    return np.column_stack(out)


# ------------------------------------------------- PROJ's gie test cases
# (operation, input, expected, tolerance in metres, epoch)
GIE = [
    # Jivall, ITRF2008/IGS08 -> ETRS89, linearised coordinate frame; 1 um
    ("+proj=helmert +convention=coordinate_frame +x=0.67678 +y=0.65495 +z=-0.52827 "
     "+rx=-0.022742 +ry=0.012667 +rz=0.022704 +s=-0.01070",
     [3565285.0, 855949.0, 5201383.0], [3565285.41342351, 855948.67986759, 5201382.72939791],
     1e-6, None),
    # ED50 -> ETRS89 (KMStrans2), exact coordinate frame; 1 um
    ("+proj=helmert +exact +convention=coordinate_frame +x=-081.0703 +rx=-0.48488 "
     "+y=-089.3603 +ry=-0.02436 +z=-115.7526 +rz=-0.41321 +s=-0.540645",
     [3494994.3012, 1056601.9725, 5212382.1666], [3494909.84026368, 1056506.78938633,
                                                  5212265.66699761], 1e-6, None),
    # ITRF2000 -> ITRF93 @ 2017.0, 15 parameters, position vector; 0.03 mm
    ("+proj=helmert +convention=position_vector +x=0.0127 +dx=-0.0029 +rx=-0.00039 "
     "+drx=-0.00011 +y=0.0065 +dy=-0.0002 +ry=0.00080 +dry=-0.00019 +z=-0.0209 +dz=-0.0006 "
     "+rz=-0.00114 +drz=0.00007 +s=0.00195 +ds=0.00001 +t_epoch=1988.0",
     [3370658.378, 711877.314, 5349787.086], [3370658.18890, 711877.42370, 5349787.12430],
     0.03e-3, 2017.0),
    # the same at 2018.0 (PROJ's 4-D API test); 0.1 mm
    ("+proj=helmert +convention=position_vector +x=0.01270 +dx=-0.0029 +rx=-0.00039 "
     "+drx=-0.00011 +y=0.00650 +dy=-0.0002 +ry=0.00080 +dry=-0.00019 +z=-0.0209 +dz=-0.0006 "
     "+rz=-0.00114 +drz=0.00007 +s=0.00195 +ds=0.00001 +t_epoch=1988.0",
     [3370658.378, 711877.314, 5349787.086], [3370658.18087, 711877.42750, 5349787.12648],
     0.1e-3, 2018.0),
    # PROJ issue 2333: rates without rotations; 0.1 mm
    ("+proj=helmert +x=-0.0019 +y=-0.0017 +z=-0.0105 +s=0.00134 +dx=0.0001 +dy=0.0001 "
     "+dz=-0.0018 +ds=0.00008 +t_epoch=2000.0 +convention=position_vector",
     [3513638.1938, 778956.4525, 5248216.4690], [3513638.1999, 778956.4533, 5248216.4535],
     0.1e-3, 2008.75),
    # Molodensky-Badekas, IOGP GN 7-2, La Canoa -> REGVEN (EPSG 1771); 1 cm
    ("+proj=molobadekas +convention=coordinate_frame +x=-270.933 +y=115.599 +z=-360.226 "
     "+rx=-5.266 +ry=-1.238 +rz=2.381 +s=-5.109 +px=2464351.59 +py=-5783466.61 +pz=974809.81",
     [2550408.96, -5749912.26, 1054891.11], [2550138.45, -5749799.87, 1054530.82], 1e-2, None),
    # GDA94 -> GDA2020 (GDA.gie), linearised coordinate frame; 75 um
    ("+proj=helmert +convention=coordinate_frame +x=0.06155 +rx=-0.0394924 +y=-0.01087 "
     "+ry=-0.0327221 +z=-0.04019 +rz=-0.0328979 +s=-0.009994",
     [-4052051.7643, 4212836.2017, -2545106.0245], [-4052052.7379, 4212835.9897,
                                                    -2545104.5898], 75e-6, None),
    # ITRF2014@2018 -> GDA2020 (GDA.gie), exact, rotation rates only; 40 um
    ("+proj=helmert +exact +convention=coordinate_frame +x=0 +rx=0 +dx=0 +drx=0.00150379 "
     "+y=0 +ry=0 +dy=0 +dry=0.00118346 +z=0 +rz=0 +dz=0 +drz=0.00120716 +s=0 +ds=0 "
     "+t_epoch=2020.0",
     [-4052052.6588, 4212835.9938, -2545104.6946], [-4052052.7373, 4212835.9835,
                                                    -2545104.5867], 40e-6, 2018.0),
]


@pytest.mark.parametrize("text, point, expected, tol, epoch", GIE)
def test_proj_gie_cases(text, point, expected, tol, epoch):
    step = parse_proj(text)
    got = step.operation.apply(np.array([point]), epoch=epoch)[0]
    assert np.max(np.abs(got - expected)) <= tol
    # and the same as PROJ itself, far inside the tolerance
    ref = proj_transform(text, [point], epochs=epoch)[0]
    assert np.max(np.abs(got - ref)) <= 1e-8
    # PROJ's inverse (transpose) takes it back like PROJ's does
    back = step.operation.apply(got[None], epoch=epoch, inverse=True)[0]
    ref_back = proj_transform(text, [ref], epochs=epoch, inverse=True)[0]
    assert np.max(np.abs(back - ref_back)) <= 1e-8


def test_proj_gie_2d_helmert_nad27():
    """SEWRPC NAD27 (ft) -> NAD83 (m), PROJ's 2-D Helmert (+theta); 1 mm."""
    text = "+proj=helmert +x=-9597.3572 +y=.6112 +s=0.304794780637 +theta=-1.244048"
    sim = parse_proj(text).operation
    assert sim.rotation.planar
    got = sim.apply(np.array([[2546506.957, 542256.609]]))[0]
    assert np.max(np.abs(got - [766563.675, 165282.277])) <= 1e-3
    ref = proj_transform(text, [[2546506.957, 542256.609, 0.0]])[0]
    assert np.max(np.abs(got - ref[:2])) <= 1e-8
    assert np.max(np.abs(sim.apply(got[None], inverse=True)[0]
                         - [2546506.957, 542256.609])) <= 1e-8


# --------------------------------------------------- EPSG GN 7-2 examples

WGS72 = [3657660.66, 255768.55, 5201382.11]
WGS84 = [3657660.78, 255778.43, 5201387.75]   # published to the centimetre


@pytest.mark.parametrize("convention, rz", [("position-vector", 0.554),
                                            ("coordinate-frame", -0.554)])
@pytest.mark.parametrize("small_angle", [True, False])
def test_epsg_wgs72_to_wgs84(convention, rz, small_angle):
    h = Helmert([0, 0, 4.5], to_radians([0, 0, rz], "arcsec"), 0.219, convention,
                small_angle=small_angle)
    got = h.apply(WGS72)
    assert np.max(np.abs(got - WGS84)) <= 0.01
    # PROJ's inverse is the transpose: exact for the exact matrix, off by about
    # r²·|x| (here 2.7e-6² · 6.4e6 m ≈ 5e-5 m) for the small-angle one
    assert np.max(np.abs(h.apply(got, inverse=True) - WGS72)) <= (1e-4 if small_angle else 1e-6)


def test_epsg_time_dependent_coordinate_frame_itrf2008_to_gda94():
    """GN 7-2 (method 1056): ITRF2008 -> GDA94 at 2013.90, t0 = 1994.00; mm."""
    mas = lambda v: to_radians(np.asarray(v) / 1000.0, "arcsec")  # noqa: E731
    h = Helmert(np.array([-84.68, -19.42, 32.01]) / 1000, mas([-0.4254, 2.2578, 2.4015]),
                0.00971, "coordinate-frame", small_angle=True,
                rates=HelmertRates(np.array([1.42, 1.34, 0.90]) / 1000,
                                   mas([1.5461, 1.1820, 1.1551]), 0.000109),
                reference_epoch=1994.0)
    got = h.apply([[-3789470.710, 4841770.404, -1690893.952]], epoch=2013.90)[0]
    assert np.max(np.abs(got - [-3789470.004, 4841770.686, -1690895.108])) <= 1e-3
    # the same parameters as a PROJ string, through pyproj
    text = to_proj(h)
    ref = proj_transform(text, [[-3789470.710, 4841770.404, -1690893.952]], epochs=2013.90)
    assert np.max(np.abs(got - ref[0])) <= 1e-8


# ---------------------------------------- random parameters against PROJ

RNG = np.random.default_rng(12)
POINTS = RNG.normal(size=(20, 3)) * 3e6 + [3.6e6, 0.8e6, 5.2e6]


@pytest.mark.parametrize("convention", ["position-vector", "coordinate-frame"])
@pytest.mark.parametrize("small_angle", [True, False])
@pytest.mark.parametrize("kind", ["plain", "pivot", "rates"])
def test_random_helmert_equals_proj(convention, small_angle, kind):
    rng = np.random.default_rng(hash((convention, small_angle, kind)) % 2**32)
    t = rng.normal(size=3) * 100
    r = to_radians(rng.normal(size=3) * 5, "arcsec")
    s = float(rng.normal() * 10)
    extra = {}
    epochs = None
    if kind == "pivot":
        extra["pivot"] = rng.normal(size=3) * 1e6
    if kind == "rates":
        extra["rates"] = HelmertRates(rng.normal(size=3) * 0.01,
                                      to_radians(rng.normal(size=3) * 0.01, "arcsec"),
                                      float(rng.normal() * 0.01))
        extra["reference_epoch"] = 2010.0
        epochs = rng.uniform(1990, 2030, size=len(POINTS))   # one epoch per point
    h = Helmert(t, r, s, convention, small_angle=small_angle, **extra)
    text = to_proj(h)
    assert ("+exact" in text) is not small_angle
    got = h.apply(POINTS, epoch=epochs)
    ref = proj_transform(text, POINTS, epochs=epochs)
    assert np.max(np.abs(got - ref)) <= 1e-7
    back = h.apply(got, epoch=epochs, inverse=True)
    ref_back = proj_transform(text, ref, epochs=epochs, inverse=True)
    assert np.max(np.abs(back - ref_back)) <= 1e-7
    assert parse_proj(text).operation.apply(POINTS, epoch=epochs) == pytest.approx(got, abs=1e-9)


def test_conventions_are_transposes_and_sign_flips():
    r = to_radians([1.5, -2.0, 3.25], "arcsec")
    for small in (True, False):
        pv = helmert_matrix(r, "position-vector", small_angle=small)
        cf = helmert_matrix(r, "coordinate-frame", small_angle=small)
        assert np.array_equal(pv.T, cf)
    lin = helmert_matrix(r, "coordinate-frame", small_angle=True)
    assert np.array_equal(lin, helmert_matrix(-r, "position-vector", small_angle=True))
    # exact position vector is rotcli's R_ΩΦΚ
    assert np.array_equal(helmert_matrix(r, "position-vector"),
                          Rotation.from_opk(r, "rad").as_matrix())


def test_missing_epoch_is_an_error():
    h = Helmert([0, 0, 0], [0, 0, 0], 0.0, "position-vector",
                rates=HelmertRates([0.001, 0, 0], [0, 0, 0], 0.0), reference_epoch=2000.0)
    with pytest.raises(DataError, match="needs the epoch"):
        h.apply(POINTS)
    epochs = np.full(len(POINTS), 2001.0)
    epochs[3] = np.nan
    with pytest.raises(DataError, match="point 4"):
        h.apply(POINTS, epoch=epochs)
    with pytest.raises(DataError, match="reference epoch"):
        Helmert([0, 0, 0], [0, 0, 0], 0.0, "position-vector",
                rates=HelmertRates([0.001, 0, 0], [0, 0, 0], 0.0))


# ---------------------------------------------------------- PROJ strings

@pytest.mark.parametrize("text, message", [
    ("+proj=helmert +x=abc", "cannot parse 'abc'"),
    ("+proj=helmert +x=nan", "finite"),
    ("+proj=helmert +rx=1", "needs \\+convention"),
    ("+proj=helmert +rx=1 +convention=foo", "expected position_vector"),
    ("+proj=helmert +x=1 +x=2", "twice"),
    ("+proj=helmert +foo=1", "unknown"),
    ("+proj=helmert +transpose", "no longer valid"),
    ("+proj=helmert +towgs84=1,2,3,4,5,6,7", "towgs84"),
    ("+proj=helmert +exact=1", "flag"),
    ("+proj=helmert +x", "needs a number"),
    ("+proj=helmert +dx=1", "t_epoch"),
    ("+proj=molobadekas +x=1", "convention"),
    ("+proj=utm +zone=33", "expected \\+proj=helmert"),
    ("+proj=pipeline +step +proj=helmert +x=1 +step +proj=helmert +y=1", "2 steps"),
    ("+proj=affine +s11=0 +s22=0 +s33=0", "singular"),
    ("+proj=affine +tscale=2", "time"),
    ("+proj=helmert +theta=1 +z=3", "2-D helmert"),
    ("", "empty"),
])
def test_strict_parser_errors(text, message):
    with pytest.raises(DataError, match=message):
        parse_proj(text)


def test_parser_accepts_proj_spellings():
    a = parse_proj("proj=helmert  x = 1   rz=2 convention=position_vector exact").operation
    b = parse_proj("+proj=pipeline +step +proj=helmert +x=1 +rz=2 +convention=position_vector "
                   "+exact")
    assert not b.inverse and np.array_equal(a.apply(POINTS), b.operation.apply(POINTS))
    assert parse_proj("+proj=pipeline +step +inv +proj=helmert +x=1").inverse


def test_affine_equals_proj():
    text = ("+proj=affine +xoff=10 +yoff=-20 +zoff=5 +s11=1.1 +s12=0.2 +s13=0 +s21=-0.1 "
            "+s22=0.9 +s23=0.3 +s31=0 +s32=0.05 +s33=1")
    a = parse_proj(text).operation
    assert isinstance(a, Affine) and a.as_similarity_parts() is None
    assert np.max(np.abs(a.apply(POINTS) - proj_transform(text, POINTS))) <= 1e-7
    assert np.max(np.abs(a.apply(POINTS, inverse=True)
                         - proj_transform(text, POINTS, inverse=True))) <= 1e-7
    again = parse_proj(to_proj(a)).operation
    assert np.array_equal(again.matrix, a.matrix) and np.array_equal(again.offset, a.offset)


angles = st.floats(-180, 180, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(opk=st.tuples(angles, st.floats(-90, 90), angles),
       t=st.tuples(*[st.floats(-1e6, 1e6)] * 3), scale=st.floats(0.5, 2.0))
def test_similarity_round_trip_through_pyproj(opk, t, scale):
    """rotcli -> PROJ string -> pyproj from_pipeline gives rotcli's numbers."""
    sim = Similarity(Rotation.from_opk(opk), t, scale)
    text = to_proj(sim)
    ref = proj_transform(text, POINTS)
    assert np.max(np.abs(sim.apply(POINTS) - ref)) <= 1e-6 * scale
    back = parse_proj(text).operation
    assert np.max(np.abs(back.apply(POINTS) - sim.apply(POINTS))) <= 1e-6


def test_scale_and_angles_are_written_shortest():
    sim = Similarity(Rotation.from_opk([0.554, 0, 0], "arcsec"), [0, 0, 0], 1.000208)
    text = to_proj(sim)
    assert "+s=208 " in text and "+rx=0.554 " in text


@pytest.mark.parametrize("alpha", [12.5, -100.0, 179.0])
def test_plane_similarity_round_trip(alpha):
    sim = Similarity(Rotation.from_angle(alpha), [100.0, -50.0, 0.0], 1.25)
    text = to_proj(sim)
    assert "+theta=" in text
    pts = POINTS[:, :2] / 1e3
    ref = proj_transform(text, np.column_stack([pts, np.zeros(len(pts))]))[:, :2]
    assert np.max(np.abs(sim.apply(pts) - ref)) <= 1e-9


def test_molobadekas_with_rates_cannot_be_written():
    h = Helmert([0, 0, 0], [0, 0, 1e-6], 0.0, "position-vector", pivot=[1, 2, 3],
                rates=HelmertRates([0, 0, 0], [0, 0, 1e-9], 0.0), reference_epoch=2000)
    with pytest.raises(DataError, match="molobadekas"):
        to_proj(h)
    assert to_proj(h, epoch=2010.0).startswith("+proj=molobadekas")


@pytest.mark.skipif(shutil.which("cct") is None, reason="PROJ's cct is not installed")
@pytest.mark.parametrize("text, point, expected, tol, epoch", GIE[:6])
def test_cct_applied_to_written_string_gives_rotcli_numbers(text, point, expected, tol, epoch):
    op = parse_proj(text).operation
    written = to_proj(op)
    t = 0.0 if epoch is None else epoch
    out = subprocess.run(["cct", "-d", "10", *written.split()], input=f"{point[0]} {point[1]} "
                         f"{point[2]} {t}\n", capture_output=True, text=True, check=True).stdout
    got = np.array([float(v) for v in out.split()[:3]])
    assert np.max(np.abs(got - op.apply(np.array([point]), epoch=epoch)[0])) <= 1e-7


@pytest.mark.parametrize("module", [helmert_module, projstring_module, affine_module])
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
