"""``rotcli transform`` at the command line: numbers, orientation options, point files, errors.

Every expected number comes from an independent oracle: scipy's
``Rotation.from_euler('XYZ')`` (= R_Ω·R_Φ·R_Κ), ``from_quat``, ``from_rotvec`` or
plain numpy -- never from rotcli output captured once.  The few real
processes (``| head``, SIGINT) are at the end.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from scipy.spatial.transform import Rotation as SciRot

from rotcli.cli.main import main

from cliutil import invoke, run  # noqa: E402  (tests/cli helpers)

ROOT = Path(__file__).resolve().parents[2]
OPK = (12.5, -7.25, 131.0)
SCI = SciRot.from_euler("XYZ", OPK, degrees=True)
R = SCI.as_matrix()
T = np.array([512345.25, 4251000.5, 87.125])
S = 1.25
TOL = 1e-9

rng = np.random.default_rng(20240601)
PTS = rng.uniform(-200, 200, size=(25, 3))


# ------------------------------------------------------------------ helpers
def words(values):
    return [repr(float(v)) for v in np.ravel(values)]


def write_csv(path: Path, header, rows, *, extra=None):
    """CSV with an id first, the coordinates, then an extra text column."""
    lines = [",".join(header)] if header else []
    for i, row in enumerate(rows):
        fields = [f"P{i + 1}", *(repr(float(v)) for v in row)]
        if extra is not None:
            fields.append(extra(i))
        lines.append(",".join(fields))
    path.write_text("\n".join(lines) + "\n")
    return path


def read_csv_values(text: str, cols=slice(1, 4), header=True):
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    if header:
        lines = lines[1:]
    return np.array([[float(v) for v in ln.split(",")[cols]] for ln in lines])


@pytest.fixture
def pts_file(tmp_path):
    return write_csv(tmp_path / "pts.csv", ["id", "x", "y", "z"], PTS)


def forward(points, rot=R, t=np.zeros(3), s=1.0):
    return t + s * points @ rot.T


def inverse(points, rot=R, t=np.zeros(3), s=1.0):
    return (points - t) @ rot / s


# ------------------------------------------------------------------ numbers
def test_forward_opk_matches_scipy(pts_file):
    res = invoke("transform", pts_file, "--opk", *OPK)
    assert res.exit_code == 0, res.output
    assert res.stderr == ""
    np.testing.assert_allclose(read_csv_values(res.stdout), forward(PTS), rtol=0, atol=TOL)


def test_forward_with_translation_and_scale(pts_file):
    res = invoke("transform", pts_file, "--opk", *OPK, "--translation", *words(T), "--scale", S)
    assert res.exit_code == 0, res.output
    got = read_csv_values(res.stdout)
    np.testing.assert_allclose(got, T + S * (R @ PTS.T).T, rtol=0, atol=1e-8)


def test_inverse_with_translation_and_scale(tmp_path):
    world = T + S * PTS @ R.T
    f = write_csv(tmp_path / "world.csv", ["id", "x", "y", "z"], world)
    res = invoke("transform", f, "--opk", *OPK, "--translation", *words(T), "--scale", S,
                 "--inverse")
    assert res.exit_code == 0, res.output
    got = read_csv_values(res.stdout)
    # x = Rᵀ(X − T)/s, from our own numpy, and it is the original points again.
    np.testing.assert_allclose(got, (R.T @ (world - T).T).T / S, rtol=0, atol=1e-8)
    np.testing.assert_allclose(got, PTS, rtol=0, atol=1e-8)


def test_inverse_is_transpose(pts_file):
    res = invoke("transform", pts_file, "--opk", *OPK, "--inverse")
    assert res.exit_code == 0
    np.testing.assert_allclose(read_csv_values(res.stdout), SCI.inv().apply(PTS), rtol=0, atol=TOL)


def test_units_rad_and_gon(pts_file):
    rad = invoke("transform", pts_file, "--opk", *words(np.radians(OPK)), "--units", "rad")
    gon = invoke("transform", pts_file, "--opk", *words(np.asarray(OPK) * 400 / 360),
                 "--units", "gon")
    for res in (rad, gon):
        assert res.exit_code == 0, res.output
        np.testing.assert_allclose(read_csv_values(res.stdout), forward(PTS), rtol=0, atol=TOL)


# ------------------------------------------------------------------ every orientation option
def _orientation_args():
    q = SCI.as_quat(scalar_first=True)
    rotvec = SCI.as_rotvec()
    theta = np.linalg.norm(rotvec)
    axis = rotvec / theta
    return {
        "opk": ["--opk", *OPK],
        "quat": ["--quat", *words(q)],
        "quat-negated": ["--quat", *words(-q)],
        "quat-scalar-last": ["--quat", *words(SCI.as_quat()), "--scalar-last"],
        "quat-normalize": ["--quat", *words(3 * q), "--normalize"],
        "axis-angle": ["--axis-angle", *words(axis), repr(float(np.degrees(theta)))],
        "axis-angle-unnormalised": ["--axis-angle", *words(7 * axis), repr(float(np.degrees(theta)))],
        "axis-angle-rad": ["--axis-angle", *words(axis), repr(float(theta)), "--units", "rad"],
        "matrix": ["--matrix", *words(R)],
        "matrix-orthonormalize": ["--matrix", *(f"{v:.5f}" for v in R.ravel()),
                                  "--orthonormalize"],
    }


@pytest.mark.filterwarnings("ignore:quaternion renormalised")
@pytest.mark.parametrize("name", list(_orientation_args()))
def test_every_orientation_option(pts_file, name):
    args = _orientation_args()[name]
    res = invoke("transform", pts_file, *args)
    assert res.exit_code == 0, res.output
    want = forward(PTS)
    if name == "matrix-orthonormalize":
        # The repaired matrix is the nearest rotation to the 5-decimal one: its polar factor.
        rounded = np.array([float(f"{v:.5f}") for v in R.ravel()]).reshape(3, 3)
        nearest = scipy.linalg.polar(rounded)[0]
        assert np.linalg.det(nearest) > 0
        want = forward(PTS, nearest)
    np.testing.assert_allclose(read_csv_values(res.stdout), want, rtol=0, atol=TOL)


def test_params_from_matrix_json(tmp_path, pts_file):
    made = invoke("matrix", "--opk", *OPK, "--translation", *words(T), "--scale", S,
                  "--format", "json")
    assert made.exit_code == 0, made.output
    params = tmp_path / "p.json"
    params.write_text(made.stdout)
    res = invoke("transform", pts_file, "--params", params)
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(read_csv_values(res.stdout), forward(PTS, R, T, S), rtol=0, atol=1e-8)
    back = invoke("transform", pts_file, "--params", params, "--inverse")
    assert back.exit_code == 0, back.output
    np.testing.assert_allclose(read_csv_values(back.stdout), inverse(PTS, R, T, S), rtol=0,
                               atol=1e-8)


def test_params_from_fit_output(tmp_path):
    src = write_csv(tmp_path / "src.csv", ["id", "x", "y", "z"], PTS)
    tgt = write_csv(tmp_path / "tgt.csv", ["id", "E", "N", "H"], forward(PTS, R, T, S))
    params = tmp_path / "fit.json"
    fitted = invoke("fit", src, tgt, "-o", params)
    assert fitted.exit_code == 0, fitted.output
    res = invoke("transform", src, "--params", params)
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(read_csv_values(res.stdout), forward(PTS, R, T, S), rtol=0,
                               atol=1e-6)


def test_params_cannot_be_combined_with_translation_or_scale(capfd, tmp_path, pts_file):
    params = tmp_path / "p.json"
    params.write_text(invoke("matrix", "--opk", *OPK, "--format", "json").stdout)
    for extra in (["--translation", "1", "2", "3"], ["--scale", "2"]):
        code, out, err = run(capfd, "transform", pts_file, "--params", params, *extra)
        assert code == 2 and out == "" and "Traceback" not in err


@pytest.mark.parametrize("args", [[], ["--opk", "1", "2", "3", "--quat", "1", "0", "0", "0"]])
def test_none_or_two_orientations_is_usage_error(capfd, pts_file, args):
    code, out, err = run(capfd, "transform", pts_file, *args)
    assert code == 2 and out == "" and "Traceback" not in err


def test_bad_quaternion_and_matrix_are_data_errors(capfd, pts_file):
    code, out, err = run(capfd, "transform", pts_file, "--quat", "1", "1", "0", "0")
    assert code == 1 and out == ""
    assert err.startswith("rotcli: error: --quat: ") and "--normalize" in err
    assert len(err.splitlines()) == 1
    mirror = ["1", "0", "0", "0", "1", "0", "0", "0", "-1"]
    code, out, err = run(capfd, "transform", pts_file, "--matrix", *mirror)
    assert code == 1 and out == "" and err.startswith("rotcli: error: --matrix: ")
    assert "--orthonormalize" in err and len(err.splitlines()) == 1


def test_warnings_go_to_stderr_not_into_the_data(capfd, pts_file):
    q = SCI.as_quat(scalar_first=True) * (1 + 5e-7)   # within 1e-6: renormalised
    code, out, err = run(capfd, "transform", pts_file, "--quat", *words(q))
    assert code == 0
    assert err.splitlines() == ["rotcli: warning: quaternion renormalised to unit length"]
    assert all(ln.startswith("rotcli: warning: ") for ln in err.splitlines())
    np.testing.assert_allclose(read_csv_values(out), forward(PTS), rtol=0, atol=1e-9)


def test_nan_coordinates_give_nan_quietly(capfd, tmp_path):
    f = tmp_path / "nan.csv"
    f.write_text("x,y,z\n1,2,nan\n1,2,3\n")
    code, out, err = run(capfd, "transform", f, "--opk", *OPK)
    assert code == 0 and err == ""      # no numpy RuntimeWarning on stderr
    lines = out.splitlines()
    assert lines[1] == "nan,nan,nan"
    np.testing.assert_allclose([float(v) for v in lines[2].split(",")], forward(np.array([1, 2, 3.0])),
                               rtol=0, atol=TOL)


def test_scale_must_be_positive(capfd, pts_file):
    code, out, err = run(capfd, "transform", pts_file, "--opk", "0", "0", "0", "--scale", "0")
    assert code == 1 and out == "" and err.startswith("rotcli: error: --scale: ")


# ------------------------------------------------------------------ 2-D
PTS2 = rng.uniform(-100, 100, size=(12, 2))


def plane(alpha_deg):
    a = np.radians(alpha_deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


@pytest.fixture
def plan_file(tmp_path):
    return write_csv(tmp_path / "plan.csv", ["id", "E", "N", "code"], PTS2, extra=lambda i: f"code{i}")


def test_angle_on_2d_file(plan_file):
    res = invoke("transform", plan_file, "--angle", "33.5", "--translation", "10", "-20", "0")
    assert res.exit_code == 0, res.output
    got = read_csv_values(res.stdout, cols=slice(1, 3))
    np.testing.assert_allclose(got, PTS2 @ plane(33.5).T + [10, -20], rtol=0, atol=TOL)
    # the extra column is there, unchanged
    assert [ln.split(",")[3] for ln in res.stdout.splitlines()[1:]] == [f"code{i}"
                                                                         for i in range(12)]


def test_angle_inverse_and_opk_about_z_on_2d_file(plan_file):
    inv = invoke("transform", plan_file, "--angle", "33.5", "--inverse")
    assert inv.exit_code == 0, inv.output
    np.testing.assert_allclose(read_csv_values(inv.stdout, cols=slice(1, 3)),
                               PTS2 @ plane(33.5), rtol=0, atol=TOL)
    kappa = invoke("transform", plan_file, "--opk", "0", "0", "33.5")
    assert kappa.exit_code == 0, kappa.output
    np.testing.assert_allclose(read_csv_values(kappa.stdout, cols=slice(1, 3)),
                               PTS2 @ plane(33.5).T, rtol=0, atol=TOL)


def test_2d_params_scale_and_inverse(tmp_path, plan_file):
    params = tmp_path / "plane.json"
    made = invoke("matrix", "--angle", "-71.25", "--translation", "1000", "-2000", "0",
                  "--scale", "0.5", "--format", "json")
    assert made.exit_code == 0, made.output
    params.write_text(made.stdout)
    fwd = invoke("transform", plan_file, "--params", params)
    assert fwd.exit_code == 0, fwd.output
    expect = [1000, -2000] + 0.5 * PTS2 @ plane(-71.25).T
    np.testing.assert_allclose(read_csv_values(fwd.stdout, cols=slice(1, 3)), expect, rtol=0,
                               atol=1e-9)
    inv = invoke("transform", "-", "--params", params, "--inverse", input=fwd.stdout)
    assert inv.exit_code == 0, inv.output
    np.testing.assert_allclose(read_csv_values(inv.stdout, cols=slice(1, 3)), PTS2, rtol=0,
                               atol=1e-9)


def test_two_columns_by_c_from_a_3d_file(pts_file):
    res = invoke("transform", pts_file, "--angle", "-20", "-c", "x,y")
    assert res.exit_code == 0, res.output
    got = read_csv_values(res.stdout)
    np.testing.assert_allclose(got[:, :2], PTS[:, :2] @ plane(-20).T, rtol=0, atol=TOL)
    np.testing.assert_array_equal(got[:, 2], PTS[:, 2])   # z passes through untouched


def test_angle_with_three_columns_is_an_error(capfd, pts_file):
    code, out, err = run(capfd, "transform", pts_file, "--angle", "10")
    assert code == 1 and out == ""
    assert err.startswith(f"rotcli: error: {pts_file}: --angle is a plane rotation")
    assert len(err.splitlines()) == 1


def test_non_z_rotation_on_2d_is_an_error(capfd, plan_file):
    code, out, err = run(capfd, "transform", plan_file, "--opk", "5", "0", "30")
    assert code == 1 and out == ""
    assert err.startswith(f"rotcli: error: {plan_file}: 2-D points (E, N) need a rotation about z")
    assert len(err.splitlines()) == 1


def test_tz_on_2d_is_an_error(capfd, plan_file):
    code, out, err = run(capfd, "transform", plan_file, "--angle", "10", "--translation",
                         "1", "2", "3")
    assert code == 1 and out == ""
    assert err == f"rotcli: error: {plan_file}: 2-D points take a translation with TZ = 0\n"
    # the same from a parameter file that carries TZ
    params = plan_file.parent / "tz.json"
    params.write_text(invoke("matrix", "--angle", "10", "--translation", "1", "2", "3",
                             "--format", "json").stdout)
    code, out, err = run(capfd, "transform", plan_file, "--params", params)
    assert code == 1 and out == "" and "TZ = 0" in err and len(err.splitlines()) == 1


# ------------------------------------------------------------------ point files
def test_passthrough_is_byte_exact(tmp_path):
    raw = (b"# survey 2024, \xe9t\xe9 (latin-1 bytes)\r\n"
           b"id;x;y;z;note;code\r\n"
           b"\r\n"
           b"P1;1.5;2;3;\"a;b\";007\r\n"
           b"# mid comment\r\n"
           b"P2 \xff;-4;5e2;6;  spaced  ;0x1F\r\n"
           b"P3;7;8;9;;\r\n")
    f = tmp_path / "odd.csv"
    f.write_bytes(raw)
    res = invoke("transform", f, "--opk", "0", "0", "90", "--translation", "100", "0", "0")
    assert res.exit_code == 0, res.output
    out = res.stdout_bytes
    in_lines, out_lines = raw.split(b"\r\n"), out.split(b"\r\n")
    assert len(in_lines) == len(out_lines) and out.endswith(b"\r\n")
    expect = {b"P1": (1.5, 2, 3), b"P2 \xff": (-4, 500, 6), b"P3": (7, 8, 9)}
    for a, b in zip(in_lines, out_lines):
        if not a.startswith(b"P"):
            assert a == b      # comments, header, blank line: identical
            continue
        fa, fb = a.split(b";"), b.split(b";")
        assert fa[0] == fb[0] and fa[4:] == fb[4:]
        x, y, z = expect[fa[0]]
        np.testing.assert_allclose([float(v) for v in fb[1:4]], [100 - y, x, z], rtol=0,
                                   atol=1e-12)


def test_lossless_and_precision(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n0.1,0.2,0.30000000000000004\n")
    res = invoke("transform", f, "--opk", "0", "0", "0")
    assert res.stdout == "x,y,z\n0.1,0.2,0.30000000000000004\n"
    res = invoke("transform", f, "--opk", "0", "0", "0", "--precision", "3")
    assert res.stdout == "x,y,z\n0.100,0.200,0.300\n"


@pytest.mark.parametrize("names", [("x", "y", "z"), ("X", "Y", "Z"), ("E", "N", "H"),
                                   ("easting", "northing", "height")])
def test_default_header_names(tmp_path, names):
    # the coordinates are NOT the first three numeric columns: the names must decide
    f = tmp_path / "h.csv"
    lines = ["num,a," + ",".join(names[::-1]) + ",b"]
    for i, p in enumerate(PTS[:5]):
        lines.append(f"{i},{i * 10}," + ",".join(repr(float(v)) for v in p[::-1]) + f",{i}.5")
    f.write_text("\n".join(lines) + "\n")
    res = invoke("transform", f, "--opk", *OPK)
    assert res.exit_code == 0, res.output
    rows = [ln.split(",") for ln in res.stdout.splitlines()[1:]]
    got = np.array([[float(v) for v in r[2:5]] for r in rows])[:, ::-1]
    np.testing.assert_allclose(got, forward(PTS[:5]), rtol=0, atol=TOL)
    assert [r[0] for r in rows] == [str(i) for i in range(5)]
    assert [r[1] for r in rows] == [str(i * 10) for i in range(5)]


def test_no_header_first_three_numeric_and_c_by_index(tmp_path):
    f = tmp_path / "p.txt"
    f.write_text("".join(f"P{i} {a!r} {b!r} {c!r} 9\n" for i, (a, b, c) in enumerate(PTS[:4].tolist())))
    res = invoke("transform", f, "--opk", *OPK)
    assert res.exit_code == 0, res.output
    got = np.array([[float(v) for v in ln.split()[1:4]] for ln in res.stdout.splitlines()])
    np.testing.assert_allclose(got, forward(PTS[:4]), rtol=0, atol=TOL)
    # -c by 1-based index: columns 3,4,5 = y, z, and the constant 9
    res = invoke("transform", f, "--opk", *OPK, "-c", "3,4,5")
    assert res.exit_code == 0, res.output
    got = np.array([[float(v) for v in ln.split()[2:5]] for ln in res.stdout.splitlines()])
    np.testing.assert_allclose(got, forward(np.c_[PTS[:4, 1:], np.full(4, 9.0)]), rtol=0, atol=TOL)
    assert [ln.split()[1] for ln in res.stdout.splitlines()] == [repr(float(v)) for v in PTS[:4, 0]]


def test_columns_by_name_case_insensitive_and_bom(tmp_path):
    f = tmp_path / "bom.csv"
    body = "\n".join(f"{a!r},{b!r},{c!r},keep" for a, b, c in PTS[:3].tolist())
    f.write_bytes(b"\xef\xbb\xbfEast,North,Up,tag\n" + body.encode() + b"\n")
    res = invoke("transform", f, "--opk", *OPK, "-c", "east,NORTH,up")
    assert res.exit_code == 0, res.output
    assert res.stdout_bytes.startswith(b"\xef\xbb\xbfEast,North,Up,tag\n")
    rows = [ln.split(",") for ln in res.stdout_bytes.decode("utf-8-sig").splitlines()[1:]]
    np.testing.assert_allclose([[float(v) for v in r[:3]] for r in rows], forward(PTS[:3]),
                               rtol=0, atol=TOL)
    assert [r[3] for r in rows] == ["keep"] * 3


def test_stdin(tmp_path):
    text = "x,y,z\n" + "".join(",".join(repr(float(v)) for v in p) + "\n" for p in PTS)
    for args in (["transform", "-"], ["transform"]):
        res = invoke(*args, "--opk", *OPK, input=text)
        assert res.exit_code == 0, res.output
        got = np.array([[float(v) for v in ln.split(",")] for ln in res.stdout.splitlines()[1:]])
        np.testing.assert_allclose(got, forward(PTS), rtol=0, atol=TOL)


def test_output_file_is_written_and_complete(tmp_path, pts_file):
    out = tmp_path / "out.csv"
    res = invoke("transform", pts_file, "--opk", *OPK, "-o", out)
    assert res.exit_code == 0 and res.stdout == ""
    np.testing.assert_allclose(read_csv_values(out.read_text()), forward(PTS), rtol=0, atol=TOL)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "pts.csv"]


def test_output_on_error_leaves_existing_file_untouched(capfd, tmp_path):
    # the bad row comes after more than one chunk of good rows
    good = "".join(f"{i}.5,{i},{-i}\n" for i in range(120_000))
    f = tmp_path / "big.csv"
    f.write_text("x,y,z\n" + good + "1,2,oops\n")
    out = tmp_path / "out.csv"
    out.write_bytes(b"precious\n")
    code, stdout, err = run(capfd, "transform", f, "--opk", "1", "2", "3", "-o", out)
    assert code == 1 and stdout == ""
    assert err == f"rotcli: error: {f}:120002: column 'z': cannot parse 'oops' as a number\n"
    assert out.read_bytes() == b"precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.csv", "out.csv"]
    # and a new file is not created at all
    new = tmp_path / "new.csv"
    code, _, _ = run(capfd, "transform", f, "--opk", "1", "2", "3", "-o", new)
    assert code == 1 and not new.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.csv", "out.csv"]


def test_output_over_input_is_refused(capfd, tmp_path, pts_file):
    before = pts_file.read_bytes()
    for target in (pts_file, tmp_path / "." / "pts.csv"):
        code, out, err = run(capfd, "transform", pts_file, "--opk", *OPK, "-o", target)
        assert code == 1 and out == ""
        assert err.startswith("rotcli: error: ") and "input" in err and len(err.splitlines()) == 1
        assert pts_file.read_bytes() == before
    link = tmp_path / "link.csv"
    link.symlink_to(pts_file)
    code, _, err = run(capfd, "transform", pts_file, "--opk", *OPK, "-o", link)
    assert code == 1 and pts_file.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.csv", "pts.csv"]


def test_bad_number_message(capfd, tmp_path):
    f = tmp_path / "pts.csv"
    f.write_text("id,x,y,z\n# comment\nP1,1,2,3\nP2,4,5,abc\nP3,7,8,9\n")
    code, out, err = run(capfd, "transform", f, "--opk", *OPK)
    assert code == 1
    assert err == f"rotcli: error: {f}:4: column 'z': cannot parse 'abc' as a number\n"
    assert "Traceback" not in out
    # on standard input the place is <stdin>
    code, out, err = run_stdin(capfd, f.read_bytes(), "transform", "--opk", *OPK)
    assert code == 1
    assert err == "rotcli: error: <stdin>:4: column 'z': cannot parse 'abc' as a number\n"


def run_stdin(capfd, data: bytes, *args):
    """main() with a real file descriptor as standard input."""
    import io
    import tempfile

    with tempfile.TemporaryFile() as fh:
        fh.write(data)
        fh.seek(0)
        old = sys.stdin
        sys.stdin = io.TextIOWrapper(fh)
        try:
            code = main([str(a) for a in args])
        finally:
            sys.stdin = old
    out, err = capfd.readouterr()
    return code, out, err


def test_missing_column_message(capfd, tmp_path):
    f = tmp_path / "pts.csv"
    f.write_text("x,y,z\n1,2,3\n4,5\n")
    code, out, err = run(capfd, "transform", f, "--opk", *OPK)
    assert code == 1 and len(err.splitlines()) == 1
    assert err.startswith(f"rotcli: error: {f}:3: column 'z': ")
    code, out, err = run(capfd, "transform", f, "--opk", *OPK, "-c", "x,y,w")
    assert code == 1 and len(err.splitlines()) == 1 and err.startswith(f"rotcli: error: {f}")


def test_skip_invalid_reports_each_line_and_a_count(capfd, tmp_path):
    f = tmp_path / "pts.csv"
    f.write_text("x,y,z\n1,2,3\n1,2,abc\n4,5,6\nzz,5,6\n7,8,9\n")
    code, out, err = run(capfd, "transform", f, "--opk", "0", "0", "0", "--skip-invalid")
    assert code == 0
    assert out == "x,y,z\n1.0,2.0,3.0\n4.0,5.0,6.0\n7.0,8.0,9.0\n"
    lines = err.splitlines()
    assert len(lines) == 3
    assert f"{f}:3" in lines[0] and "'z'" in lines[0] and "abc" in lines[0]
    assert f"{f}:5" in lines[1] and "'x'" in lines[1] and "zz" in lines[1]
    assert lines[2] == "rotcli: skipped 2 invalid rows"


def test_unreadable_file(capfd, tmp_path):
    missing = tmp_path / "nope.csv"
    code, out, err = run(capfd, "transform", missing, "--opk", *OPK)
    assert code == 1 and out == ""
    assert err.startswith(f"rotcli: error: {missing}") and len(err.splitlines()) == 1


def test_decimal_comma_and_semicolons(tmp_path):
    f = tmp_path / "dc.csv"
    f.write_text("P1;123,45;678,90;12,3\n")
    res = invoke("transform", f, "--opk", "0", "0", "90", "--decimal-comma")
    assert res.exit_code == 0, res.output
    fields = res.stdout.strip().split(";")
    assert fields[0] == "P1" and all("." not in v for v in fields)
    got = [float(v.replace(",", ".")) for v in fields[1:]]
    np.testing.assert_allclose(got, [-678.90, 123.45, 12.3], rtol=0, atol=1e-12)


def test_help_has_example():
    res = invoke("transform", "--help")
    assert res.exit_code == 0 and "rotcli transform" in res.stdout


# ------------------------------------------------------------------ real processes
def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("ROTCLI_DEBUG", None)
    return env


@pytest.fixture(scope="module")
def big_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("big") / "big.csv"
    n = 200_000
    i = np.arange(n)
    data = np.c_[i * 0.5, i * 0.25, -i * 0.125]
    with open(path, "w") as fh:
        fh.write("x,y,z\n")
        np.savetxt(fh, data, fmt="%.3f", delimiter=",")
    return path


def _rotcli_argv():
    exe = shutil.which("rotcli")
    return [exe] if exe else [sys.executable, "-m", "rotcli"]


def test_head_closes_the_pipe_quietly(big_file):
    cmd = " ".join(_rotcli_argv() + ["transform", str(big_file), "--opk", "1", "2", "3"])
    proc = subprocess.run(["bash", "-o", "pipefail", "-c", f"{cmd} | head -1"],
                          capture_output=True, text=True, timeout=60, env=_env())
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "x,y,z\n" and proc.stderr == ""


def test_head_with_python_dash_m(big_file):
    cmd = f"{sys.executable} -m rotcli transform {big_file} --opk 1 2 3 --precision 3"
    proc = subprocess.run(["bash", "-o", "pipefail", "-c", f"{cmd} | head -2"],
                          capture_output=True, text=True, timeout=60, env=_env())
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and proc.stdout.splitlines()[1] == "0.000,0.000,0.000"


@pytest.mark.parametrize("existing", [False, True])
def test_sigint_leaves_no_partial_output(tmp_path, big_file, existing):
    work = tmp_path / "w"
    work.mkdir()
    src = work / "big.csv"
    # a bigger file, so that the process is surely still running when interrupted
    # (the compiled engine does 1 M lossless rows in well under a second)
    with open(src, "wb") as fh:
        blob = big_file.read_bytes()
        fh.write(blob)
        body = blob.split(b"\n", 1)[1]
        for _ in range(9):
            fh.write(body)
    out = work / "out.csv"
    if existing:
        out.write_bytes(b"old contents\n")
    proc = subprocess.Popen(_rotcli_argv() + ["transform", str(src), "--opk", "1", "2", "3",
                                              "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env(), cwd=work)
    # wait until the temporary file exists: the process is then inside the write
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and proc.poll() is None:
        if any(p.name.endswith(".tmp") for p in work.iterdir()):
            break
        time.sleep(0.01)
    time.sleep(0.1)
    assert proc.poll() is None, "finished before the interrupt: make the file bigger"
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, stderr
    assert b"Traceback" not in stderr
    names = sorted(p.name for p in work.iterdir())
    if existing:
        assert names == ["big.csv", "out.csv"] and out.read_bytes() == b"old contents\n"
    else:
        assert names == ["big.csv"]
