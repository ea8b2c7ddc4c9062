"""rotcli poses through the CLI: formats, --params, errors, atomic output."""

import json
import subprocess
import sys

import numpy as np
from scipy.spatial.transform import Rotation as S

from cliutil import invoke, run

COLMAP = """# Image list with two lines of data per image:
#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME
#   POINTS2D[] as (X, Y, POINT3D_ID)
1 0 1 0 0 -10 20 100 1 nadir.jpg
10.5 20.5 -1
2 0.9238795325112867 0.3826834323650898 0 0 1 2 3 2 tilted.jpg

"""


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_colmap_to_nerfstudio_keeps_the_world(tmp_path):
    src = _write(tmp_path, "images.txt", COLMAP)
    out = tmp_path / "transforms.json"
    result = invoke("poses", src, "-o", out)            # --to told from the -o name
    assert result.exit_code == 0, result.output
    frames = json.loads(out.read_text())["frames"]
    assert [f["file_path"] for f in frames] == ["nadir.jpg", "tilted.jpg"]
    m = np.array(frames[0]["transform_matrix"])
    np.testing.assert_array_equal(m, [[1, 0, 0, 10], [0, 1, 0, 20], [0, 0, 1, 100], [0, 0, 0, 1]])


def test_colmap_to_colmap_passes_points_through(tmp_path):
    src = _write(tmp_path, "images.txt", COLMAP)
    result = invoke("poses", src, "--to", "colmap")
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[:3] == COLMAP.splitlines()[:3] and lines[4] == "10.5 20.5 -1"


def test_params_moves_poses_like_transform_moves_points(tmp_path, capsys):
    src = _write(tmp_path, "images.txt", COLMAP)
    params = tmp_path / "p.json"
    code, out, err = run(capsys, "matrix", "--opk", "1", "2", "30", "--translation", "100", "200",
                         "5", "--scale", "2", "--format", "json")
    params.write_text(out)
    code, out, err = run(capsys, "poses", src, "--to", "pix4d", "--params", params)
    assert code == 0, err
    rows = [ln.split() for ln in out.splitlines()[1:]]
    c = np.array([r[1:4] for r in rows], float)
    rs = S.from_euler("XYZ", [1, 2, 30], degrees=True).as_matrix()
    np.testing.assert_allclose(c[0], [100, 200, 5] + 2 * rs @ [10, 20, 100], atol=1e-9)
    r0 = S.from_euler("XYZ", np.array(rows[0][4:7], float), degrees=True).as_matrix()
    np.testing.assert_allclose(r0, rs, atol=1e-12)          # nadir: R' = R_s·I
    pts = tmp_path / "c.csv"
    pts.write_text("x,y,z\n10,20,100\n")
    code, out2, err = run(capsys, "transform", pts, "--params", params)
    np.testing.assert_allclose(np.array(out2.splitlines()[1].split(","), float), c[0], atol=1e-9)


def test_inverse_params_round_trip(tmp_path, capsys):
    src = _write(tmp_path, "images.txt", COLMAP)
    params = tmp_path / "p.json"
    code, out, err = run(capsys, "matrix", "--opk", "10", "-20", "30", "--translation", "1", "2",
                         "3", "--scale", "3", "--format", "json")
    params.write_text(out)
    fwd = tmp_path / "fwd.txt"
    assert run(capsys, "poses", src, "--to", "colmap", "--params", params, "-o", fwd)[0] == 0
    code, out, err = run(capsys, "poses", fwd, "--to", "colmap", "--params", params, "--inverse")
    assert code == 0, err
    got = [ln.split() for ln in out.splitlines() if ln and ln[0] != "#" and len(ln.split()) == 10]
    want = [ln.split() for ln in COLMAP.splitlines() if ln and ln[0] != "#" and len(ln.split()) == 10]
    np.testing.assert_allclose(np.array([g[1:8] for g in got], float),
                               np.array([w[1:8] for w in want], float), atol=1e-9)


def test_bad_file_is_one_line_and_no_output(tmp_path, capsys):
    src = _write(tmp_path, "images.txt", COLMAP.replace("0.3826834323650898", "0.5"))
    out = tmp_path / "out.txt"
    code, stdout, err = run(capsys, "poses", src, "--to", "pix4d", "-o", out)
    assert code == 1 and not out.exists() and stdout == ""
    assert err == f"rotcli: error: {src}:6: quaternion is not unit: norm 1.05050149 (allowed " \
                  "1 ± 1e-06); use --normalize to accept it\n"
    code, stdout, err = run(capsys, "poses", src, "--to", "pix4d", "--skip-invalid")
    assert code == 0 and stdout.splitlines()[1].startswith("nadir.jpg ")
    assert err.splitlines() == [f"rotcli: skipped: {src}:6: quaternion is not unit: norm "
                                "1.05050149 (allowed 1 ± 1e-06); use --normalize to accept it",
                                "rotcli: skipped 1 invalid camera"]


