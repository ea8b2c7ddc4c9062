"""Every form of the registry through ``rotcli convert`` (file and single value),
against scipy; options that do nothing refused; only rotcli's warnings shown.

A new form is tested here by adding it to the registry and its scipy oracle to ORACLE.
"""

import math
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot

from rotcli.math import euler, forms

from cliutil import invoke, run  # noqa: E402  (tests/cli helpers)

RANDOM = SciRot.random(30, random_state=11)
NAMES = [n for n, f in forms.FORMS.items() if not f.planar] + [
    "euler:ZYX", "euler:xzx", "euler:YXY", "euler:zyx", "euler:ros-rpy", "euler:aerospace"]


def oracle(form: str, values: np.ndarray) -> np.ndarray:
    """Matrices of rows of ``form`` (degrees; rotvec radians) built by scipy alone."""
    if form == "opk":
        return SciRot.from_euler("XYZ", values, degrees=True).as_matrix()
    if form == "quat":
        return SciRot.from_quat(values, scalar_first=True).as_matrix()
    if form == "axis-angle":
        return SciRot.from_rotvec(values[:, :3] * np.radians(values[:, 3:])).as_matrix()
    if form == "matrix":
        return values.reshape(-1, 3, 3)
    if form == "rotvec":
        return SciRot.from_rotvec(values).as_matrix()
    seq = {"euler:ros-rpy": "xyz", "euler:aerospace": "ZYX"}.get(form, form[6:])
    return SciRot.from_euler(seq, values, degrees=True).as_matrix()


def table(text):
    lines = text.strip().splitlines()
    return lines[0].split(","), np.array([[float(v) for v in line.split(",")[1:]]
                                          for line in lines[1:]])


@pytest.mark.parametrize("form", NAMES)
def test_file_to_every_form_and_back(tmp_path, form):
    opk = RANDOM.as_euler("XYZ", degrees=True)
    src = tmp_path / "opk.csv"
    src.write_text("id,omega,phi,kappa\n" + "".join(
        f"P{i},{o!r},{p!r},{k!r}\n" for i, (o, p, k) in enumerate(opk.tolist())))
    out = invoke("convert", src, "--from", "opk", "--to", form)
    assert out.exit_code == 0 and out.stderr == "", out.stderr
    header, values = table(out.stdout)
    assert header[1:] == list(forms.get_form(form).names())
    np.testing.assert_allclose(oracle(form, values), RANDOM.as_matrix(), rtol=0, atol=1e-13)
    mid = tmp_path / "mid.csv"
    mid.write_text(out.stdout)
    back = invoke("convert", mid, "--from", form, "--to", "opk")
    assert back.exit_code == 0, back.stderr
    np.testing.assert_allclose(table(back.stdout)[1], opk, rtol=0, atol=1e-10)


@pytest.mark.parametrize("form", NAMES)
def test_single_value_matches_the_file_row(tmp_path, form):
    values = forms.get_form(form).encode(RANDOM.as_matrix()[:1])[0][0]
    flag = ["--euler", form[6:]] if form.startswith("euler:") else [f"--{form}"]
    single = invoke("convert", *flag, *map(repr, values.tolist()), "--to", "quat")
    assert single.exit_code == 0, single.stderr
    q = np.array([float(v) for v in single.stdout.split()])
    want = RANDOM[0].as_quat(scalar_first=True)
    np.testing.assert_allclose(q * np.sign(q[0]), want * np.sign(want[0]), rtol=0, atol=1e-14)


def test_rotvec_columns_are_radians_unless_told():
    out = invoke("convert", "--opk", "0", "0", "90", "--to", "rotvec")
    np.testing.assert_allclose([float(v) for v in out.stdout.split()], [0, 0, math.pi / 2],
                               atol=1e-15)
    out = invoke("convert", "--opk", "0", "0", "90", "--to", "rotvec", "--out-units", "deg")
    np.testing.assert_allclose([float(v) for v in out.stdout.split()], [0, 0, 90], atol=1e-12)
    out = invoke("convert", "--rotvec", "0", "0", "1.5707963267948966", "--to", "opk")
    np.testing.assert_allclose([float(v) for v in out.stdout.split()], [0, 0, 90], atol=1e-12)


def test_euler_lock_warns_when_written_with_its_line(tmp_path):
    src = tmp_path / "e.csv"
    src.write_text("a1,a2,a3\n10,20,30\n10,90,5\n")
    out = invoke("convert", src, "--from", "euler:XYZ", "--to", "euler:XYZ")
    assert out.exit_code == 0
    rows = table("h\n" + "\n".join("x," + line for line in out.stdout.splitlines()[1:]))[1]
    np.testing.assert_allclose(rows, [[10, 20, 30], [15, 90, 0]], atol=1e-12)
    assert out.stderr.startswith(f"rotcli: warning: {src}:3: gimbal lock")
    assert out.stderr.count("\n") == 1
    out = invoke("convert", src, "--from", "euler:XYZ", "--to", "quat")   # read: no warning
    assert out.exit_code == 0 and out.stderr == ""


