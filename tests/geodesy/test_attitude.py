"""rotcli.geodesy.attitude: Pix4D yaw/pitch/roll and DJI gimbal angles <-> ΩΦΚ.

Real-world published case: none found with complete data (yaw/pitch/roll, the
position with its CRS, *and* the omega/phi/kappa a commercial package computed
from them).  The closest, an Agisoft forum post (EPSG:2178, lat 52.113742,
lon 21.397086, yaw 65.318, pitch -0.825, roll -0.875; agisoft.com/forum,
user 192621 "ypr2mat and mat2opk") gives the inputs but not Metashape's output,
so it cannot be a 1e-5° check.  The sign conventions are pinned instead by
Pix4D's own worded examples (support article 202558969) and by an independent
finite-difference construction of the grid frame from the projection.
"""

import math
import warnings

import numpy as np
import pyproj
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation as SciRot

from rotcli.errors import DataError, RotcliWarning
from rotcli.geodesy.crs import projected_crs
from rotcli.geodesy.attitude import (
    C_BB,
    camera_gimbal_from_opk,
    camera_opk_from_gimbal,
    camera_opk_from_ypr,
    camera_ypr_from_opk,
    canonical_ypr,
    gimbal_to_ypr,
    matrix_to_ypr,
    meridian_convergence,
    opk_to_ypr,
    positions_to_crs,
    world_from_navigation,
    ypr_matrix,
    ypr_to_gimbal,
    ypr_to_opk,
)
from rotcli.math.opk import opk_to_matrix

RNG = np.random.default_rng(42)
DEG = math.pi / 180
UTM33 = "EPSG:32633"


def _angle_close(a, b, atol):
    """Angles (radians) equal modulo 2π (the wrap is numpy's, not rotcli's)."""
    d = np.abs(np.angle(np.exp(1j * (np.asarray(a, float) - np.asarray(b, float)))))
    assert np.all(d <= atol), d.max()


# C_bB written out here, not taken from rotcli: camera B (x right, y image top, z out of the
# lens) to body b (x forward = image top, y right, z down): swap x and y, flip z.
C_BB_WRITTEN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _scipy_ypr_matrix(ypr):
    """C_nb = R_z(yaw)·R_y(pitch)·R_x(roll): scipy's intrinsic "ZYX"."""
    return SciRot.from_euler("ZYX", np.atleast_2d(ypr)).as_matrix()


def _pyproj_convergence_deg(lon, lat, crs=UTM33):
    return np.asarray(pyproj.Proj(crs).get_factors(lon, lat).meridian_convergence)


# --- sanity cases of the brief: UTM zone 33N --------------------------------------------


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, 90.0, -45.0, 179.0, 270.0])
def test_central_meridian_kappa_is_minus_yaw(yaw_deg):
    ypr = np.array([[yaw_deg * DEG, 0.0, 0.0]])
    opk, locked, invalid = camera_opk_from_ypr(ypr, [15.0], [47.0], UTM33, position_crs="EPSG:4326")
    assert not locked[0] and not invalid[0]
    _angle_close(opk[0, :2], [0.0, 0.0], 1e-12)
    _angle_close(opk[0, 2], -yaw_deg * DEG, 1e-12)


@pytest.mark.parametrize("lon", [12.0, 18.0])
@pytest.mark.parametrize("lat", [40.0, 47.0, 60.0])
@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, -120.0])
def test_off_meridian_kappa_shifts_by_convergence(lon, lat, yaw_deg):
    gamma_deg = float(_pyproj_convergence_deg(lon, lat))
    # Sign: east of the central meridian (15°E) in the north, grid north lies east of true
    # north (γ > 0); west of it, γ < 0.  Magnitude ≈ Δλ·sin φ (Gauss-Krüger first order).
    assert math.copysign(1.0, gamma_deg) == math.copysign(1.0, lon - 15.0)
    assert abs(gamma_deg - (lon - 15.0) * math.sin(math.radians(lat))) < 0.01
    ypr = np.array([[yaw_deg * DEG, 0.0, 0.0]])
    opk, _, _ = camera_opk_from_ypr(ypr, [lon], [lat], UTM33, position_crs="EPSG:4326")
    _angle_close(opk[0, :2], [0.0, 0.0], 1e-12)
    _angle_close(opk[0, 2], (gamma_deg - yaw_deg) * DEG, 1e-5 * DEG)


