"""Metashape cameras.xml and ΩΦΚ text, Pix4D text, OpenSfM, Bundler, NVM details:
synthetic files written as each tool's documentation defines them."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as S

import rotcli.io.poses as rp
from rotcli.errors import DataError
from rotcli.math.pose import AXES_FLIP as D

LOCAL = 'LOCAL_CS["Local Coordinates (m)",LOCAL_DATUM["Local Datum",0],UNIT["metre",1]]'


def _nums(a):
    return " ".join(repr(float(v)) for v in np.ravel(a))


def _camera_transforms(n, seed=2):
    rng = np.random.default_rng(seed)
    r = S.random(n, random_state=seed).as_matrix()           # camera→chunk, cv axes
    c = rng.normal(scale=3, size=(n, 3))
    t4 = np.tile(np.eye(4), (n, 1, 1))
    t4[:, :3, :3], t4[:, :3, 3] = r, c
    return t4


def _chunk():
    return S.from_euler("zyx", [40, -10, 5], degrees=True).as_matrix(), \
        np.array([4.2e6, 1.2e6, 4.7e6]), 2.5


def _xml_v1(t4, reference=LOCAL):
    r, t, s = _chunk()
    cams = "".join(f'      <camera id="{k}" sensor_id="0" label="IMG_{k}.JPG">\n'
                   f'        <transform>{_nums(m)}</transform>\n      </camera>\n'
                   for k, m in enumerate(t4))
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<document version="1.4.0">\n'
            '  <chunk label="Chunk 1" enabled="true">\n'
            '    <sensors next_id="1"><sensor id="0" label="cam" type="frame"/></sensors>\n'
            f'    <cameras next_id="{len(t4) + 1}" next_group_id="0">\n{cams}'
            '      <camera id="99" sensor_id="0" label="unaligned.JPG"/>\n'
            '    </cameras>\n'
            f'    <transform>\n      <rotation locked="true">{_nums(r)}</rotation>\n'
            f'      <translation>{_nums(t)}</translation>\n      <scale>{s!r}</scale>\n'
            f'    </transform>\n    <reference>{reference}</reference>\n  </chunk>\n</document>\n')


def _xml_v2(t4):
    r, t, s = _chunk()
    cams = "".join(f'        <camera id="{k}" sensor_id="0" component_id="0" label="IMG_{k}.JPG">'
                   f'<transform>{_nums(m)}</transform></camera>\n' for k, m in enumerate(t4))
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<document version="2.0.0">\n'
            '  <chunk label="Chunk 1" enabled="true">\n'
            '    <components next_id="1" active_id="0">\n      <component id="0" label="C 1">\n'
            f'        <transform><rotation>{_nums(r)}</rotation><translation>{_nums(t)}'
            f'</translation><scale>{s!r}</scale></transform>\n'
            '        <partition><camera_ids>0 1 2</camera_ids></partition>\n'
            '      </component>\n    </components>\n'
            '    <cameras next_id="3" next_group_id="1">\n'
            f'      <group id="0" label="Group 1" type="folder">\n{cams}      </group>\n'
            '    </cameras>\n    <reference>GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",'
            '6378137,298.257223563]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]]'
            '</reference>\n  </chunk>\n</document>\n')


@pytest.mark.parametrize("version", [1, 2])
def test_cameras_xml_is_chunk_transform_times_camera_transform(tmp_path, version):
    t4 = _camera_transforms(3)
    path = tmp_path / "cameras.xml"
    path.write_text(_xml_v1(t4) if version == 1 else _xml_v2(t4))
    seen = []
    poses = rp.read_poses(path, options=rp.PoseOptions(report=seen.append))
    r, t, s = _chunk()
    assert poses.names.tolist() == ["IMG_0.JPG", "IMG_1.JPG", "IMG_2.JPG"]
    np.testing.assert_allclose(poses.rotation, r @ t4[:, :3, :3] @ D, atol=1e-14)
    np.testing.assert_allclose(poses.center, t + s * (t4[:, :3, 3] @ r.T), rtol=1e-15, atol=1e-8)
    # a world point projects like Metashape's definition: chunk⁻¹, then camera⁻¹ (cv axes)
    X = poses.center + np.einsum("nij,nj->ni", poses.rotation, [[1.0, 2.0, -40.0]] * 3)
    x_chunk = (X - t) @ r / s
    x_cam = np.einsum("nji,nj->ni", t4[:, :3, :3], x_chunk - t4[:, :3, 3])
    ours = poses.camera_coordinates(X, "cv")
    np.testing.assert_allclose(x_cam[:, :2] / x_cam[:, 2:], ours[:, :2] / ours[:, 2:], atol=1e-9)
    if version == 1:
        assert seen == [f"warning: {path}: 1 camera without <transform> (not aligned) skipped"]
        assert "world" not in poses.meta                       # LOCAL_CS: a local world
    else:
        assert poses.meta["world"]["kind"] == "geocentric"


def test_cameras_xml_errors(tmp_path):
    t4 = _camera_transforms(2)
    t4[1, 0, 0] = 3.0
    path = tmp_path / "cameras.xml"
    path.write_text(_xml_v1(t4))
    with pytest.raises(DataError, match="camera <transform>: matrix is not orthonormal") as err:
        rp.read_poses(path)
    assert err.value.line == 10                              # the second camera's <transform>
    path.write_text(_xml_v1(t4)[:-30])
    with pytest.raises(DataError, match="not well-formed XML"):
        rp.read_poses(path)


def _opk_rows(n=4, seed=8, transpose=False, decimals=6):
    rng = np.random.default_rng(seed)
    opk = rng.uniform(-20, 20, (n, 3))
    r = S.from_euler("XYZ", opk, degrees=True).as_matrix()
    m = np.swapaxes(r, 1, 2) if transpose else r
    xyz = rng.uniform(0, 1000, (n, 3))
    rows = []
    for k in range(n):
        vals = [f"{v:.6f}" for v in xyz[k]] + [f"{v:.6f}" for v in opk[k]] + \
               [f"{v:.{decimals}f}" for v in m[k].ravel()]
        rows.append("\t".join([f"P{k}.JPG"] + vals))
    head = ["# Cameras (%d)" % n, "# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, r12, r13, r21, "
            "r22, r23, r31, r32, r33"]
    return "\n".join(head + rows) + "\n", np.round(opk, 6), np.round(xyz, 6)


@pytest.mark.parametrize("transpose", [False, True])
def test_metashape_text_takes_r_or_its_transpose(tmp_path, transpose):
    text, opk, xyz = _opk_rows(transpose=transpose)
    path = tmp_path / "cams.txt"
    path.write_text(text)
    poses = rp.read_poses(path)
    np.testing.assert_allclose(poses.rotation, S.from_euler("XYZ", opk, degrees=True).as_matrix(),
                               atol=1e-15)
    np.testing.assert_array_equal(poses.center, xyz)
    assert poses.meta["metashape_matrix"] == ("R^T" if transpose else "R")
    # written back as the file had it
    back = rp.write_poses(poses, None, "metashape").decode().splitlines()[2].split("\t")
    m = np.array(back[7:], float).reshape(3, 3)
    want = poses.rotation[0].T if transpose else poses.rotation[0]
    np.testing.assert_allclose(m, want, atol=1e-15)


def test_metashape_text_row_that_disagrees(tmp_path):
    text, _, _ = _opk_rows()
    lines = text.splitlines()
    fields = lines[4].split("\t")
    fields[6] = f"{float(fields[6]) + 0.01:.6f}"           # Kappa off by 0.01°: > 1e-5
    lines[4] = "\t".join(fields)
    path = tmp_path / "cams.txt"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataError, match="disagree with Omega, Phi, Kappa") as err:
        rp.read_poses(path)
    assert err.value.line == 5
    # one choice per file: a row holding Rᵀ below rows holding R is an error too
    t_text, _, _ = _opk_rows(transpose=True, seed=9)
    path.write_text("\n".join(text.splitlines() + t_text.splitlines()[2:3]) + "\n")
    with pytest.raises(DataError, match="rows above hold R of the angles") as err:
        rp.read_poses(path)
    assert err.value.line == 7


def test_pix4d_text(tmp_path):
    path = tmp_path / "calibrated_external_camera_parameters.txt"
    path.write_text("imageName X Y Z Omega Phi Kappa\nA.jpg 1 2 3 10 20 30\nB.jpg 4 5 6 0 0 0\n")
    poses = rp.read_poses(path)
    np.testing.assert_allclose(poses.rotation[0],
                               S.from_euler("XYZ", [10, 20, 30], degrees=True).as_matrix(),
                               atol=1e-15)
    path.write_text("imageName X Y Z Omega Phi Kappa\nA.jpg 1 2 3 10 20\n")
    with pytest.raises(DataError, match="got 6") as err:
        rp.read_poses(path)
    assert err.value.line == 2


def test_opensfm_every_reconstruction_and_reference(tmp_path):
    recs = [{"cameras": {"c": {"projection_type": "perspective"}},
             "shots": {"a.jpg": {"camera": "c", "rotation": [0.1, 0.2, 0.3],
                                 "translation": [1, 2, 3], "capture_time": 5}},
             "points": {"1": {"coordinates": [0, 0, 0]}},
             "reference_lla": {"latitude": 45.0, "longitude": 15.0, "altitude": 100.0}},
            {"cameras": {}, "shots": {"b.jpg": {"camera": "c", "rotation": [0, 0, 0],
                                                "translation": [0, 0, -5]}}}]
    path = tmp_path / "reconstruction.json"
    path.write_text(json.dumps(recs, indent=2))
    (tmp_path / "reference_lla.json").write_text(
        json.dumps({"latitude": 45.0, "longitude": 15.0, "altitude": 100.0}))
    poses = rp.read_poses(path)
    assert poses.names.tolist() == ["a.jpg", "b.jpg"]
    assert poses.fields["reconstruction"].tolist() == [0, 1]
    w2c = S.from_rotvec([0.1, 0.2, 0.3]).as_matrix()
    np.testing.assert_allclose(poses.rotation[0], w2c.T @ D, atol=1e-15)
    np.testing.assert_allclose(poses.center[0], -w2c.T @ [1, 2, 3], atol=1e-14)
    np.testing.assert_allclose(poses.meta["world"]["origin"], [[15, 45, 100]] * 2)
    out = json.loads(rp.write_poses(poses, None, "opensfm"))
    assert out[0]["points"] == recs[0]["points"] and out[0]["shots"]["a.jpg"]["capture_time"] == 5
    np.testing.assert_allclose(out[0]["shots"]["a.jpg"]["rotation"], [0.1, 0.2, 0.3], atol=1e-15)
    recs[1]["shots"]["b.jpg"]["rotation"] = ["x", 0, 0]
    path.write_text(json.dumps(recs, indent=2))
    with pytest.raises(DataError, match="'rotation' must be 3 numbers") as err:
        rp.read_poses(path)
    text = path.read_text().splitlines()
    assert '"translation"' in text[err.value.line - 1] and "b.jpg" in text[err.value.line - 8]


def test_bundler_unreconstructed_and_list(tmp_path):
    (tmp_path / "list.txt").write_text("a.jpg 0 500\nb.jpg\nc.jpg\n")
    body = ["# Bundle file v0.3", "3 1", "500 0.1 0.01", "1 0 0", "0 1 0", "0 0 1", "0 0 -10",
            "0 0 0", "0 0 0", "0 0 0", "0 0 0", "0 0 0",
            "400 0 0", "0 1 0", "1 0 0", "0 0 -1", "1 2 3",
            "1 2 3", "255 0 0", "1 0 5 6"]
    path = tmp_path / "bundle.out"
    path.write_text("\n".join(body) + "\n")
    seen = []
    poses = rp.read_poses(path, options=rp.PoseOptions(report=seen.append))
    assert poses.names.tolist() == ["a.jpg", "c.jpg"]
    assert seen == [f"warning: {path}: 1 camera not reconstructed (all zeros) skipped"]
    np.testing.assert_array_equal(poses.rotation[0], np.eye(3))          # photo axes: R = I
    np.testing.assert_array_equal(poses.center[0], [0, 0, 10])
    assert poses.fields["focal"].tolist() == [500.0, 400.0]
    path.write_text("\n".join(body[:10]) + "\n")
    with pytest.raises(DataError, match="truncated"):
        rp.read_poses(path)


def test_nvm_models_and_points(tmp_path):
    text = ("NVM_V3\n\n2\na.jpg 1000 0 1 0 0 1 2 3 0.01 0\nb.jpg 1000 1 0 0 0 0 0 -5 0 0\n"
            "1\n0 0 0 255 255 255 1 0 0 10 20\n\n1\nc.jpg 800 1 0 0 0 7 8 9 0 0\n0\n\n0\n")
    path = tmp_path / "m.nvm"
    path.write_text(text)
    poses = rp.read_poses(path)
    assert poses.fields["model"].tolist() == [0, 0, 1]
    np.testing.assert_array_equal(poses.center[0], [1, 2, 3])             # NVM stores C
    np.testing.assert_array_equal(poses.rotation[0], np.eye(3))          # q=(0,1,0,0), cv
    out = rp.write_poses(poses, None, "nvm").decode()
    assert "0 0 0 255 255 255 1 0 0 10 20" in out
    assert rp.read_poses(tmp_path / "m.nvm").center.tolist() == \
        rp.read_poses(__import__("io").BytesIO(out.encode()), "nvm").center.tolist()
    path.write_text("NVM_V3\n\n2\na.jpg 1000 0 1 0 0 1 2 3 0.01 0\n")
    with pytest.raises(DataError, match="truncated"):
        rp.read_poses(path)


def test_nerfstudio_keeps_other_keys(tmp_path):
    doc = {"camera_model": "OPENCV", "fl_x": 500, "applied_transform": [[1, 0, 0, 0]],
           "frames": [{"file_path": "images/a.png", "colmap_im_id": 3,
                       "transform_matrix": [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3],
                                            [0, 0, 0, 1]]}]}
    path = tmp_path / "transforms.json"
    path.write_text(json.dumps(doc))
    out = json.loads(rp.write_poses(rp.read_poses(path), None, "nerfstudio"))
    assert out == {**doc, "frames": [{**doc["frames"][0], "transform_matrix": [
        [1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]]}]}
    doc["frames"][0]["transform_matrix"][3] = [0, 0, 1, 1]
    path.write_text(json.dumps(doc, indent=1))
    with pytest.raises(DataError, match="last row must be 0 0 0 1"):
        rp.read_poses(path)


def test_opensfm_as_kapture_reads_it(tmp_path):
    """kapture's import_opensfm: PoseTransform(r=quaternion.from_rotation_vector(rotation),
    t=translation) is the world→camera pose; its inverse's t is the camera centre."""
    kapture = pytest.importorskip("kapture")
    quaternion = pytest.importorskip("quaternion")
    rng = np.random.default_rng(12)
    shots = {f"s{k}.jpg": {"camera": "c", "rotation": rng.normal(size=3).tolist(),
                           "translation": rng.normal(scale=20, size=3).tolist()} for k in range(4)}
    path = tmp_path / "reconstruction.json"
    path.write_text(json.dumps([{"cameras": {}, "shots": shots}]))
    poses = rp.read_poses(path)
    for k, shot in enumerate(shots.values()):
        pose = kapture.PoseTransform(r=quaternion.from_rotation_vector(shot["rotation"]),
                                     t=shot["translation"])
        np.testing.assert_allclose(poses.center[k], pose.inverse().t_raw, atol=1e-12)
        w2c = quaternion.as_rotation_matrix(pose.r)
        np.testing.assert_allclose(poses.rotation[k], w2c.T @ D, atol=1e-14)