@pytest.mark.parametrize("args, flag", [
    (["transform", "--opk", "1", "2", "3", "--out-units", "gon"], "--out-units"),
    (["transform", "--opk", "1", "2", "3", "--scalar-last"], "--scalar-last"),
    (["transform", "--quat", "1", "0", "0", "0", "--units", "gon"], "--units"),
    (["transform", "--opk", "1", "2", "3", "--orthonormalize"], "--orthonormalize"),
    (["transform", "--params", "p.json", "--units", "rad"], "--units"),
    (["matrix", "--opk", "1", "2", "3", "--normalize"], "--normalize"),
    (["matrix", "--opk", "1", "2", "3", "--scale", "2"], "--scale"),
    (["matrix", "--opk", "1", "2", "3", "--format", "json", "--precision", "3"], "--precision"),
    (["convert", "--opk", "1", "2", "3", "--to", "matrix", "--out-units", "gon"], "--out-units"),
    (["convert", "--matrix", *"100010001", "--to", "quat", "--units", "gon"], "--units"),
    (["convert", "--opk", "1", "2", "3", "--to", "quat", "--keep"], "--keep"),
    (["convert", "--opk", "1", "2", "3", "--to", "quat", "-c", "a,b,c"], "--columns"),
    (["convert", "--opk", "1", "2", "3", "--crs", "EPSG:32633"], "--crs"),
    (["convert", "f.csv", "--from", "quat", "--to", "matrix", "--units", "gon"], "--units"),
    (["convert", "f.csv", "--from", "opk", "--to", "quat", "--crs", "EPSG:32633"], "--crs"),
])
def test_options_that_do_nothing_are_refused(capsys, args, flag):
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    assert f"{flag} does nothing here" in err and "Traceback" not in err


@pytest.mark.parametrize("args", [
    ["transform", "--opk", "1", "2", "3", "--units", "gon"],
    ["transform", "--quat", "1", "0", "0", "0", "--scalar-last", "--normalize"],
    ["matrix", "--opk", "1", "2", "3", "--format", "json", "--translation", "1", "2", "3",
     "--out-units", "gon"],
    ["convert", "--quat", "1", "0", "0", "0", "--to", "opk", "--units", "gon"],
    ["convert", "--opk", "1", "2", "3", "--to", "quat", "--scalar-last"],
])
def test_options_that_act_are_accepted(args):
    result = invoke(*args, input="x,y,z\n1,2,3\n")
    assert result.exit_code == 0, result.stderr


@pytest.mark.parametrize("args, says", [
    (["convert", "--quat", "1", "0", "0", "0", "0.5"], "--quat takes 4 numbers"),
    (["convert", "--opk", "1", "2", "3", "4", "--to", "quat"], "--opk takes 3 numbers"),
    (["transform", "--opk", "1", "2", "3", "4"], "--opk takes 3 numbers"),
    (["convert", "--rotvec", "1", "2", "3", "4.5"], "--rotvec takes 3 numbers"),
    (["convert", "--quat", "1", "0", "0", "0", "-0.5"], "--quat takes 4 numbers"),
    (["matrix", "--opk", "1", "2", "3", "4"], "--opk takes 3 numbers"),
    (["convert", "--euler", "ZYX", "1", "2", "3", "-4", "--to", "quat"],
     "--euler takes SEQ and 3 numbers"),
])
def test_one_number_too_many_says_how_many(capsys, args, says):
    code, out, err = run(capsys, *args)
    assert code == 2 and says in err and "needs --from" not in err


def test_only_rotcli_warnings_are_rotcli_warnings(capsys, monkeypatch):
    # a numpy floating-point warning is never shown; another library's warning is not
    # dressed up as "rotcli: warning:"; rotcli's own are
    import rotcli.cli.commands.matrix as cmd

    def noisy(rows, precision=None, sep=" "):
        np.float64(1e308) * 10.0                            # numpy: overflow encountered
        warnings.warn("something else", UserWarning)
        for row in rows:
            print(" ".join(map(repr, row)))
    monkeypatch.setattr(cmd, "echo_rows", noisy)
    code, out, err = run(capsys, "matrix", "--opk", "0", "90", "0")
    assert code == 0
    assert "overflow" not in err and "RuntimeWarning" not in err
    assert "rotcli: warning: something else" not in err and "UserWarning: something else" in err
    assert "rotcli: warning: gimbal lock" not in err    # matrix writes no angles


def test_euler_grid_has_no_lock_between_presets():
    # the two presets are the sequences they document
    assert euler.parse_sequence("ros-rpy") == "xyz" and euler.parse_sequence("aerospace") == "ZYX"
