"""--crs for geocentric (Metashape) and topocentric (OpenSfM) worlds, against pyproj."""

import json

import numpy as np
import pyproj
from scipy.spatial.transform import Rotation as S

import rotcli.io.poses as rp
from rotcli.geodesy.poses import poses_to_crs
from rotcli.math.pose import AXES_FLIP as D


def _enu(lon, lat):
    lam, phi = np.radians(lon), np.radians(lat)
    return np.array([[-np.sin(lam), np.cos(lam), 0],
                     [-np.sin(phi) * np.cos(lam), -np.sin(phi) * np.sin(lam), np.cos(phi)],
                     [np.cos(phi) * np.cos(lam), np.cos(phi) * np.sin(lam), np.sin(phi)]])


def _gamma(lon, lat, crs="EPSG:32633"):
    return np.radians(pyproj.Proj(crs).get_factors(lon, lat).meridian_convergence)


def _nums(a):
    return " ".join(repr(float(v)) for v in np.ravel(a))


def _rz(g):
    return S.from_euler("z", g).as_matrix()


def test_geocentric_nadir_camera_gets_kappa_gamma(tmp_path):
    # A camera at (16.5°E, 45°N, 300 m) looking straight down, top of the image to true
    # north, stored the Metashape way: camera→chunk (cv) and chunk→ECEF with s, R, T.
    lon, lat, h = 16.5, 45.0, 300.0
    ecef = np.array(pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)
                    .transform(lon, lat, h))
    r_ecef_photo = _enu(lon, lat).T                   # photo axes in ENU = identity (nadir)
    rc, tc, s = S.from_euler("xyz", [10, 20, 30], degrees=True).as_matrix(), ecef - 50.0, 0.5
    cam_r = rc.T @ r_ecef_photo @ D                   # camera→chunk in cv axes
    cam_c = rc.T @ (ecef - tc) / s
    t4 = np.eye(4)
    t4[:3, :3], t4[:3, 3] = cam_r, cam_c
    xml = ('<?xml version="1.0"?><document version="1.5.0"><chunk><cameras>'
           f'<camera id="0" sensor_id="0" label="N.JPG"><transform>{_nums(t4)}'
           '</transform></camera></cameras><transform>'
           f'<rotation>{_nums(rc)}</rotation>'
           f'<translation>{_nums(tc)}</translation><scale>{s!r}</scale></transform>'
           '<reference>GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],'
           'PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]]</reference></chunk></document>')
    poses = rp.read_poses(__import__("io").BytesIO(xml.encode()), "metashape")
    r, c, bad = poses_to_crs(poses.rotation, poses.center, poses.meta["world"], "EPSG:32633")
    e, n = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32633", always_xy=True).transform(lon, lat)
    np.testing.assert_allclose(c[0], [e, n, h], atol=1e-6)
    # the top of the image points to true north, whose grid bearing is −γ: R = R_z(γ)
    np.testing.assert_allclose(r[0], _rz(_gamma(lon, lat)), atol=1e-9)
    assert not bad.any()


def test_topocentric_opensfm_into_utm(tmp_path):
    origin = (15.2, 45.1, 80.0)
    rec = [{"cameras": {}, "reference_lla": {"longitude": origin[0], "latitude": origin[1],
                                             "altitude": origin[2]},
            "shots": {"far.jpg": {"camera": "c", "rotation": [np.pi, 0.0, 0.0],   # nadir, cv
                                  "translation": [0.0, 0.0, 0.0]}}}]
    # centre (3000 m E, 4000 m N, 200 m U) of the topocentric frame: t = −R·C
    c_topo = np.array([3000.0, 4000.0, 200.0])
    rec[0]["shots"]["far.jpg"]["translation"] = (-(D @ c_topo)).tolist()
    path = tmp_path / "reconstruction.json"
    path.write_text(json.dumps(rec))
    poses = rp.read_poses(path)
    np.testing.assert_allclose(poses.rotation[0], np.eye(3), atol=1e-15)   # nadir in ENU₀
    r, c, bad = poses_to_crs(poses.rotation, poses.center, poses.meta["world"], "EPSG:32633")
    # oracle: PROJ's own topocentric conversion for the centre
    topo = pyproj.Transformer.from_pipeline(
        f"+proj=pipeline +step +proj=axisswap +order=2,1 +step +proj=unitconvert +xy_in=deg "
        f"+xy_out=rad +step +proj=cart +ellps=WGS84 +step +proj=topocentric +ellps=WGS84 "
        f"+lon_0={origin[0]} +lat_0={origin[1]} +h_0={origin[2]}")
    lat, lon, h = topo.transform(*c_topo, direction="INVERSE")
    e, n = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32633", always_xy=True).transform(lon, lat)
    np.testing.assert_allclose(c[0], [e, n, h], atol=1e-5)
    want = _rz(_gamma(lon, lat)) @ _enu(lon, lat) @ _enu(origin[0], origin[1]).T
    np.testing.assert_allclose(r[0], want, atol=1e-12)
    assert not bad.any()
