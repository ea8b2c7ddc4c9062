"""Degraded PROJ operations (issue 9 item 2): a missing grid is an error unless --allow-ballpark.

Both halves run on every machine, whatever grids it has: each run gets a PROJ
data directory of its own (pyproj.datadir.set_data_dir, PROJ's user-writable
directory moved to an empty one, PROJ_NETWORK=OFF), holding PROJ's proj.db and,
for the "installed" half, an EGM96 grid written here as a small .gtx (PROJ's
database lists egm96_15.gtx as the old name of us_nga_egm96_15.tif).  The grid's
geoid undulation is a known linear function N(lon, lat), so the oracle for the
orthometric height is H = h − N, computed here.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyproj
import pytest

from cliutil import invoke  # noqa: E402  (tests/cli helpers)

ROOT = Path(__file__).resolve().parents[2]
RUN = ("import sys, pyproj.datadir; pyproj.datadir.set_data_dir(sys.argv[1]); "
       "from rotcli.cli.main import main; sys.exit(main(sys.argv[2:]))")
GNSS = "id,lon,lat,h\nA,9.0,45.0,100.0\nB,9.5,45.5,250.5\n"
#: The test grid: 5°E..15°E, 40°N..50°N, one node per degree, N = 40 + 0.1·(lon − 5) + 0.2·(lat − 40).
LON0, LAT0, NODES = 5.0, 40.0, 11


def undulation(lon, lat):
    return 40.0 + 0.1 * (lon - LON0) + 0.2 * (lat - LAT0)


def _proj_db() -> Path:
    for d in pyproj.datadir.get_data_dir().split(os.pathsep):
        if (Path(d) / "proj.db").exists():
            return Path(d) / "proj.db"
    raise AssertionError("no proj.db")


def _write_gtx(path: Path) -> None:
    # NOAA .gtx: lat0, lon0, dlat, dlon (>f8), rows, cols (>i4), rows×cols >f4, south row first
    lat = LAT0 + np.arange(NODES)[:, None]
    lon = LON0 + np.arange(NODES)[None, :]
    grid = undulation(lon, lat).astype(">f4")
    path.write_bytes(struct.pack(">4d2i", LAT0, LON0, 1.0, 1.0, NODES, NODES) + grid.tobytes())


@pytest.fixture
def proj_data(tmp_path):
    def make(with_grid: bool) -> Path:
        d = tmp_path / ("with_grid" if with_grid else "without_grid")
        if d.exists():
            return d
        d.mkdir()
        (d / "proj.db").symlink_to(_proj_db())
        if with_grid:
            _write_gtx(d / "egm96_15.gtx")
        return d
    return make


def rotcli_in(data_dir: Path, *args, tmp_path: Path, stdin: str = GNSS):
    env = dict(os.environ, PROJ_NETWORK="OFF",
               PROJ_USER_WRITABLE_DIRECTORY=str(tmp_path / "user-writable"))
    env.pop("PROJ_DATA", None)
    env.pop("PROJ_LIB", None)
    proc = subprocess.run([sys.executable, "-c", RUN, str(data_dir), *map(str, args)],
                          input=stdin, capture_output=True, text=True, env=env, cwd=ROOT,
                          timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


def rows(out: str) -> np.ndarray:
    return np.array([[float(v) for v in line.split(",")[1:]] for line in out.splitlines()[1:]])


TO_GEOID = ("reproject", "--from-crs", "EPSG:4979", "--to-crs", "EPSG:32632+5773")


def test_missing_geoid_grid_is_an_error_naming_it(proj_data, tmp_path):
    code, out, err = rotcli_in(proj_data(False), *TO_GEOID, tmp_path=tmp_path)
    assert code == 1 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("rotcli: error: ")
    for part in ("us_nga_egm96_15.tif", "not installed", "pyproj sync --file us_nga_egm96_15.tif",
                 "PROJ_NETWORK=ON", "--allow-ballpark", "ballpark"):
        assert part in err, part


def test_allow_ballpark_warns_with_the_operation_used(proj_data, tmp_path):
    code, out, err = rotcli_in(proj_data(False), *TO_GEOID, "--allow-ballpark",
                               tmp_path=tmp_path)
    assert code == 0, err
    warnings = [ln for ln in err.splitlines() if ln.startswith("rotcli: warning:")]
    assert len(warnings) == 1 and "ballpark" in warnings[0]
    assert "us_nga_egm96_15.tif" in warnings[0] and "accuracy unknown" in warnings[0]
    # the ballpark keeps the ellipsoidal heights: exactly what the warning is about
    np.testing.assert_array_equal(rows(out)[:, 2], [100.0, 250.5])


def test_installed_grid_is_used_without_a_word(proj_data, tmp_path):
    data = proj_data(True)
    code, out, err = rotcli_in(data, *TO_GEOID, tmp_path=tmp_path)
    assert code == 0 and err == "", err
    got = rows(out)
    lon, lat, h = np.array([[9.0, 45.0, 100.0], [9.5, 45.5, 250.5]]).T
    np.testing.assert_allclose(got[:, 2], h - undulation(lon, lat), rtol=0, atol=1e-4)
    e, n = pyproj.Proj("EPSG:32632")(lon, lat)
    np.testing.assert_allclose(got[:, :2], np.column_stack([e, n]), rtol=0, atol=1e-6)
    # --show-operation names it, with its accuracy
    code, _, err = rotcli_in(data, *TO_GEOID, "--show-operation", tmp_path=tmp_path)
    assert code == 0
    assert err == ("rotcli: operation: 'WGS 84' -> 'WGS 84 / UTM zone 32N + EGM96 height': "
                   "'axis order change (2D) + WGS 84 to EGM96 height (1) + UTM zone 32N' "
                   "(accuracy 1 m)\n")


def test_enu_from_a_compound_crs_needs_the_grid_too(proj_data, tmp_path):
    pts = "e,n,h\n500000.0,4982950.4,58.6\n"
    args = ("enu", "--from-crs", "EPSG:32632+5773", "--origin", "9", "45", "0")
    code, out, err = rotcli_in(proj_data(False), *args, tmp_path=tmp_path, stdin=pts)
    assert code == 1 and out == "" and "us_nga_egm96_15.tif" in err and "--allow-ballpark" in err
    code, out, err = rotcli_in(proj_data(True), *args, tmp_path=tmp_path, stdin=pts)
    assert code == 0 and err == "", err
    # H 58.6 + N(9, 45) = 41.4 -> h = 100 above the ellipsoid at the origin's foot point
    enu = [float(v) for v in out.splitlines()[1].split(",")]
    np.testing.assert_allclose(enu, [0.0, 0.0, 100.0], rtol=0, atol=2e-3)


def test_show_operation_in_process_and_version_lines():
    res = invoke("reproject", "--from-crs", "EPSG:4326", "--to-crs", "EPSG:32633", "-c", "lon,lat",
                 "--show-operation", input="lon,lat\n15,45\n")
    assert res.exit_code == 0
    assert res.stderr == ("rotcli: operation: 'WGS 84' -> 'WGS 84 / UTM zone 33N': "
                          "'axis order change (2D) + UTM zone 33N' (accuracy 0 m)\n")
    import platform

    res = invoke("--version")
    lines = res.stdout.splitlines()
    assert lines[0].startswith("rotcli ")
    assert f"Python {platform.python_version()}" in lines
    assert f"numpy {np.__version__}" in lines
    assert f"pyproj {pyproj.__version__}" in lines
    assert any(ln.startswith(f"PROJ {pyproj.proj_version_str} (data ") for ln in lines)
    assert invoke("reproject", "--version").stdout == res.stdout


def test_poses_written_in_a_compound_crs_need_the_grid(proj_data, tmp_path):
    import json

    # an OpenSfM camera 100 m above (9°E, 45°N, h 0): its centre is written in --crs
    rec = [{"cameras": {}, "reference_lla": {"longitude": 9.0, "latitude": 45.0, "altitude": 0.0},
            "shots": {"a.jpg": {"camera": "c", "rotation": [np.pi, 0, 0],
                                "translation": [0, 0, 100.0]}}}]
    path = tmp_path / "reconstruction.json"
    path.write_text(json.dumps(rec))
    args = ("poses", path, "--to", "pix4d", "--crs", "EPSG:32632+5773")
    code, out, err = rotcli_in(proj_data(False), *args, tmp_path=tmp_path, stdin="")
    assert code == 1 and "us_nga_egm96_15.tif" in err and "--allow-ballpark" in err, err
    code, out, err = rotcli_in(proj_data(False), *args, "--allow-ballpark", tmp_path=tmp_path,
                               stdin="")
    assert code == 0 and "warning:" in err and "ballpark" in err, err
    assert float(out.splitlines()[1].split()[3]) == pytest.approx(100.0, abs=1e-6)
    code, out, err = rotcli_in(proj_data(True), *args, tmp_path=tmp_path, stdin="")
    assert code == 0 and err == "", err
    assert float(out.splitlines()[1].split()[3]) == pytest.approx(100.0 - undulation(9.0, 45.0),
                                                                   abs=1e-3)