def test_convergence_matches_pyproj_in_crs_and_lonlat_positions():
    lon = RNG.uniform(9.0, 21.0, 30)
    lat = RNG.uniform(-60.0, 70.0, 30)
    ref = np.radians(_pyproj_convergence_deg(lon, lat))
    g1 = meridian_convergence(UTM33, lon, lat, position_crs="EPSG:4326")
    x, y, bad = positions_to_crs(lon, lat, "EPSG:4326", UTM33)
    assert not bad.any()
    g2 = meridian_convergence(UTM33, x, y)
    np.testing.assert_allclose(g1, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g2, ref, rtol=0, atol=1e-10)


def test_southern_hemisphere_sign():
    g = meridian_convergence("EPSG:32733", [18.0, 12.0], [-30.0, -30.0], position_crs="EPSG:4326")
    assert g[0] < 0 < g[1]


# --- the grid frame built independently, from the projection's derivatives ---------------


def _grid_frame_by_differences(lon, lat, crs=UTM33, d=1e-5):
    """C_En from finite differences: columns = true north, true east, down in grid axes."""
    t = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    xs, ys = t.transform(lon, lat - d)
    xn, yn = t.transform(lon, lat + d)
    xw, yw = t.transform(lon - d, lat)
    xe, ye = t.transform(lon + d, lat)
    north = np.array([xn - xs, yn - ys, 0.0])  # central differences
    east = np.array([xe - xw, ye - yw, 0.0])
    north /= np.linalg.norm(north)
    east /= np.linalg.norm(east)
    return np.column_stack([north, east, [0.0, 0.0, -1.0]])


