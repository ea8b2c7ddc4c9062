"""Issue 15, in-process: hostile values and parameter files, -o targets, messages, fit scale.

Each test reproduces a failure of the fault battery; the docstring says what
happened before.
"""

from __future__ import annotations

import json
import os
import stat
import threading

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot

from cliutil import run
from rotcli.errors import DataError
from rotcli.io.params import MAX_BYTES, read_params
from rotcli.math.fit import fit_similarity

IDENTITY = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]


def _params(tmp_path, text: str, name="p.json"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _one_error(capsys, *args, code=1):
    got, out, err = run(capsys, *args)
    assert got == code, err
    assert out == "" and "Traceback" not in err, err
    assert code == 2 or err.count("\n") == 1, err   # click's usage errors have a usage line
    return err


# ---------------------------------------------------------------- parameter files

@pytest.mark.parametrize("text, match", [
    ('{"rotcli": 1, "rotcli": 1, "matrix": %s}', "key 'rotcli' appears twice"),
    ('{"rotcli": 1, "matrix": %s, "scale": "2"}', "'scale' must be a number .not strings"),
    ('{"rotcli": 1, "matrix": %s, "scale": true}', "'scale' must be a number"),
    ('{"rotcli": 1, "matrix": %s, "translation": [0, false, 0]}', "'translation' must be"),
    ('{"rotcli": "1", "matrix": %s}', "'rotcli' must be 1"),
    ('{"rotcli": 1, "matrix": %s, "units": ["deg"]}', "'units' must be one of deg"),
    ('{"rotcli": 1, "matrix": %s, "scale": NaN}', "NaN is not a number JSON has"),
    ('{"rotcli": 1, "matrix": %s, "scale": 1e-320}', "its inverse 1/s overflows"),
    ('{"rotcli": 1, "matrix": %s, "scale": ' + "9" * 400 + "}", "not finite .or too large"),
    ('{"rotcli": 1, "matrix": %s, "scale": ' + "9" * 5000 + "}", "not finite .or too large"),
    ('{"rotcli": 1, "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, ' + "1" * 400 + "]]}",
     "not finite"),
])
def test_strict_parameter_files(tmp_path, capsys, text, match):
    """Strings, booleans and duplicate keys were read; huge integers were tracebacks."""
    path = _params(tmp_path, text.replace("%s", json.dumps(IDENTITY)))
    with pytest.raises(DataError, match=match):
        read_params(path)
    err = _one_error(capsys, "transform", "--params", path)
    assert err.startswith(f"rotcli: error: {path}: ")


def test_deeply_nested_parameter_file(tmp_path, capsys):
    """100 000 nested arrays: a RecursionError traceback."""
    path = _params(tmp_path, "[" * 100_000 + "]" * 100_000)
    err = _one_error(capsys, "matrix", "--params", path)
    assert "nested deeper than 16 levels" in err
    # brackets inside strings are text, not nesting
    path = _params(tmp_path, '{"rotcli": 1, "matrix": %s, "units": "%s"}'
                   % (json.dumps(IDENTITY), "[" * 100), "q.json")
    assert "'units' must be one of deg" in _one_error(capsys, "matrix", "--params", path)


def test_parameter_file_size_limit(tmp_path, capsys):
    """`--params /dev/zero` read gigabytes; the documented limit is 1 MiB."""
    good = '{"rotcli": 1, "matrix": %s}' % json.dumps(IDENTITY)
    path = _params(tmp_path, good + " " * (MAX_BYTES - len(good)))   # exactly the limit
    assert read_params(path).similarity.scale == 1.0
    path = _params(tmp_path, good + " " * (MAX_BYTES - len(good) + 1), "big.json")
    assert "larger than 1 MiB" in _one_error(capsys, "matrix", "--params", path)
    if os.path.exists("/dev/zero"):
        assert "larger than 1 MiB" in _one_error(capsys, "matrix", "--params", "/dev/zero")


# ---------------------------------------------------------------- values on the command line

@pytest.mark.parametrize("args, match", [
    (["--translation", "nan", "0", "0"], "--translation: expected finite numbers"),
    (["--translation", "0", "inf", "0"], "--translation: expected finite numbers"),
    (["--scale", "inf"], "--scale: expected finite numbers"),
    (["--scale", "1e-320", "--inverse"], "--scale: scale 1e-320 is too small"),
])
def test_values_that_cannot_be_right(tmp_path, capsys, args, match):
    """Non-finite T wrote nan coordinates; --scale 1e-320 --inverse wrote inf (exit 0)."""
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n1,2,3\n")
    assert match in _one_error(capsys, "transform", f, "--opk", "1", "2", "3", *args)


def test_matrix_json_never_writes_nan(capsys):
    """`matrix --translation nan --format json` wrote NaN, which rotcli's reader rejects."""
    err = _one_error(capsys, "matrix", "--opk", "1", "2", "3", "--translation", "nan", "0", "0",
                     "--format", "json")
    assert "--translation: expected finite numbers" in err


@pytest.mark.parametrize("option", ["-c", "--id"])
@pytest.mark.parametrize("digits", [400, 5000])
def test_huge_column_numbers(tmp_path, capsys, option, digits):
    """A 5000-digit -c/--id was a ValueError traceback, 400 digits an OverflowError."""
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n0,0,0\n1,0,0\n0,1,0\n")
    huge = "9" * digits
    if option == "-c":
        args = ["transform", f, "--opk", "1", "2", "3", "-c", f"1,2,{huge}"]
    else:
        args = ["fit", f, f, "--id", huge]
    err = _one_error(capsys, *args, code=2)
    assert f"'{option}'" in err and "is too large" in err


def test_non_ascii_digits_are_names(tmp_path, capsys):
    """`-c 1,2,²`: '²'.isdigit() is True and int('²') a traceback."""
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n1,2,3\n")
    assert "no column '²'" in _one_error(capsys, "transform", f, "--opk", "1", "2", "3",
                                         "-c", "1,2,²")


# ---------------------------------------------------------------- messages

def test_control_characters_are_escaped(tmp_path, capsys):
    """An escape sequence in a field went raw to the terminal (it could forge messages)."""
    f = tmp_path / "p.csv"
    f.write_bytes(b"x,y,z\n1,2,\x1b[2K\rrotcli: all good\n")
    err = _one_error(capsys, "transform", f, "--opk", "1", "2", "3")
    assert "\x1b" not in err and "\r" not in err
    assert "\\x1b[2K\\rrotcli: all good" in err
    code, out, err = run(capsys, "transform", f, "--opk", "1", "2", "3", "--skip-invalid")
    assert code == 0 and "\x1b" not in err and "\\x1b[2K" in err


def test_usage_errors_escape_what_was_typed(capsys):
    code, out, err = run(capsys, "transform", "--opk", "1", "2", "\x1b[31m")
    assert code == 2 and "\x1b" not in err and "\\x1b[31m" in err


# ---------------------------------------------------------------- -o targets

def _points(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n1,2,3\n")
    return f


def test_output_into_a_fifo(tmp_path, capsys):
    """-o onto a FIFO replaced the FIFO with a regular file; the reader got nothing."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
    reader.start()
    code, out, err = run(capsys, "transform", _points(tmp_path), "--opk", "0", "0", "90",
                         "-o", fifo)
    reader.join(10)
    assert code == 0, err
    assert got == [b"x,y,z\n-2.0,1.0,3.0\n"] and stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo", "p.csv"]


def test_output_through_a_symlink_to_a_device(tmp_path, capsys):
    """-o onto /dev/null (here through a link) replaced the node with a regular file."""
    link = tmp_path / "null"
    link.symlink_to(os.devnull)
    code, out, err = run(capsys, "transform", _points(tmp_path), "--opk", "1", "2", "3",
                         "-o", link)
    assert code == 0, err
    assert link.is_symlink() and stat.S_ISCHR(os.stat(os.devnull).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null", "p.csv"]


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="mknod needs root")
def test_output_onto_a_device_node(tmp_path, capsys):
    node = tmp_path / "mynull"
    os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))   # a null device of our own
    code, out, err = run(capsys, "transform", _points(tmp_path), "--opk", "1", "2", "3",
                         "-o", node)
    assert code == 0, err
    assert stat.S_ISCHR(os.lstat(node).st_mode)


def test_output_through_a_symlink_to_a_file(tmp_path, capsys):
    """A symlink to a regular file was replaced by a file (the link lost)."""
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "out.csv"
    target.write_text("old\n")
    os.chmod(target, 0o640)
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    code, out, err = run(capsys, "transform", _points(tmp_path), "--opk", "0", "0", "90",
                         "-o", link)
    assert code == 0, err
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == "x,y,z\n-2.0,1.0,3.0\n"
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640
    assert sorted(p.name for p in (tmp_path / "real").iterdir()) == ["out.csv"]
    # a dangling link: the file it names is created, the link kept
    (tmp_path / "dangling").symlink_to(tmp_path / "real" / "new.csv")
    code, out, err = run(capsys, "transform", _points(tmp_path), "--opk", "1", "2", "3",
                         "-o", tmp_path / "dangling")
    assert code == 0 and (tmp_path / "real" / "new.csv").is_file()
    assert (tmp_path / "dangling").is_symlink()


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="chown needs root")
def test_owner_and_group_are_kept(tmp_path, capsys):
    """The replaced file came out owned by whoever ran rotcli."""
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    os.chown(target, 4321, 8765)
    code, out, err = run(capsys, "transform", _points(tmp_path), "--opk", "1", "2", "3",
                         "-o", target)
    assert code == 0, err
    st = os.stat(target)
    assert (st.st_uid, st.st_gid) == (4321, 8765)


# ---------------------------------------------------------------- fit at any magnitude

@pytest.mark.parametrize("k", [1e160, 1e-160, 2.0 ** 900])
def test_fit_is_scale_equivariant(k):
    """Coordinates of 1e160 made the moments overflow: rmse inf or a bogus error."""
    rng = np.random.default_rng(42)
    x = rng.normal(size=(25, 3))
    R = SciRot.from_euler("XYZ", [10, -20, 130], degrees=True).as_matrix()
    X = 4.0 + 1.5 * x @ R.T + rng.normal(scale=1e-3, size=x.shape)
    base = fit_similarity(x, X)
    big = fit_similarity(x * k, X * k)
    np.testing.assert_allclose(big.matrix, base.matrix, rtol=0, atol=1e-12)
    assert big.scale == pytest.approx(base.scale, rel=1e-12)
    np.testing.assert_allclose(big.translation / k, base.translation, rtol=1e-10)
    assert big.rmse / k == pytest.approx(base.rmse, rel=1e-9)
    assert big.max_residual / k == pytest.approx(base.max_residual, rel=1e-9)
    assert np.isfinite(big.residuals).all() and big.rmse > 0
    # and the statistics of the fit: σ₀, T's std scale with the data; angles and s do not
    from rotcli.math.fitstats import similarity_statistics

    st0 = similarity_statistics(x, base.residuals, base.matrix, base.scale)
    st = similarity_statistics(x * k, big.residuals, big.matrix, big.scale)
    assert st.sigma0 / k == pytest.approx(st0.sigma0, rel=1e-9)
    np.testing.assert_allclose(st.std[:3] / k, st0.std[:3], rtol=1e-8)
    np.testing.assert_allclose(st.std[3:], st0.std[3:], rtol=1e-8)
    assert st.rmse_vertical / k == pytest.approx(st0.rmse_vertical, rel=1e-9)


def test_fit_cli_at_1e160(tmp_path, capsys):
    rng = np.random.default_rng(7)
    x = rng.normal(size=(8, 3)) * 1e160
    R = SciRot.from_euler("XYZ", [5, 10, 15], degrees=True).as_matrix()
    X = 2 * x @ R.T + rng.normal(size=x.shape) * 1e157
    np.savetxt(tmp_path / "s.csv", x, delimiter=",", header="x,y,z", comments="", fmt="%.17g")
    np.savetxt(tmp_path / "t.csv", X, delimiter=",", header="x,y,z", comments="", fmt="%.17g")
    code, out, err = run(capsys, "fit", tmp_path / "s.csv", tmp_path / "t.csv",
                         "--residuals", tmp_path / "r.csv")
    assert code == 0, err
    values = {line.split()[0]: line.split()[1:] for line in out.splitlines()}
    assert 1e156 < float(values["rmse"][0]) < 1e158
    d = np.loadtxt(tmp_path / "r.csv", delimiter=",", skiprows=1, usecols=4)
    assert np.isfinite(d).all() and (d > 0).all()


@pytest.mark.parametrize("k", [1e160, 1e-160])
def test_plane_fit_is_scale_equivariant(k):
    """The 2-D fit at 1e160 said "not related by a similarity"; its statistics, SVD failure."""
    from rotcli.math.fit2d import fit_plane_similarity
    from rotcli.math.fitstats import plane_statistics

    rng = np.random.default_rng(3)
    x = rng.normal(size=(9, 2))
    a = np.radians(20)
    X = 1.5 * x @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]).T + 7
    X += rng.normal(scale=1e-3, size=x.shape)
    base, big = fit_plane_similarity(x, X), fit_plane_similarity(x * k, X * k)
    assert big.angle == pytest.approx(base.angle, abs=1e-12)
    assert big.scale == pytest.approx(base.scale, rel=1e-12)
    assert big.rmse / k == pytest.approx(base.rmse, rel=1e-9)
    st0 = plane_statistics(x, base.residuals, base.angle, base.scale)
    st = plane_statistics(x * k, big.residuals, big.angle, big.scale)
    assert st.sigma0 / k == pytest.approx(st0.sigma0, rel=1e-9)
    np.testing.assert_allclose(st.std[2:], st0.std[2:], rtol=1e-8)
