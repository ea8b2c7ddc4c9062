"""Positions outside a CRS's area of use are warned about once per file (issue 9 item 3).

The oracle for "outside" is the EPSG area of use itself (pyproj's CRS.area_of_use) and
pyproj's own inverse projection of the points, never rotcli's output.
"""

from __future__ import annotations

import numpy as np
import pyproj

from cliutil import invoke  # noqa: E402  (tests/cli helpers)


def warnings_of(res) -> list[str]:
    return [ln for ln in res.stderr.splitlines() if ln.startswith("rotcli: warning:")]


def test_swapped_lat_lon_to_utm_is_warned_once_with_count_and_first_line(tmp_path):
    good = [(9.19, 45.46), (8.5, 46.0)]
    lines = ["# survey", "lon,lat"] + [f"{a},{b}" for a, b in good]
    lines += ["45.46,9.19", "46.0,8.5", "45.1,9.0"]   # lat, lon swapped: 45°E is not in zone 32
    src = tmp_path / "ll.csv"
    src.write_text("\n".join(lines) + "\n")
    res = invoke("reproject", src, "--from-crs", "EPSG:4326", "--to-crs", "EPSG:32632")
    assert res.exit_code == 0, res.output
    area = pyproj.CRS("EPSG:32632").area_of_use
    assert (area.west, area.east) == (6.0, 12.0)
    assert warnings_of(res) == [
        f"rotcli: warning: {src}:5: outside the area of use of --to-crs 'WGS 84 / UTM zone 32N' "
        "(6°E..12°E, 0°N..84°N): coordinates of another CRS, or x and y swapped? "
        "(3 rows, this the first)"]
    assert len(res.stdout.splitlines()) == len(lines)   # warned, still written


def test_utm_metres_given_as_lon_lat_and_lon_lat_given_as_utm(tmp_path):
    # lon/lat read in a UTM CRS: a few metres from the false origin, far west of zone 33
    src = tmp_path / "p.csv"
    src.write_text("x,y\n15.2,45.1\n")
    res = invoke("reproject", src, "--from-crs", "EPSG:32633", "--to-crs", "EPSG:4326")
    assert res.exit_code == 0, res.output
    lon, lat = pyproj.Proj("EPSG:32633")(15.2, 45.1, inverse=True)
    assert lon < 12.0   # the independent reason: pyproj puts the point outside 12°E..18°E
    (w,) = warnings_of(res)
    assert f"{src}:2: outside the area of use of --from-crs 'WGS 84 / UTM zone 33N'" in w
    assert w.endswith("(1 row, this the first)")


def test_points_inside_both_areas_draw_nothing(tmp_path):
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(12.5, 17.5, 500), rng.uniform(40, 50, 500)])
    src = tmp_path / "in.csv"
    src.write_text("lon,lat\n" + "".join(f"{a!r},{b!r}\n" for a, b in pts.tolist()))
    res = invoke("reproject", src, "--from-crs", "EPSG:4326", "--to-crs", "EPSG:32633")
    assert res.exit_code == 0 and res.stderr == ""
    # a CRS without an area of use (a PROJ string) is never "outside"
    res = invoke("reproject", src, "--from-crs", "EPSG:4326", "--to-crs",
                 "+proj=utm +zone=40 +datum=WGS84")
    assert res.exit_code == 0 and res.stderr == ""


def test_camera_positions_outside_the_world_crs(tmp_path):
    cams = tmp_path / "cams.csv"
    cams.write_text("yaw,pitch,roll,lon,lat\n30,0,0,18.55,54.53\n30,0,0,54.53,18.55\n"
                    "31,0,0,54.6,18.6\n")
    res = invoke("convert", cams, "--from", "ypr", "--to", "opk", "--crs", "EPSG:32634",
                 "--position-columns", "lon,lat", "--position-crs", "EPSG:4326")
    assert res.exit_code == 0, res.output
    assert warnings_of(res) == [
        f"rotcli: warning: {cams}:3: outside the area of use of --crs 'WGS 84 / UTM zone 34N' "
        "(18°E..24°E, 0°N..84°N): coordinates of another CRS, or x and y swapped? "
        "(2 rows, this the first)"]
    # positions in --crs itself: lon/lat read as metres
    cams.write_text("yaw,pitch,roll,x,y\n30,0,0,18.55,54.53\n30,0,0,500000,6000000\n")
    res = invoke("convert", cams, "--from", "ypr", "--to", "opk", "--crs", "EPSG:32634",
                 "--position-columns", "x,y")
    assert res.exit_code == 0, res.output
    (w,) = warnings_of(res)
    assert f"{cams}:2: outside the area of use of --crs" in w and "(1 row, this the first)" in w
