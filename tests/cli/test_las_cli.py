"""LAS/LAZ through ``rotcli transform``, ``reproject`` and ``enu``: checked point by point
with laspy, against scipy and pyproj called directly."""

from __future__ import annotations

import sys

import numpy as np
import pytest

laspy = pytest.importorskip("laspy")
pytest.importorskip("lazrs")

from pyproj import CRS, Transformer  # noqa: E402
from scipy.spatial.transform import Rotation as SciRot  # noqa: E402

from cliutil import invoke, run  # noqa: E402
from tests.lasutil import make_las, xyz  # noqa: E402


def test_transform_laz_point_by_point(tmp_path):
    src = make_las(tmp_path / "tile.laz")
    out = tmp_path / "grid.laz"
    res = invoke("transform", src, "--opk", 1.2, -0.7, 35.5, "--translation", 10, -20, 5,
                 "-o", out)
    assert res.exit_code == 0, res.stderr
    a, b = laspy.read(src), laspy.read(out)
    m = SciRot.from_euler("XYZ", [1.2, -0.7, 35.5], degrees=True).as_matrix()
    want = xyz(a) @ m.T + [10, -20, 5]
    err = np.abs(xyz(b) - want).max()
    assert err <= 0.0005 + 1e-9
    assert f"tile.laz: 500 points, largest quantisation error {err:.3g} m" in res.stderr
    assert np.array_equal(a.intensity, b.intensity) and np.array_equal(a.refl, b.refl)
    assert b.header.parse_crs().to_epsg() == 32633   # transform keeps the CRS record


def test_format_option_and_las_scale(tmp_path):
    src = make_las(tmp_path / "tile.las")
    data = tmp_path / "tile.bin"
    data.write_bytes(src.read_bytes())
    res = invoke("transform", data, "--format", "las", "--opk", 0, 0, 0, "--las-scale",
                 0.01, 0.01, 0.01, "--las-offset", 500000, 4200000, 0, "-o", tmp_path / "o.bin")
    assert res.exit_code == 0, res.stderr
    b = laspy.read(tmp_path / "o.bin")
    assert tuple(b.header.scales) == (0.01,) * 3 and tuple(b.header.offsets)[0] == 500000
    assert np.abs(xyz(b) - xyz(laspy.read(src))).max() <= 0.005 + 1e-9


@pytest.mark.parametrize("version,pf", [("1.2", 3), ("1.4", 6)])
def test_reproject_updates_the_crs_record(tmp_path, version, pf):
    src = make_las(tmp_path / "utm.laz", version=version, point_format=pf)
    out = tmp_path / "etrs.laz"
    res = invoke("reproject", src, "--from-crs", "EPSG:32633", "--to-crs", "EPSG:3035",
                 "-o", out)
    assert res.exit_code == 0, res.stderr
    a, b = laspy.read(src), laspy.read(out)
    t = Transformer.from_crs("EPSG:32633", "EPSG:3035", always_xy=True)
    x, y, z = t.transform(*xyz(a).T)
    assert np.abs(xyz(b) - np.c_[x, y, z]).max() <= 0.0005 + 1e-9
    assert b.header.parse_crs() == CRS("EPSG:3035")
    kinds = {type(v).__name__ for v in b.header.vlrs}
    if pf >= 6:
        assert "WktCoordinateSystemVlr" in kinds and "GeoKeyDirectoryVlr" not in kinds
    else:
        assert "GeoKeyDirectoryVlr" in kinds and "WktCoordinateSystemVlr" not in kinds
    assert sum(v.user_id == "LASF_Projection" and v.record_id in (2112, 34735)
               for v in b.header.vlrs) == 1


def test_enu_drops_the_crs_record_and_inverse_restores(tmp_path):
    src = make_las(tmp_path / "ll.las", origin=(15.0, 52.0, 100.0), size=0.01,
                   scales=(1e-8, 1e-8, 0.001), offsets=(15.0, 52.0, 0.0), crs="EPSG:4979")
    enu = tmp_path / "enu.las"
    res = invoke("enu", src, "--origin", 15.005, 52.005, 120, "--las-scale", 0.001, 0.001,
                 0.001, "-o", enu)
    assert res.exit_code == 0, res.stderr
    b = laspy.read(enu)
    assert b.header.parse_crs() is None
    assert not [v for v in b.header.vlrs if v.user_id == "LASF_Projection"]
    assert np.abs(xyz(b)).max() < 1000    # metres around the origin
    back = tmp_path / "back.las"
    res = invoke("enu", enu, "--origin", 15.005, 52.005, 120, "--inverse", "--las-scale",
                 1e-8, 1e-8, 0.001, "-o", back)
    assert res.exit_code == 0, res.stderr
    c = laspy.read(back)
    assert c.header.parse_crs() == CRS("EPSG:4979")
    assert np.abs(xyz(c)[:, :2] - xyz(laspy.read(src))[:, :2]).max() < 1e-7


