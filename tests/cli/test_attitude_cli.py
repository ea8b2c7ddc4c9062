"""`rotcli convert --from ypr|gimbal` and `--to ypr|gimbal` on files (camera attitudes ↔ ΩΦΚ)."""

import numpy as np
import pyproj
import pytest
from click.testing import CliRunner
from scipy.spatial.transform import Rotation as R

from rotcli.cli.main import cli, main

POS = ["--crs", "EPSG:32633", "--position-columns", "lon,lat", "--position-crs", "EPSG:4326"]


def run(args, stdin):
    result = CliRunner().invoke(cli, args, input=stdin)
    return result.exit_code, result.stdout, result.stderr


def table(text):
    lines = text.strip().splitlines()
    return lines[0].split(","), [line.split(",") for line in lines[1:]]


def convergence(lon, lat):
    # Independent of rotcli: pyproj's factors for the UTM 33N projection.
    return pyproj.Proj("EPSG:32633").get_factors(lon, lat).meridian_convergence


def pix4d_opk(yaw, pitch, roll, gamma):
    """Pix4D's C = C_En·C_nb·C_bB written out with scipy (degrees in, ΩΦΚ out)."""
    c_nb = R.from_euler("ZYX", [yaw, pitch, roll], degrees=True).as_matrix()
    c_bB = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])
    # navigation (N, E, D) -> world (E, N, U), then grid north turned by the convergence
    c_En = R.from_euler("z", gamma, degrees=True).as_matrix() @ np.array(
        [[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])
    return R.from_matrix(c_En @ c_nb @ c_bB).as_euler("XYZ", degrees=True)


CAMS = ("name,lon,lat,yaw,pitch,roll,alt\n"
        "C1,15.0,45.0,30,0,0,100\n"
        "C2,18.0,45.0,30,0,0,100\n"
        "C3,12.0,46.5,-75,4,-3,120\n"
        "C4,16.2,44.1,170,-8,6,90\n")


def test_central_meridian_and_convergence():
    code, out, err = run(["convert", "--from", "ypr", "--to", "opk", *POS], CAMS)
    assert code == 0, err
    header, rows = table(out)
    assert header == ["name", "lon", "lat", "omega", "phi", "kappa", "alt"]
    # untouched columns byte for byte
    assert [r[:3] + r[6:] for r in rows] == [line.split(",")[:3] + line.split(",")[6:]
                                               for line in CAMS.strip().splitlines()[1:]]
    opk = np.array([[float(v) for v in r[3:6]] for r in rows])
    np.testing.assert_allclose(opk[0], [0, 0, -30], atol=1e-9)       # on the central meridian
    gamma = convergence(18.0, 45.0)
    assert gamma > 2
    np.testing.assert_allclose(opk[1], [0, 0, gamma - 30], atol=1e-7)  # κ shifts by γ
    for row, src in zip(opk[2:], [(12.0, 46.5, -75, 4, -3), (16.2, 44.1, 170, -8, 6)]):
        lon, lat, *ypr = src
        np.testing.assert_allclose(row, pix4d_opk(*ypr, convergence(lon, lat)), atol=1e-7)


def test_ypr_opk_ypr_and_gimbal_round_trip():
    code, opk_out, err = run(["convert", "--from", "ypr", "--to", "opk", *POS], CAMS)
    assert code == 0, err
    code, back, err = run(["convert", "--from", "opk", "--to", "ypr", *POS], opk_out)
    assert code == 0, err
    _, rows = table(back)
    _, orig = table(CAMS)
    np.testing.assert_allclose([[float(v) for v in r[3:6]] for r in rows],
                               [[float(v) for v in r[3:6]] for r in orig], atol=1e-9)
    code, g, err = run(["convert", "--from", "ypr", "--to", "gimbal"], CAMS)
    assert code == 0, err
    _, grows = table(g)
    # nadir cameras (ypr pitch 0) are gimbal pitch -90; the others are checked through ΩΦΚ below
    np.testing.assert_allclose([[float(v) for v in r[3:6]] for r in grows[:2]],
                               [[30, -90, 0], [30, -90, 0]], atol=1e-12)
    assert "gimbal lock" in err
    code, via_gimbal, err = run(["convert", "--from", "gimbal", "--to", "opk", *POS], g)
    assert code == 0, err
    np.testing.assert_allclose([[float(v) for v in r[3:6]] for r in table(via_gimbal)[1]],
                               [[float(v) for v in r[3:6]] for r in table(opk_out)[1]], atol=1e-9)


def test_ypr_to_quaternion_matches_opk_route():
    code, q_out, err = run(["convert", "--from", "ypr", "--to", "quat", *POS], CAMS)
    assert code == 0, err
    header, rows = table(q_out)
    assert header[3:7] == ["q0", "q1", "q2", "q3"]
    q = np.array([[float(v) for v in r[3:7]] for r in rows])
    expect = R.from_euler("XYZ", pix4d_opk(-75, 4, -3, convergence(12.0, 46.5)),
                          degrees=True).as_quat(scalar_first=True)
    expect *= np.sign(expect[0])
    np.testing.assert_allclose(q[2], expect, atol=1e-9)


def test_projected_position_columns_without_position_crs():
    x, y = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32633", always_xy=True).transform(18.0, 45.0)
    data = f"x,y,yaw,pitch,roll\n{x!r},{y!r},30,0,0\n"
    code, out, err = run(["convert", "--from", "ypr", "--to", "opk", "--crs", "EPSG:32633",
                          "--position-columns", "x,y"], data)
    assert code == 0, err
    kappa = float(table(out)[1][0][4])
    assert kappa == pytest.approx(convergence(18.0, 45.0) - 30, abs=1e-7)


@pytest.mark.parametrize("args, needle", [
    (["convert", "--from", "ypr", "--to", "opk"], "--crs"),
    (["convert", "--from", "ypr", "--to", "opk", "--crs", "EPSG:32633"], "--position-columns"),
    (["convert", "--from", "ypr", "--to", "opk", "--crs", "EPSG:32633", "--position-columns", "lon"],
     "two columns"),
])
def test_usage_errors_exit_2(args, needle, capsys):
    assert main(args) == 2
    assert needle in capsys.readouterr().err


def test_geographic_world_crs_is_a_data_error(capsys, monkeypatch):
    import io
    import sys
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(CAMS.encode())))
    assert main(["convert", "--from", "ypr", "--to", "opk", "--crs", "EPSG:4326",
                 "--position-columns", "lon,lat", "--position-crs", "EPSG:4326"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("rotcli: error: --crs") and len(err.strip().splitlines()) == 1


def run_main(args, stdin, capsys, monkeypatch):
    """Through main(): the exit code and the one-line error as a user sees them."""
    import io
    import sys
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(stdin.encode())))
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_bad_position_names_its_line(capsys, monkeypatch):
    data = CAMS + "C5,nan,45,10,0,0,1\n"
    code, out, err = run_main(["convert", "--from", "ypr", "--to", "opk", *POS], data, capsys,
                              monkeypatch)
    assert code == 1 and err.startswith("rotcli: error: <stdin>:6: camera position")
    code, out, err = run_main(["convert", "--from", "ypr", "--to", "opk", "--skip-invalid", *POS],
                              data, capsys, monkeypatch)
    assert code == 0 and "skipped: <stdin>:6: camera position" in err and "C5" not in out
    assert "skipped 1 invalid row" in err
