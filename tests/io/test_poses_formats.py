"""Every pose format against its own definition: files parsed here, independently of
rotcli, the way each tool's documentation defines them, and a world point projected
by each definition must land on the same pixel."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as S

import rotcli.io.poses as rp
from rotcli.math.pose import AXES_FLIP, Poses

F, CX, CY = 1000.0, 640.0, 480.0


def _poses(n=7, seed=11):
    rng = np.random.default_rng(seed)
    opk = np.column_stack([rng.uniform(-30, 30, n), rng.uniform(-30, 30, n),
                           rng.uniform(-180, 180, n)])
    opk[0] = 0.0                          # an exact nadir camera (trace of R_COLMAP = −1)
    opk[1] = [180.0, 0.0, 90.0]
    r = S.from_euler("XYZ", opk, degrees=True).as_matrix()   # R_ΩΦΚ (scipy oracle)
    c = rng.uniform(-500, 500, (n, 3)) + [0, 0, 1000]
    return Poses.from_camera_to_world(r, c, names=[f"img_{k:02d}.jpg" for k in range(n)],
                                      fields={"focal": np.full(n, F)}), opk


def _targets(poses):
    """A world point in front of every camera (2 m to 300 m along the view, off-axis)."""
    rng = np.random.default_rng(5)
    local = np.column_stack([rng.uniform(-50, 50, len(poses)), rng.uniform(-50, 50, len(poses)),
                             -rng.uniform(2, 300, len(poses))])
    return poses.center + np.einsum("nij,nj->ni", poses.rotation, local)


def _cv_pixel(x):
    return np.column_stack([F * x[:, 0] / x[:, 2] + CX, F * x[:, 1] / x[:, 2] + CY])


def _photo_pixel(x):
    # collinearity: the camera looks along −z, image y up, pixel rows down
    return np.column_stack([CX - F * x[:, 0] / x[:, 2], CY + F * x[:, 1] / x[:, 2]])


def _rows(text, skip=0):
    return [ln.split() for ln in text.splitlines()[skip:] if ln.strip() and ln[0] != "#"]


def pixels_colmap(text, X):
    rows = [r for r in _rows(text) if len(r) == 10]
    q = np.array([r[1:5] for r in rows], float)
    R = S.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()         # QW first in the file
    t = np.array([r[5:8] for r in rows], float)
    return _cv_pixel(np.einsum("nij,nj->ni", R, X) + t)


def pixels_opensfm(text, X):
    shots = json.loads(text)[0]["shots"]
    R = S.from_rotvec([s["rotation"] for s in shots.values()]).as_matrix()
    t = np.array([s["translation"] for s in shots.values()])
    return _cv_pixel(np.einsum("nij,nj->ni", R, X) + t)


def pixels_nerfstudio(text, X):
    M = np.array([f["transform_matrix"] for f in json.loads(text)["frames"]])
    x = np.einsum("nji,nj->ni", M[:, :3, :3], X - M[:, :3, 3])   # OpenGL camera axes
    return _photo_pixel(x)


def _opk_pixels(rows, X):
    v = np.array([r[1:7] for r in rows], float)
    R = S.from_euler("XYZ", v[:, 3:6], degrees=True).as_matrix()
    return _photo_pixel(np.einsum("nji,nj->ni", R, X - v[:, :3]))


def pixels_metashape(text, X):
    rows = [ln.split("\t") for ln in text.splitlines() if ln and ln[0] != "#"]
    return _opk_pixels(rows, X)


def pixels_pix4d(text, X):
    assert text.splitlines()[0] == "imageName X Y Z Omega Phi Kappa"
    return _opk_pixels(_rows(text, 1), X)


def pixels_bundler(text, X):
    rows = _rows(text)
    n = int(rows[0][0])
    out = []
    for k in range(n):
        block = np.array(rows[1 + 5 * k:6 + 5 * k], float)
        f, R, t = block[0, 0], block[1:4], block[4]
        P = R @ X[k] + t
        p = -P[:2] / P[2]                                    # Bundler: p = −P/P.z, y up
        out.append([CX + f * p[0], CY - f * p[1]])
    return np.array(out)


def pixels_nvm(text, X):
    rows = _rows(text)
    n = int(rows[1][0])
    cams = rows[2:2 + n]
    q = np.array([r[2:6] for r in cams], float)
    R = S.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    C = np.array([r[6:9] for r in cams], float)
    return _cv_pixel(np.einsum("nij,nj->ni", R, X - C))      # x = R·(X − C)


PIXELS = {"colmap": pixels_colmap, "opensfm": pixels_opensfm, "nerfstudio": pixels_nerfstudio,
          "metashape": pixels_metashape, "pix4d": pixels_pix4d, "bundler": pixels_bundler,
          "nvm": pixels_nvm}


@pytest.mark.parametrize("fmt", sorted(PIXELS))
def test_projection_by_each_definition_agrees(fmt):
    poses, _ = _poses()
    X = _targets(poses)
    expected = _photo_pixel(poses.camera_coordinates(X))
    text = rp.write_poses(poses, None, fmt).decode()
    np.testing.assert_allclose(PIXELS[fmt](text, X), expected, rtol=0, atol=1e-6)


@pytest.mark.parametrize("fmt", sorted(PIXELS))
@pytest.mark.parametrize("precision", [None, 9])
def test_round_trip(fmt, precision, tmp_path):
    poses, _ = _poses()
    path = tmp_path / {"colmap": "images.txt", "bundler": "bundle.out", "nvm": "m.nvm",
                       "opensfm": "reconstruction.json", "nerfstudio": "transforms.json",
                       "metashape": "cams.txt", "pix4d": "calibrated_external_camera_parameters.txt"}[fmt]
    rp.write_poses(poses, path, fmt, rp.PoseOptions(precision=precision))
    back = rp.read_poses(path)                      # the format told from name and content
    again = rp.read_poses(path, fmt)
    tol = 1e-12 if precision is None else 1e-8
    for p in (back, again):
        assert p.names.tolist() == poses.names.tolist() or fmt == "bundler"
        np.testing.assert_allclose(p.rotation, poses.rotation, atol=tol)
        np.testing.assert_allclose(p.center, poses.center, atol=tol * 1e3)
    # written → read → written is stable
    assert rp.write_poses(back, None, fmt, rp.PoseOptions(precision=precision)) == \
        rp.write_poses(again, None, fmt, rp.PoseOptions(precision=precision))


def test_cross_format_identities():
    poses, opk = _poses()
    D = AXES_FLIP
    colmap = rp.write_poses(poses, None, "colmap").decode()
    q = np.array([r[1:5] for r in _rows(colmap) if len(r) == 10], float)
    R_colmap = S.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    R_opk = S.from_euler("XYZ", opk, degrees=True).as_matrix()
    np.testing.assert_allclose(R_colmap, D @ np.swapaxes(R_opk, 1, 2), atol=1e-15)
    nerf = json.loads(rp.write_poses(poses, None, "nerfstudio"))
    block = np.array([f["transform_matrix"] for f in nerf["frames"]])[:, :3, :3]
    np.testing.assert_allclose(block, R_opk, atol=1e-15)
    # nerfstudio's own conversion from COLMAP (colmap_utils.colmap_to_json, with
    # keep_original_world_coordinate): c2w = inv(w2c); c2w[0:3, 1:3] *= -1
    t = np.array([r[5:8] for r in _rows(colmap) if len(r) == 10], float)
    w2c = np.tile(np.eye(4), (len(t), 1, 1))
    w2c[:, :3, :3], w2c[:, :3, 3] = R_colmap, t
    c2w = np.linalg.inv(w2c)
    c2w[:, 0:3, 1:3] *= -1
    np.testing.assert_allclose(np.array([f["transform_matrix"] for f in nerf["frames"]]), c2w,
                               atol=1e-9)


def test_nadir_everywhere():
    nadir = Poses.from_camera_to_world(np.eye(3)[None], [[1.0, 2.0, 100.0]], names=["n"])
    assert rp.write_poses(nadir, None, "pix4d").decode().splitlines()[1] == \
        "n 1.0 2.0 100.0 0.0 0.0 0.0"
    nvm = rp.write_poses(nadir, None, "nvm").decode().splitlines()[3]
    assert nvm == "n 0.0 0.0 1.0 0.0 0.0 1.0 2.0 100.0 0.0 0"
    sfm = json.loads(rp.write_poses(nadir, None, "opensfm"))[0]["shots"]["n"]
    np.testing.assert_allclose(S.from_rotvec(sfm["rotation"]).as_matrix(), AXES_FLIP, atol=1e-15)


def test_no_negative_zero_written():
    r = S.from_euler("XYZ", [[0.0, 0.0, 1e-14]], degrees=True).as_matrix()
    poses = Poses.from_camera_to_world(r, [[-0.0, -1e-12, 5.0]], names=["z"])
    for fmt in PIXELS:
        for precision in (None, 3):
            text = rp.write_poses(poses, None, fmt, rp.PoseOptions(precision=precision)).decode()
            assert "-0.0 " not in text and "-0.000" not in text and "[-0.0," not in text, fmt
