"""``--helmert``, ``--proj`` and ``--format proj`` at the command line.

Oracles: PROJ itself (pyproj's ``Transformer.from_pipeline``; ``cct`` where it
is installed) and the published test values of PROJ's gie files and EPSG GN 7-2.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from cliutil import invoke, run  # noqa: E402  (tests/cli helpers)

pyproj = pytest.importorskip("pyproj")

ITRF = ("+proj=helmert +convention=position_vector +x=0.0127 +dx=-0.0029 +rx=-0.00039 "
        "+drx=-0.00011 +y=0.0065 +dy=-0.0002 +ry=0.00080 +dry=-0.00019 +z=-0.0209 "
        "+dz=-0.0006 +rz=-0.00114 +drz=0.00007 +s=0.00195 +ds=0.00001 +t_epoch=1988.0")
ITRF_CLI = ["--helmert", "0.0127", "0.0065", "-0.0209", "-0.00039", "0.00080", "-0.00114",
            "0.00195", "--rates", "-0.0029", "-0.0002", "-0.0006", "-0.00011", "-0.00019",
            "0.00007", "0.00001", "--reference-epoch", "1988", "--convention",
            "position-vector", "--small-angle"]
P = [3370658.378, 711877.314, 5349787.086]


def numbers(text, cols=slice(1, 4)):
    return np.array([[float(v) for v in ln.split(",")[cols]] for ln in text.splitlines()[1:]])


def test_epsg_wgs72_to_wgs84_both_conventions():
    out = []
    for conv, rz in (("position-vector", "0.554"), ("coordinate-frame", "-0.554")):
        res = invoke("transform", "-", "--helmert", 0, 0, 4.5, 0, 0, rz, 0.219,
                     "--convention", conv, input="x,y,z\n3657660.66,255768.55,5201382.11\n")
        assert res.exit_code == 0, res.output
        out.append(numbers(res.stdout, slice(0, 3))[0])
    assert np.array_equal(out[0], out[1])
    assert np.max(np.abs(out[0] - [3657660.78, 255778.43, 5201387.75])) <= 0.01


def test_units_of_helmert_rotations():
    pts = "x,y,z\n3657660.66,255768.55,5201382.11\n"
    sec = invoke("transform", "-", "--helmert", 0, 0, 4.5, 0, 0, 0.554, 0.219,
                 "--convention", "position-vector", input=pts).stdout
    mgon = invoke("transform", "-", "--helmert", 0, 0, 4.5, 0, 0, 0.554 / 3.24, 0.219,
                  "--convention", "position-vector", "--units", "mgon", input=pts).stdout
    assert np.allclose(numbers(sec, slice(0, 3)), numbers(mgon, slice(0, 3)), atol=1e-9)


def test_epoch_column_per_point_equals_pyproj(tmp_path):
    f = tmp_path / "e.csv"
    f.write_text("id,x,y,z,epoch\n" + "".join(
        f"P{i},{P[0]},{P[1]},{P[2]},{t}\n" for i, t in enumerate((2017.0, 2018.0, 1995.5))))
    res = invoke("transform", f, *ITRF_CLI, "--epoch-column", "epoch")
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert [ln.split(",")[-1] for ln in lines[1:]] == ["2017.0", "2018.0", "1995.5"]
    t = pyproj.Transformer.from_pipeline(ITRF)
    for line in lines[1:]:
        epoch = float(line.split(",")[-1])
        want = t.transform(*P, epoch)[:3]
        assert np.max(np.abs(np.array(line.split(",")[1:4], float) - want)) <= 1e-8
    # PROJ's published values (gie: 0.03 mm at 2017.0, 0.1 mm at 2018.0)
    got = numbers(res.stdout)
    assert np.max(np.abs(got[0] - [3370658.18890, 711877.42370, 5349787.12430])) <= 0.03e-3
    assert np.max(np.abs(got[1] - [3370658.18087, 711877.42750, 5349787.12648])) <= 0.1e-3


def test_missing_epoch_is_an_error(tmp_path, capfd):
    f = tmp_path / "e.csv"
    f.write_text(f"id,x,y,z,epoch\nA,{P[0]},{P[1]},{P[2]},2017.0\nB,{P[0]},{P[1]},{P[2]},\n")
    out = tmp_path / "out.csv"
    code, _, err = run(capfd, "transform", f, *ITRF_CLI, "--epoch-column", "epoch", "-o", out)
    assert code == 1 and "e.csv:3" in err and "epoch" in err and not out.exists()
    code, _, err = run(capfd, "transform", f, *ITRF_CLI)
    assert code == 2 and "--epoch" in err


def test_fixed_epoch_and_format_proj_agree(tmp_path):
    res = invoke("transform", "-", *ITRF_CLI, "--epoch", "2018", input=f"x,y,z\n{P[0]},{P[1]},{P[2]}\n")
    got = numbers(res.stdout, slice(0, 3))[0]
    text = invoke("matrix", *ITRF_CLI, "--epoch", "2018", "--format", "proj").stdout.strip()
    assert "+t_epoch" not in text   # the 7 parameters at 2018
    want = pyproj.Transformer.from_pipeline(text).transform(*P)
    assert np.max(np.abs(got - want)) <= 1e-8
    full = invoke("matrix", *ITRF_CLI, "--format", "proj").stdout.strip()
    assert "+t_epoch=1988" in full
    assert np.max(np.abs(np.array(pyproj.Transformer.from_pipeline(full).transform(
        *P, 2018.0)[:3]) - got)) <= 1e-8


def test_proj_option_is_strict(capfd):
    code, _, err = run(capfd, "matrix", "--proj", "+proj=helmert +x=abc")
    assert code == 1 and err == "rotcli: error: --proj: +x=abc: cannot parse 'abc' as a number\n"
    code, _, err = run(capfd, "matrix", "--proj", "+proj=helmert +x=1", "--convention",
                       "position-vector")
    assert code == 2
    code, _, err = run(capfd, "matrix", "--opk", "1", "2", "3", "--helmert", *["0"] * 7,
                       "--convention", "position-vector")
    assert code == 2 and "only one" in err


def test_molodensky_badekas_cli():
    res = invoke("transform", "-", "--helmert", -270.933, 115.599, -360.226, -5.266, -1.238,
                 2.381, -5.109, "--convention", "coordinate-frame", "--small-angle", "--pivot",
                 2464351.59, -5783466.61, 974809.81,
                 input="x,y,z\n2550408.96,-5749912.26,1054891.11\n")
    got = numbers(res.stdout, slice(0, 3))[0]
    assert np.max(np.abs(got - [2550138.45, -5749799.87, 1054530.82])) <= 0.01
    back = invoke("transform", "-", "--helmert", -270.933, 115.599, -360.226, -5.266, -1.238,
                  2.381, -5.109, "--convention", "coordinate-frame", "--small-angle", "--pivot",
                  2464351.59, -5783466.61, 974809.81, "--inverse",
                  input="x,y,z\n" + ",".join(repr(float(v)) for v in got) + "\n")
    assert np.max(np.abs(numbers(back.stdout, slice(0, 3))[0]
                         - [2550408.96, -5749912.26, 1054891.11])) <= 1e-3


@pytest.mark.parametrize("orientation", [["--opk", "1.2", "-0.7", "35.5"],
                                         ["--quat", "0.5", "0.5", "0.5", "0.5"],
                                         ["--helmert", "10", "-5", "3", "2.5", "-1", "4", "12",
                                          "--convention", "coordinate-frame"]])
def test_format_proj_round_trip_through_pyproj(orientation):
    """rotcli -> PROJ string -> pyproj from_pipeline gives rotcli's numbers."""
    pts = np.array([[4e6, 3e5, 4.9e6], [-120.5, 33.25, 7.0]])
    text = invoke("matrix", *orientation, "--format", "proj").stdout.strip()
    assert invoke("convert", *orientation, "--format", "proj").stdout.strip() == text
    body = "x,y,z\n" + "".join(",".join(repr(float(v)) for v in p) + "\n" for p in pts)
    ours = numbers(invoke("transform", "-", *orientation, input=body).stdout, slice(0, 3))
    t = pyproj.Transformer.from_pipeline(text)
    theirs = np.column_stack(t.transform(pts[:, 0], pts[:, 1], pts[:, 2]))
    assert np.max(np.abs(ours - theirs)) <= 1e-7
    again = numbers(invoke("transform", "-", "--proj", text, input=body).stdout, slice(0, 3))
    assert np.max(np.abs(again - ours)) <= 1e-7