@pytest.mark.parametrize("args,message", [
    (("--precision", 3), "--precision does not apply to LAS/LAZ files"),
    (("-c", "x,y,z"), "-c/--columns does not apply to LAS/LAZ files"),
])
def test_text_options_refused_for_las(tmp_path, args, message):
    src = make_las(tmp_path / "t.las", n=5)
    res = invoke("transform", src, "--opk", 0, 0, 1, *args, "-o", tmp_path / "o.las")
    assert res.exit_code == 2 and message in res.stderr


def test_las_options_refused_for_text(tmp_path):
    (tmp_path / "p.csv").write_text("x,y,z\n1,2,3\n")
    res = invoke("transform", tmp_path / "p.csv", "--opk", 0, 0, 1, "--las-scale", 1, 1, 1)
    assert res.exit_code == 2 and "--las-scale applies to LAS/LAZ files only" in res.stderr


def test_las_to_stdout_is_an_error(tmp_path, capsys):
    src = make_las(tmp_path / "t.las", n=5)
    code, out, err = run(capsys, "transform", src, "--opk", 0, 0, 1)
    assert code == 1 and out == ""
    assert err == f"rotcli: error: {src}: LAS/LAZ output needs a file name (-o FILE.laz or " \
                  "--out-dir)\n"


def test_corrupt_laz_one_line_nothing_written(tmp_path, capsys):
    src = make_las(tmp_path / "t.laz", n=3000)
    src.write_bytes(src.read_bytes()[:4000])
    code, out, err = run(capsys, "transform", src, "--opk", 0, 0, 1, "-o", tmp_path / "o.laz")
    assert code == 1 and err.count("\n") == 1
    assert err.startswith(f"rotcli: error: {src}: not a readable LAS/LAZ file: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.laz"]


def test_overflow_names_the_point(tmp_path, capsys):
    src = make_las(tmp_path / "t.las", n=5)
    code, _, err = run(capsys, "transform", src, "--opk", 0, 0, 0, "--translation", 3e6, 0, 0,
                       "--las-offset", 500000, 4200000, 0, "-o", tmp_path / "o.las")
    assert code == 1
    assert err.startswith(f"rotcli: error: {src}: point 1: x = 35")
    assert "does not fit the 32-bit integers of LAS with scale 0.001 and offset 500000.0" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.las"]


def test_without_laspy_one_line_saying_what_to_install(tmp_path, capsys, monkeypatch):
    src = make_las(tmp_path / "t.las", n=5)
    monkeypatch.setitem(sys.modules, "laspy", None)
    code, _, err = run(capsys, "transform", src, "--opk", 0, 0, 1, "-o", tmp_path / "o.las")
    assert code == 1
    assert err == "rotcli: error: LAS/LAZ files need laspy with the lazrs backend: " \
                  "pip install 'rotcli[las]'\n"


def test_real_process_on_a_laz(tmp_path):
    import os
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    src = make_las(tmp_path / "t.laz", n=300)
    out = tmp_path / "o.laz"
    res = subprocess.run([sys.executable, "-m", "rotcli", "transform", str(src), "--opk", "0",
                          "0", "90", "-o", str(out)], capture_output=True, text=True,
                         timeout=120, env=env)
    assert res.returncode == 0, res.stderr
    a, b = laspy.read(src), laspy.read(out)
    assert np.array_equal(xyz(b), np.c_[-xyz(a)[:, 1], xyz(a)[:, 0], xyz(a)[:, 2]])
    assert "offset re-chosen" in res.stderr and "largest quantisation error 0 m" in res.stderr


def test_reproject_reads_the_files_crs_record_when_from_crs_is_not_given(tmp_path, capsys):
    src = make_las(tmp_path / "utm.laz", n=50)          # its record: EPSG:32633
    code, _, err = run(capsys, "reproject", src, "--to-crs", "EPSG:3035", "-o", tmp_path / "a.laz")
    assert code == 0, err
    code, _, err = run(capsys, "reproject", src, "--from-crs", "EPSG:32633", "--to-crs",
                       "EPSG:3035", "-o", tmp_path / "b.laz")
    assert code == 0 and "warning" not in err
    a, b = laspy.read(tmp_path / "a.laz"), laspy.read(tmp_path / "b.laz")
    assert np.array_equal(a.points.array, b.points.array)
    code, _, err = run(capsys, "reproject", src, "--from-crs", "EPSG:32634", "--to-crs",
                       "EPSG:3035", "-o", tmp_path / "c.laz")
    assert code == 0
    assert f"rotcli: warning: {src}: its CRS record is 'WGS 84 / UTM zone 33N', not " \
           "--from-crs 'WGS 84 / UTM zone 34N'; the points are read in --from-crs" in err
    bare = make_las(tmp_path / "bare.las", n=5, crs=None)
    code, _, err = run(capsys, "reproject", bare, "--to-crs", "EPSG:3035", "-o", tmp_path / "d.las")
    assert code == 1 and err == f"rotcli: error: {bare}: the file has no CRS record: give " \
                                "--from-crs\n"
    (tmp_path / "p.csv").write_text("x,y,z\n1,2,3\n")
    res = invoke("reproject", tmp_path / "p.csv", "--to-crs", "EPSG:3035")
    assert res.exit_code == 2 and "give --from-crs" in res.stderr
