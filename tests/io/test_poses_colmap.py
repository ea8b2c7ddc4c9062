"""COLMAP images.txt / images.bin against pycolmap (COLMAP's own client library)."""

import numpy as np
import pytest

import rotcli.io.poses as rp
from rotcli.errors import DataError
from rotcli.math.pose import AXES_FLIP

pycolmap = pytest.importorskip("pycolmap")

D = AXES_FLIP


def _random_model(tmp_path, n=6, seed=3):
    """A reconstruction written by pycolmap itself (text and binary)."""
    rng = np.random.default_rng(seed)
    rec = pycolmap.Reconstruction()
    cam = pycolmap.Camera(model="SIMPLE_PINHOLE", width=640, height=480,
                          params=[500.0, 320.0, 240.0], camera_id=1)
    rec.add_camera_with_trivial_rig(cam)
    for k in range(n):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        pose = pycolmap.Rigid3d(pycolmap.Rotation3d(q), rng.normal(scale=50, size=3))
        image = pycolmap.Image(name=f"img_{k}.jpg", camera_id=1, image_id=k + 1)
        image.points2D = pycolmap.Point2DList([pycolmap.Point2D(rng.uniform(0, 640, 2))
                                               for _ in range(k % 3)])
        rec.add_image_with_trivial_frame(image, pose)
    (tmp_path / "txt").mkdir()
    (tmp_path / "bin").mkdir()
    rec.write_text(str(tmp_path / "txt"))
    rec.write_binary(str(tmp_path / "bin"))
    return rec


def _by_name(rec):
    return {im.name: im for im in rec.images.values()}


@pytest.mark.parametrize("kind", ["txt/images.txt", "bin/images.bin"])
def test_read_matches_pycolmap(tmp_path, kind):
    rec = _random_model(tmp_path)
    poses = rp.read_poses(tmp_path / kind)
    images = _by_name(rec)
    assert sorted(poses.names) == sorted(images)
    for k, name in enumerate(poses.names):
        im = images[name]
        w2c = im.cam_from_world().rotation.matrix()
        # R_COLMAP = D·R_ΩΦΚᵀ
        np.testing.assert_allclose(w2c, D @ poses.rotation[k].T, atol=1e-14)
        np.testing.assert_allclose(poses.center[k], im.projection_center(), atol=1e-11)
        assert poses.fields["image_id"][k] == im.image_id


@pytest.mark.parametrize("out", ["images.txt", "images.bin"])
def test_pycolmap_reads_what_rotcli_writes(tmp_path, out):
    rec = _random_model(tmp_path)
    poses = rp.read_poses(tmp_path / "txt" / "images.txt")
    poses.meta["format"] = "elsewhere"      # written as from another format: no pass-through
    model = tmp_path / "model"
    model.mkdir()
    ext = out.rsplit(".", 1)[1]
    for other in ("cameras", "points3D"):
        (model / f"{other}.{ext}").write_bytes((tmp_path / ext / f"{other}.{ext}").read_bytes())
    rp.write_poses(poses, model / out, "colmap")
    back = pycolmap.Reconstruction(str(model))
    images = _by_name(rec)
    assert len(back.images) == len(images)
    for im in back.images.values():
        ref = images[im.name]
        np.testing.assert_allclose(im.cam_from_world().matrix(), ref.cam_from_world().matrix(),
                                   atol=1e-12)


def test_text_pass_through_keeps_comments_and_points(tmp_path):
    _random_model(tmp_path)
    src = (tmp_path / "txt" / "images.txt").read_text().splitlines()
    out = rp.write_poses(rp.read_poses(tmp_path / "txt" / "images.txt"), None,
                         "colmap").decode().splitlines()
    assert len(out) == len(src)
    for a, b in zip(src, out):
        if a.startswith("#") or not a.strip() or len(a.split()) != 10:
            assert a.rstrip() == b.rstrip()        # comments and POINTS2D lines as they were
        else:
            x, y = a.split(), b.split()
            assert (x[0], x[8], x[9]) == (y[0], y[8], y[9])
            qa, qb = np.array(x[1:5], float), np.array(y[1:5], float)
            qa *= np.sign(qa[0]) or 1.0
            np.testing.assert_allclose(qb, qa, atol=1e-15)
            np.testing.assert_allclose(np.array(y[5:8], float), np.array(x[5:8], float),
                                       rtol=1e-14, atol=1e-12)


def test_binary_to_text_keeps_points(tmp_path):
    rec = _random_model(tmp_path)
    text = rp.write_poses(rp.read_poses(tmp_path / "bin" / "images.bin"), None, "colmap").decode()
    lines = [ln for ln in text.splitlines() if not ln.startswith("#")]
    images = _by_name(rec)
    for pose_line, points_line in zip(lines[0::2], lines[1::2]):
        im = images[pose_line.split()[9]]
        vals = np.array(points_line.split(), float).reshape(-1, 3) if points_line else \
            np.zeros((0, 3))
        assert len(vals) == im.num_points2D()
        for p, v in zip(im.points2D, vals):
            np.testing.assert_array_equal(p.xy, v[:2])
            assert v[2] == -1


def test_nadir_camera_is_exact():
    # world→camera diag(1, −1, −1): trace −1, q = (0, 1, 0, 0), no division by zero
    from rotcli.math.pose import Poses

    nadir = Poses.from_camera_to_world(np.eye(3)[None], [[10.0, 20.0, 100.0]], names=["n.jpg"])
    text = rp.write_poses(nadir, None, "colmap").decode().splitlines()[-2]
    assert text.split()[1:8] == ["0.0", "1.0", "0.0", "0.0", "-10.0", "20.0", "100.0"]


@pytest.mark.parametrize("body, message", [
    ("1 1 0 0 0 0 0 0 1\n\n", "this one has 9"),
    ("1 0.5 0 0 0 0 0 0 1 a.jpg\n\n", "not unit"),
    ("1 1 0 0 0 0 0 x 1 a.jpg\n\n", "TZ: cannot parse 'x'"),
    ("1 1 0 0 0 0 0 0 1 a b.jpg\n\n", "cannot contain spaces"),
    ("1 1 0 0 0 0 0 0 1 a.jpg", "no POINTS2D line"),
])
def test_bad_text_names_the_line(tmp_path, body, message):
    path = tmp_path / "images.txt"
    path.write_text("# comment\n" + body)
    with pytest.raises(DataError, match=message) as err:
        rp.read_poses(path)
    assert err.value.line == 2 and err.value.source == str(path)


def test_skip_invalid_drops_the_camera(tmp_path):
    path = tmp_path / "images.txt"
    path.write_text("1 1 0 0 0 0 0 0 1 a.jpg\n\n2 0 0 0 0 0 0 0 1 b.jpg\n\n")
    seen = []
    poses = rp.read_poses(path, options=rp.PoseOptions(skip_invalid=True, report=seen.append))
    assert poses.names.tolist() == ["a.jpg"]
    assert seen == [f"skipped: {path}:3: the zero quaternion is not a rotation"]


def test_truncated_binary(tmp_path):
    _random_model(tmp_path)
    data = (tmp_path / "bin" / "images.bin").read_bytes()
    (tmp_path / "cut.bin").write_bytes(data[:-5])
    with pytest.raises(DataError, match="truncated images.bin"):
        rp.read_poses(tmp_path / "cut.bin")
