"""DJI gimbal angles (issue 9 item 1), against a construction from DJI's own definition.

DJI writes GimbalYaw/Pitch/RollDegree as Z-Y-X Euler angles of the camera in
north-east-down, with the camera's x axis along the optical axis, y to the right
and z down in the image.  The photogrammetric camera axes of ΩΦΚ are x right,
y up, z back.  The oracle below is built from those words with scipy alone
(``from_euler('ZYX')``), and pyproj's own meridian convergence.
"""

import itertools
import warnings

import numpy as np
import pyproj
import pytest
from scipy.spatial.transform import Rotation as SciRot

from cliutil import invoke  # noqa: E402  (tests/cli helpers)

LON, LAT, CRS = 18.55, 54.53, "EPSG:32634"
POS = ["--crs", CRS, "--position-columns", "lon,lat", "--position-crs", "EPSG:4326"]
#: gimbal camera axes (optical axis, right, down) → photogrammetric (right, up, back):
#: x_B = y_g, y_B = −z_g, z_B = −x_g; the columns are the B axes in g coordinates.
C_GB = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def dji_opk(yaw, pitch, roll, lon=LON, lat=LAT):
    """ΩΦΚ (deg) in the UTM grid of a DJI camera, from DJI's definition and pyproj."""
    gamma = pyproj.Proj(CRS).get_factors(lon, lat).meridian_convergence
    c_ng = SciRot.from_euler("ZYX", [yaw, pitch, roll], degrees=True).as_matrix()
    c_en = SciRot.from_euler("z", gamma, degrees=True).as_matrix() @ NED_TO_ENU
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # scipy's own gimbal-lock warning
        return SciRot.from_matrix(c_en @ c_ng @ C_GB).as_euler("XYZ", degrees=True)


def convert(rows, *args):
    text = "name,lon,lat,yaw,pitch,roll\n" + "".join(
        f"C{i},{lon!r},{lat!r},{y!r},{p!r},{r!r}\n" for i, (lon, lat, y, p, r) in enumerate(rows))
    result = invoke("convert", *args, input=text)
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.strip().splitlines()[1:]
    return np.array([[float(v) for v in line.split(",")[3:6]] for line in lines]), result.stderr


def same_rotation_opk(a, b, atol=1e-9):
    ra = SciRot.from_euler("XYZ", a, degrees=True).as_matrix()
    rb = SciRot.from_euler("XYZ", b, degrees=True).as_matrix()
    np.testing.assert_allclose(ra, rb, rtol=0, atol=atol)


ATTITUDES = [(y, p, 0.0) for y, p in itertools.product([-170.0, -30.0, 0.0, 45.0, 120.0],
                                                        [-90.0, -60.0, -30.0, -5.0])]
ROLLED = [(30.0, -90.0, 5.0), (30.0, -60.0, 5.0), (-75.0, -45.0, -12.0), (150.0, -10.0, 170.0),
          (10.0, 20.0, -30.0)]


def test_roll_zero_is_as_before_and_as_dji_defines_it():
    # every roll = 0 camera: the Pix4D route of rotcli before the fix (ypr pitch = gimbal
    # pitch + 90) and DJI's definition agree, so these results must not move
    rows = [(LON, LAT, *a) for a in ATTITUDES]
    opk, _ = convert(rows, "--from", "gimbal", "--to", "opk", *POS)
    for row, att in zip(opk, ATTITUDES):
        same_rotation_opk(row, dji_opk(*att))


def test_rolled_gimbal_matches_dji_definition():
    rows = [(LON, LAT, *a) for a in ROLLED]
    opk, _ = convert(rows, "--from", "gimbal", "--to", "opk", *POS)
    for row, att in zip(opk, ROLLED):
        same_rotation_opk(row, dji_opk(*att))


def test_nadir_roll_turns_kappa_only():
    # the example of issue 9: gimbal (30, -90, 5) is (35, -90, 0), a pure kappa change
    opk, _ = convert([(LON, LAT, 30.0, -90.0, 5.0), (LON, LAT, 35.0, -90.0, 0.0)],
                     "--from", "gimbal", "--to", "opk", *POS)
    np.testing.assert_allclose(opk[0], opk[1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(opk[0][:2], [0.0, 0.0], atol=1e-9)


def test_gimbal_written_ranges_and_nadir_lock():
    # opk -> gimbal: yaw, roll in (-180, 180], pitch in [-90, 90]; at nadir roll = 0 and warned
    rows = [(LON, LAT, *a) for a in ROLLED + [(30.0, -90.0, 0.0)]]
    opk, _ = convert(rows, "--from", "gimbal", "--to", "opk", *POS)
    text = "name,lon,lat,omega,phi,kappa\n" + "".join(
        f"C{i},{LON!r},{LAT!r},{o!r},{p!r},{k!r}\n" for i, (o, p, k) in enumerate(opk.tolist()))
    result = invoke("convert", "--from", "opk", "--to", "gimbal", *POS, input=text)
    assert result.exit_code == 0, result.stderr
    back = np.array([[float(v) for v in line.split(",")[3:6]]
                     for line in result.stdout.strip().splitlines()[1:]])
    assert np.all(back[:, 0] > -180) and np.all(back[:, 0] <= 180)
    assert np.all(back[:, 2] > -180) and np.all(back[:, 2] <= 180)
    assert np.all(np.abs(back[:, 1]) <= 90)
    for got, att in zip(back, ROLLED + [(30.0, -90.0, 0.0)]):
        same_rotation_opk(dji_opk(*got), dji_opk(*att))
    # the two nadir cameras (30, -90, 5) and (30, -90, 0): roll 0, yaw 35 and 30
    np.testing.assert_allclose(back[0], [35.0, -90.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(back[-1], [30.0, -90.0, 0.0], atol=1e-9)
    assert "gimbal lock" in result.stderr and ":2:" in result.stderr and ":7:" in result.stderr


@pytest.mark.parametrize("gimbal", ROLLED + [(30.0, -90.0, 0.0), (-120.0, -30.0, 0.0)])
def test_gimbal_to_ypr_without_crs(gimbal):
    # ypr (Pix4D: C_nb = Rz(yaw)Ry(pitch)Rx(roll), body x forward, nadir at pitch 0)
    # with C_bB = [[0,1,0],[1,0,0],[0,0,-1]] must give the same camera as the gimbal
    ypr, _ = convert([(LON, LAT, *gimbal)], "--from", "gimbal", "--to", "ypr")
    c_bb = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    via_ypr = SciRot.from_euler("ZYX", ypr[0], degrees=True).as_matrix() @ c_bb
    direct = SciRot.from_euler("ZYX", gimbal, degrees=True).as_matrix() @ C_GB
    np.testing.assert_allclose(via_ypr, direct, rtol=0, atol=1e-12)