@pytest.mark.skipif(shutil.which("cct") is None, reason="PROJ's cct is not installed")
def test_cct_gives_rotcli_numbers():
    text = invoke("matrix", *ITRF_CLI, "--format", "proj").stdout.strip()
    cct = subprocess.run(["cct", "-d", "10", *text.split()], input=f"{P[0]} {P[1]} {P[2]} 2017.5\n",
                         capture_output=True, text=True, check=True).stdout.split()
    res = invoke("transform", "-", *ITRF_CLI, "--epoch", "2017.5",
                 input=f"x,y,z\n{P[0]},{P[1]},{P[2]}\n")
    assert np.max(np.abs(numbers(res.stdout, slice(0, 3))[0] - np.array(cct[:3], float))) <= 1e-7


def test_small_angle_has_no_parameter_file(capfd):
    code, out, err = run(capfd, "matrix", "--helmert", 0, 0, 4.5, 0, 0, 0.554, 0.219,
                         "--convention", "position-vector", "--small-angle", "--format", "json")
    assert code == 1 and out == "" and "not a rotation" in err
    code, out, _ = run(capfd, "matrix", "--helmert", 0, 0, 4.5, 0, 0, 0.554, 0.219,
                       "--convention", "position-vector", "--small-angle")
    m = np.array([ln.split() for ln in out.splitlines()], float)
    r = 0.554 / 206264.80624709636
    assert code == 0 and np.allclose(m, [[1, -r, 0], [r, 1, 0], [0, 0, 1]], atol=1e-17)


def test_plane_translation_takes_two_numbers(capfd):
    pts = "e,n\n10,0\n0,10\n"
    two = invoke("transform", "-", "--angle", "90", "--translation", "100", "-200", input=pts)
    three = invoke("transform", "-", "--angle", "90", "--translation", "100", "-200", "0",
                   input=pts)
    assert two.exit_code == 0 and two.stdout == three.stdout == "e,n\n100.0,-190.0\n90.0,-200.0\n"
    code, _, err = run(capfd, "transform", "-", "--opk", "0", "0", "90", "--translation", "1",
                       "2")
    assert code == 2 and "TX TY TZ" in err
    code, _, err = run(capfd, "transform", "-", "--angle", "90", "--translation", "1")
    assert code == 2
