"""The csv pose format: any point-file layout, any rotation form, explicit meaning."""

import io

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as S

import rotcli.io.poses as rp
from rotcli.errors import DataError
from rotcli.math.pose import AXES_FLIP as D, Poses


def _read(text, **kw):
    return rp.read_poses(io.BytesIO(text.encode()), "csv", rp.PoseOptions(**kw))


def _poses(n=5, seed=4):
    rng = np.random.default_rng(seed)
    r = S.random(n, random_state=seed).as_matrix()
    r[0] = np.eye(3)
    return Poses.from_camera_to_world(r, rng.uniform(-100, 100, (n, 3)),
                                      names=[f"p{k}.jpg" for k in range(n)])


def test_opk_header_is_r_opk():
    p = _read("# exported\nname;x;y;z;omega;phi;kappa\nA;1;2;3;10;20;30\n")
    np.testing.assert_allclose(p.rotation[0], S.from_euler("XYZ", [10, 20, 30], degrees=True)
                               .as_matrix(), atol=1e-15)
    assert p.names.tolist() == ["A"] and p.center.tolist() == [[1.0, 2.0, 3.0]]


@pytest.mark.parametrize("form", ["opk", "quat", "axis-angle", "matrix", "rotvec", "euler:ZYX"])
@pytest.mark.parametrize("meaning", [("c2w", "photo", "center"), ("w2c", "cv", "translation"),
                                     ("w2c", "photo", "center"), ("c2w", "cv", "center")])
def test_round_trip_every_form_and_meaning(form, meaning):
    pose, axes, position = meaning
    poses = _poses()
    opts = dict(pose=pose, camera_axes=axes, position=position)
    text = rp.write_poses(poses, None, "csv", rp.PoseOptions(rotation_form=form, **opts))
    back = rp.read_poses(io.BytesIO(text), "csv", rp.PoseOptions(
        read_form=form if form.startswith("euler") else None, **opts))
    np.testing.assert_allclose(back.rotation, poses.rotation, atol=1e-12)
    np.testing.assert_allclose(back.center, poses.center, atol=1e-12)
    assert back.names.tolist() == poses.names.tolist()


def test_w2c_cv_translation_is_colmap():
    poses = _poses()
    csv_text = rp.write_poses(poses, None, "csv", rp.PoseOptions(
        rotation_form="quat", pose="w2c", camera_axes="cv", position="translation")).decode()
    colmap = rp.write_poses(poses, None, "colmap").decode()
    rows = [r.split(",") for r in csv_text.splitlines()[1:]]
    cols = [r.split() for r in colmap.splitlines() if len(r.split()) == 10 and r[0] != "#"]
    for a, b in zip(rows, cols):
        assert a[4:8] + a[1:4] == b[1:8]         # the same numbers, q then t


def test_scalar_last_header_and_rotvec_radians():
    q = S.from_euler("XYZ", [5, -10, 40], degrees=True).as_quat()            # x, y, z, w
    p = _read("image,x,y,z,qx,qy,qz,qw\nA,0,0,0," + ",".join(map(repr, q.tolist())) + "\n")
    np.testing.assert_allclose(p.rotation[0], S.from_quat(q).as_matrix(), atol=1e-15)
    rv = [0.1, -0.2, 0.3]
    p = _read("name,x,y,z,rx,ry,rz\nA,0,0,0,0.1,-0.2,0.3\n")
    np.testing.assert_allclose(p.rotation[0], S.from_rotvec(rv).as_matrix(), atol=1e-15)


def test_errors_name_the_line_and_skip_invalid():
    text = "name,x,y,z,q0,q1,q2,q3\nA,0,0,0,1,0,0,0\nB,0,x,0,1,0,0,0\nC,0,0,0,2,0,0,0\n"
    with pytest.raises(DataError, match="cannot parse 'x'") as err:
        _read(text)
    assert err.value.line == 3
    seen = []
    p = _read(text, skip_invalid=True, report=seen.append)
    assert p.names.tolist() == ["A"]
    assert [m.split(":")[2] for m in seen] == ["3", "4"]
    with pytest.raises(DataError, match="quaternion is not unit") as err:
        _read(text.replace("B,0,x", "B,0,0"))
    assert err.value.line == 4


def test_header_problems():
    with pytest.raises(DataError, match="several rotations"):
        _read("name,x,y,z,omega,phi,kappa,q0,q1,q2,q3\nA,0,0,0,0,0,0,1,0,0,0\n")
    assert _read("name,x,y,z,omega,phi,kappa,q0,q1,q2,q3\nA,0,0,0,0,0,0,1,0,0,0\n",
                 read_form="quat").rotation[0].tolist() == np.eye(3).tolist()
    with pytest.raises(DataError, match="no name column"):
        _read("x,y,z,omega,phi,kappa\n0,0,0,0,0,0\n")
    with pytest.raises(DataError, match="names no rotation"):
        _read("name,x,y,z\nA,0,0,0\n")


def test_nadir_written_as_csv_quat_is_exact():
    nadir = Poses.from_camera_to_world(np.eye(3)[None], [[0.0, 0.0, 50.0]], names=["n"])
    text = rp.write_poses(nadir, None, "csv", rp.PoseOptions(
        rotation_form="quat", pose="w2c", camera_axes="cv")).decode()
    assert text.splitlines()[1] == "n,0.0,0.0,50.0,0.0,1.0,0.0,0.0"
    np.testing.assert_array_equal(D @ np.eye(3), S.from_quat([1.0, 0, 0, 0]).as_matrix())