def test_usage_errors(tmp_path, capsys):
    src = _write(tmp_path, "images.txt", COLMAP)
    assert run(capsys, "poses", src)[0] == 2                     # no --to, stdout
    assert run(capsys, "poses", src, "--to", "pix4d", "--inverse")[0] == 2
    code, _, err = run(capsys, "poses", src, "--to", "pix4d", "--crs", "EPSG:32633")
    assert code == 1 and "local world" in err
    unknown = _write(tmp_path, "poses.dat", "hello\n")
    code, _, err = run(capsys, "poses", unknown, "--to", "pix4d")
    assert code == 1 and "cannot tell the pose format" in err
    assert run(capsys, "poses", src, "--to", "colmap", "-o", src)[0] == 1


def test_subprocess_binary_round_trip(tmp_path):
    src = _write(tmp_path, "images.txt", COLMAP)
    out = tmp_path / "images.bin"
    cmd = [sys.executable, "-m", "rotcli", "poses", str(src), "-o", str(out)]
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    back = subprocess.run([sys.executable, "-m", "rotcli", "poses", str(out), "--to", "colmap"],
                          capture_output=True, text=True)
    assert back.returncode == 0, back.stderr
    assert back.stdout.splitlines()[3].split()[9] == "nadir.jpg"
    assert back.stdout.splitlines()[4] == "10.5 20.5 -1"


def test_cli_crs_writes_grid_positions(tmp_path, capsys):
    rec = [{"cameras": {}, "reference_lla": {"longitude": 15.0, "latitude": 45.0, "altitude": 0.0},
            "shots": {"a.jpg": {"camera": "c", "rotation": [np.pi, 0, 0],
                                "translation": [0, 0, 100.0]}}}]
    path = tmp_path / "reconstruction.json"
    path.write_text(json.dumps(rec))
    code, out, err = run(capsys, "poses", path, "--to", "pix4d", "--crs", "EPSG:32633")
    assert code == 0, err
    row = out.splitlines()[1].split()
    np.testing.assert_allclose(np.array(row[1:4], float), [500000.0, 4982950.4, 100.0], atol=0.1)
    np.testing.assert_allclose(np.array(row[4:7], float), [0, 0, 0], atol=1e-9)


def test_poses_and_points3d_move_together(tmp_path, capsys):
    """poses --params and transform --params on points3D.txt: every pixel stays put."""
    import rotcli.io.poses as rp

    src = _write(tmp_path, "images.txt", COLMAP)
    pts = _write(tmp_path, "points3D.txt",
                 "# 3D point list with one line of data per point:\n"
                 "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
                 "1 12.5 18.0 3.0 255 0 0 0.5 1 0\n2 -3.0 4.0 1.0 0 255 0 0.25 1 1 2 0\n")
    code, out, err = run(capsys, "matrix", "--opk", "3", "-4", "120", "--translation", "5e5",
                         "4.2e6", "300", "--scale", "1.7", "--format", "json")
    params = tmp_path / "fit.json"
    params.write_text(out)
    geo_images, geo_points = tmp_path / "geo_images.txt", tmp_path / "geo_points3D.txt"
    assert run(capsys, "poses", src, "--to", "colmap", "--params", params, "-o", geo_images)[0] == 0
    code, _, err = run(capsys, "transform", pts, "-d", "space", "-c", "2,3,4", "--no-header",
                       "--params", params, "-o", geo_points)
    assert code == 0, err
    assert geo_points.read_text().splitlines()[:2] == pts.read_text().splitlines()[:2]
    assert geo_points.read_text().splitlines()[2].split()[4:] == ["255", "0", "0", "0.5", "1", "0"]

    def pixels(images, points):
        poses = rp.read_poses(images)
        xyz = np.array([ln.split()[1:4] for ln in points.read_text().splitlines()
                        if ln[0] != "#"], float)
        out = []
        for X in xyz:
            x = poses.camera_coordinates(X, "cv")
            out.append(x[:, :2] / x[:, 2:])
        return np.array(out)

    np.testing.assert_allclose(pixels(geo_images, geo_points), pixels(src, pts), atol=1e-9)


def test_csv_options(tmp_path, capsys):
    src = _write(tmp_path, "poses.csv", "name,x,y,z,omega,phi,kappa\nn.jpg,1,2,3,0,0,0\n")
    code, out, err = run(capsys, "poses", src, "--to", "colmap")
    assert code == 0, err
    assert out.splitlines()[3] == "1 0.0 1.0 0.0 0.0 -1.0 2.0 3.0 1 n.jpg"
    code, out, err = run(capsys, "poses", src, "--to", "csv", "--rotation", "quat", "--pose",
                         "w2c", "--camera-axes", "cv", "--position", "translation")
    assert code == 0, err
    assert out.splitlines() == ["name,x,y,z,q0,q1,q2,q3", "n.jpg,-1.0,2.0,3.0,0.0,1.0,0.0,0.0"]
    colmap = _write(tmp_path, "images.txt", COLMAP)
    code, _, err = run(capsys, "poses", colmap, "--to", "pix4d", "--pose", "w2c")
    assert code == 2 and "--pose describes a CSV of poses" in err
    code, _, err = run(capsys, "poses", src, "--to", "csv", "--rotation", "nope")
    assert code == 2 and "unknown rotation form" in err