@pytest.mark.parametrize(("lon", "lat"), [(12.0, 47.0), (18.0, 47.0), (15.0, 60.0), (20.5, -35.0)])
def test_world_matrix_matches_finite_difference_frame(lon, lat):
    ypr = np.column_stack([RNG.uniform(-np.pi, np.pi, 5), RNG.uniform(-1.2, 1.2, 5), RNG.uniform(-0.5, 0.5, 5)])
    c_en = _grid_frame_by_differences(lon, lat)
    gamma = meridian_convergence(UTM33, [lon], [lat], position_crs="EPSG:4326")
    np.testing.assert_allclose(world_from_navigation(gamma)[0], c_en, rtol=0, atol=1e-9)
    opk, _ = ypr_to_opk(ypr, gamma[0])
    expected = c_en @ _scipy_ypr_matrix(ypr) @ C_BB_WRITTEN
    np.testing.assert_allclose(opk_to_matrix(opk), expected, rtol=0, atol=1e-9)
    # and rotcli's own pieces are those
    np.testing.assert_allclose(ypr_matrix(ypr), _scipy_ypr_matrix(ypr), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(C_BB, C_BB_WRITTEN)


# --- Pix4D's worded examples (support article 202558969) ---------------------------------


def _camera_to_world(ypr_deg, gamma=0.0):
    opk, _ = ypr_to_opk(np.radians([ypr_deg]), gamma)
    return opk_to_matrix(opk)[0]


def test_pix4d_examples():
    up_img, look = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0])  # image top, view direction
    c = _camera_to_world([0, 0, 0])  # nadir, top of image to the north
    np.testing.assert_allclose(c @ look, [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(c @ up_img, [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(_camera_to_world([90, 0, 0]) @ up_img, [1, 0, 0], atol=1e-15)  # east
    np.testing.assert_allclose(_camera_to_world([270, 0, 0]) @ up_img, [-1, 0, 0], atol=1e-15)  # west
    np.testing.assert_allclose(_camera_to_world([0, 90, 0]) @ look, [0, 1, 0], atol=1e-15)  # forward, north
    # Positive roll (right wing down) turns a nadir camera's view to the left (west at yaw 0).
    v = _camera_to_world([0, 0, 10]) @ look
    assert v[0] < 0 and abs(v[1]) < 1e-15 and v[2] < 0


def test_c_bb_is_a_rotation():
    np.testing.assert_allclose(C_BB @ C_BB.T, np.eye(3))
    assert np.linalg.det(C_BB) == pytest.approx(1.0)


# --- round trips -------------------------------------------------------------------------

angle = st.floats(-math.pi, math.pi)
away_from_lock = st.floats(-1.48, 1.48)  # |pitch| < ~85°


@settings(max_examples=100, deadline=None)
@given(angle, away_from_lock, angle, st.floats(-0.1, 0.1))
def test_ypr_opk_ypr_round_trip(yaw, pitch, roll, gamma):
    ypr = np.array([[yaw, pitch, roll]])
    opk, locked = ypr_to_opk(ypr, gamma)
    back, locked2 = opk_to_ypr(opk, gamma)
    assert not locked2[0]
    _angle_close(back, ypr, 1e-9)
    np.testing.assert_allclose(ypr_matrix(back), ypr_matrix(ypr), atol=1e-12)


def test_ypr_opk_round_trip_vectorised_random():
    n = 500
    ypr = np.column_stack([RNG.uniform(-np.pi, np.pi, n), RNG.uniform(-1.5, 1.5, n), RNG.uniform(-np.pi, np.pi, n)])
    gamma = RNG.uniform(-0.1, 0.1, n)
    opk, _ = ypr_to_opk(ypr, gamma)
    back, locked = opk_to_ypr(opk, gamma)
    assert not locked.any()
    _angle_close(back, ypr, 1e-9)


# DJI's gimbal camera axes (x optical axis, y right, z down) -> photogrammetric B (x right,
# y up, z back); the DJI gimbal is Z-Y-X Euler angles of that camera in north-east-down.
C_GB_WRITTEN = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _dji_camera(g):
    """Camera B -> NED of DJI gimbal angles (radians), from DJI's definition with scipy."""
    return SciRot.from_euler("ZYX", np.atleast_2d(g)).as_matrix() @ C_GB_WRITTEN


@settings(max_examples=100, deadline=None)
@given(angle, st.floats(-math.pi / 2, math.pi / 2), angle)
def test_gimbal_ypr_gimbal_round_trip(yaw, gpitch, roll):
    g = np.array([[yaw, gpitch, roll]])
    ypr, ypr_locked = gimbal_to_ypr(g)
    # at the ypr lock (camera at the horizon) the lock threshold (cos 1e-9) is the accuracy
    np.testing.assert_allclose(_scipy_ypr_matrix(ypr) @ C_BB_WRITTEN, _dji_camera(g),
                               rtol=0, atol=3e-9 if ypr_locked[0] else 1e-12)
    back, locked = ypr_to_gimbal(ypr)
    assert -math.pi / 2 <= back[0, 1] <= math.pi / 2
    np.testing.assert_allclose(_dji_camera(back), _dji_camera(g), rtol=0,
                               atol=3e-9 if ypr_locked[0] else 1e-12)
    if abs(abs(gpitch) - math.pi / 2) > 1e-6 and abs(gpitch) > 1e-6:
        assert not locked[0]
        _angle_close(back, g, 1e-9)


def test_gimbal_definition_dji():
    # DJI: gimbal pitch -90 deg is straight down (= ypr pitch 0); at nadir the roll
    # turns the image about the vertical like the yaw; with roll 0, ypr pitch = gimbal + 90.
    g = np.radians([[45.0, -90.0, 0.0], [-163.2, -89.9, 0.0], [10.0, -60.0, 0.0],
                    [30.0, -90.0, 5.0]])
    ypr, _ = gimbal_to_ypr(g)
    np.testing.assert_allclose(np.degrees(ypr), [[45.0, 0.0, 0.0], [-163.2, 0.1, 0.0],
                                                 [10.0, 30.0, 0.0], [35.0, 0.0, 0.0]],
                               atol=1e-12)


def test_gimbal_looking_up_keeps_rotation():
    g = np.radians([[10.0, 20.0, 0.0]])  # 20 deg above the horizon
    ypr, _ = gimbal_to_ypr(g)
    np.testing.assert_allclose(np.degrees(ypr), [[-170.0, 70.0, 180.0]], atol=1e-12)
    np.testing.assert_allclose(ypr_matrix(ypr), ypr_matrix(g + [0.0, np.pi / 2, 0.0]), atol=1e-15)
    back, _ = ypr_to_gimbal(ypr)
    np.testing.assert_allclose(np.degrees(back), [[10.0, 20.0, 0.0]], atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10))
def test_canonical_ypr_same_rotation_in_range(yaw, pitch, roll):
    ypr = np.array([[yaw, pitch, roll]])
    c, _ = canonical_ypr(ypr)
    assert -math.pi < c[0, 0] <= math.pi and -math.pi < c[0, 2] <= math.pi
    assert -math.pi / 2 <= c[0, 1] <= math.pi / 2
    np.testing.assert_allclose(ypr_matrix(c), ypr_matrix(ypr), atol=1e-12)


def test_camera_gimbal_round_trip_with_positions():
    lon, lat = RNG.uniform(12, 18, 20), RNG.uniform(40, 60, 20)
    g = np.column_stack([RNG.uniform(-np.pi, np.pi, 20), RNG.uniform(-1.5, -0.3, 20),
                         RNG.uniform(-0.2, 0.2, 20)])
    opk, locked, invalid = camera_opk_from_gimbal(g, lon, lat, UTM33, position_crs="EPSG:4326")
    assert not locked.any() and not invalid.any()
    back, locked, invalid = camera_gimbal_from_opk(opk, lon, lat, UTM33, position_crs="EPSG:4326")
    _angle_close(back, g, 1e-9)
    ypr, _, _ = camera_ypr_from_opk(opk, lon, lat, UTM33, position_crs="EPSG:4326")
    _angle_close(ypr, gimbal_to_ypr(g)[0], 1e-9)


# --- gimbal lock, invalid data, errors ---------------------------------------------------


def test_ypr_gimbal_lock_at_pitch_90():
    ypr = np.array([[0.3, math.pi / 2, 0.2]])
    c_nb = ypr_matrix(ypr)
    out, locked = matrix_to_ypr(c_nb)
    assert locked[0]
    assert out[0, 2] == 0.0
    np.testing.assert_allclose(out[0, 0], 0.3 - 0.2, atol=1e-12)  # yaw holds yaw − roll
    np.testing.assert_allclose(ypr_matrix(out), c_nb, atol=1e-12)
    opk, _ = ypr_to_opk(ypr, 0.0)
    _, locked = opk_to_ypr(opk, 0.0)
    assert locked[0]
    _, locked = matrix_to_ypr(ypr_matrix([[0.3, math.radians(89.5), 0.2]]))
    assert not locked[0]


def test_opk_gimbal_lock_reported():
    # Camera frame with Φ = 90°: reachable from ypr; the mask comes back, no warning.
    opk = np.array([[0.0, math.pi / 2, 0.4]])
    ypr, _ = opk_to_ypr(opk, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, locked = ypr_to_opk(ypr, 0.0)
    assert locked[0]


def test_invalid_positions_give_nan_rows():
    ypr = np.zeros((3, 3))
    opk, locked, invalid = camera_opk_from_ypr(ypr, [15.0, np.nan, 15.0], [45.0, 45.0, 95.0], UTM33,
                                               position_crs="EPSG:4326")
    np.testing.assert_array_equal(invalid, [False, True, True])
    assert np.isnan(opk[1:]).all() and np.isfinite(opk[0]).all()
    assert not locked.any()


def test_nan_angles_give_nan_rows():
    opk, locked = ypr_to_opk(np.array([[np.nan, 0.0, 0.0], [0.0, 0.0, 0.0]]), 0.0)
    assert np.isnan(opk[0]).all() and np.isfinite(opk[1]).all() and not locked.any()


@pytest.mark.parametrize("crs", ["EPSG:4326", "EPSG:4978"])
def test_non_projected_crs_is_data_error(crs):
    with pytest.raises(DataError, match="^--crs: .*not a projected CRS"):
        meridian_convergence(crs, [15.0], [45.0])


def test_unknown_crs_is_data_error():
    with pytest.raises(DataError, match="^--crs: unknown CRS 'EPSG:1'"):
        camera_opk_from_ypr(np.zeros((1, 3)), [0.0], [0.0], "EPSG:1")
    with pytest.raises(DataError, match="^--position-crs: unknown CRS"):
        camera_opk_from_ypr(np.zeros((1, 3)), [0.0], [0.0], UTM33, position_crs="nope")


def test_compound_crs_uses_horizontal_part():
    assert projected_crs("EPSG:32633+5773").name == "WGS 84 / UTM zone 33N"
    g = meridian_convergence("EPSG:32633+5773", [18.0], [45.0], position_crs="EPSG:4326")
    np.testing.assert_allclose(np.degrees(g), _pyproj_convergence_deg(18.0, 45.0), atol=1e-12)


def test_non_conformal_crs_warns():
    with pytest.warns(RotcliWarning, match="not conformal"):
        meridian_convergence("EPSG:3035", [20.0], [60.0], position_crs="EPSG:4326")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        meridian_convergence(UTM33, [18.0], [45.0], position_crs="EPSG:4326")


def test_other_datum_positions():
    # Positions in ETRS89 lon/lat, world CRS ETRS89 / UTM 33N (EPSG:25833).
    g = meridian_convergence("EPSG:25833", [18.0], [50.0], position_crs="EPSG:4258")
    np.testing.assert_allclose(np.degrees(g), _pyproj_convergence_deg(18.0, 50.0, "EPSG:25833"), atol=1e-12)
