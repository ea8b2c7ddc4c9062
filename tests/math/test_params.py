"""The JSON parameter file (SPEC §5): written by ``rotcli matrix --format json``, read by ``--params``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.spatial.transform import Rotation as SciRot

from rotcli import DataError, Rotation, Similarity
from rotcli.cli.main import cli, main
from rotcli.io.params import Params, params_to_json, read_params, write_params

OPK = [12.5, -33.0, 141.0]
SCI = SciRot.from_euler("XYZ", OPK, degrees=True)
M = SCI.as_matrix()


def _write_json(tmp_path, data, name="p.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def _base(**extra):
    data = {"rotcli": 1, "matrix": M.tolist()}
    data.update(extra)
    return data


def _run_main(capsys, args):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


# ------------------------------------------------------------- writing
def test_matrix_format_json_holds_every_form():
    result = CliRunner().invoke(cli, ["matrix", "--opk", *map(str, OPK), "--format", "json",
                                      "--translation", "10", "20", "30", "--scale", "2.5"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert set(data) == {"rotcli", "matrix", "translation", "scale", "opk", "units",
                         "quaternion", "axis_angle"}
    assert data["rotcli"] == 1
    np.testing.assert_allclose(data["matrix"], M, rtol=0, atol=1e-15)
    assert data["translation"] == [10.0, 20.0, 30.0] and data["scale"] == 2.5
    assert data["units"] == "deg"
    np.testing.assert_allclose(data["opk"], OPK, rtol=0, atol=1e-12)
    q = np.array(data["quaternion"])
    sq = SCI.as_quat(scalar_first=True)
    assert q[0] >= 0 and min(np.abs(q - sq).max(), np.abs(q + sq).max()) <= 1e-12
    aa = np.array(data["axis_angle"])
    np.testing.assert_allclose(aa[:3] * math.radians(aa[3]), SCI.as_rotvec(), rtol=0, atol=1e-12)


def test_json_in_gon_with_out_units():
    result = CliRunner().invoke(cli, ["matrix", "--opk", *map(str, OPK), "--format", "json",
                                      "--out-units", "gon"])
    data = json.loads(result.stdout)
    assert data["units"] == "gon"
    np.testing.assert_allclose(data["opk"], np.array(OPK) / 0.9, rtol=0, atol=1e-11)
    assert data["axis_angle"][3] == pytest.approx(np.degrees(np.linalg.norm(SCI.as_rotvec())) / 0.9,
                                                   abs=1e-11)


# ------------------------------------------------------ writing, then reading
def test_round_trip_through_the_cli(tmp_path, capsys):
    runner = CliRunner()
    made = runner.invoke(cli, ["matrix", "--opk", *map(str, OPK), "--format", "json",
                               "--translation", "1", "2", "3", "--scale", "0.5"])
    path = tmp_path / "p.json"
    path.write_text(made.stdout, encoding="utf-8")
    code, out, err = _run_main(capsys, ["convert", "--params", str(path), "--to", "matrix"])
    assert code == 0 and err == ""
    np.testing.assert_allclose(np.loadtxt(out.splitlines()), M, rtol=0, atol=1e-15)
    params = read_params(path)
    assert isinstance(params.similarity, Similarity)
    np.testing.assert_allclose(params.similarity.rotation.as_matrix(), M, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(params.similarity.translation, [1.0, 2.0, 3.0])
    assert params.similarity.scale == 0.5
    # The same file read back by matrix --params gives the same matrix, lossless.
    again = runner.invoke(cli, ["matrix", "--params", str(path)])
    assert again.exit_code == 0
    assert np.array_equal(np.loadtxt(again.stdout.splitlines()),
                          np.array(json.loads(made.stdout)["matrix"]))


@pytest.mark.parametrize("opk", [[0.0, 90.0, 30.0], [179.0, -89.5, -179.0], [180.0, 0.0, 180.0]])
def test_round_trip_awkward_rotations(tmp_path, opk):
    rot = Rotation.from_opk(opk)
    with _maybe_gimbal(opk):
        text = params_to_json(Params(Similarity(rot)))
    path = tmp_path / "a.json"
    path.write_text(text, encoding="utf-8")
    back = read_params(path).similarity.rotation.as_matrix()
    np.testing.assert_allclose(back, SciRot.from_euler("XYZ", opk, degrees=True).as_matrix(),
                               rtol=0, atol=1e-12)


def _maybe_gimbal(opk):
    import contextlib

    from rotcli import GimbalLockWarning

    return pytest.warns(GimbalLockWarning) if abs(opk[1]) == 90 else contextlib.nullcontext()


def test_write_params_atomically(tmp_path):
    path = tmp_path / "out.json"
    params = Params(Similarity(Rotation.from_matrix(M), np.array([5.0, 6.0, 7.0]), 1.5),
                    extras={"rmse": 0.01, "points": 4})
    write_params(path, params, "rad")
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["units"] == "rad" and data["rmse"] == 0.01 and data["points"] == 4
    np.testing.assert_allclose(data["opk"], np.radians(OPK), rtol=0, atol=1e-14)
    back = read_params(path)
    assert back.extras == {"rmse": 0.01, "points": 4}
    assert back.similarity.scale == 1.5
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


# ----------------------------------------------------------------- reading
def test_defaults_translation_zero_scale_one(tmp_path):
    params = read_params(_write_json(tmp_path, _base()))
    np.testing.assert_array_equal(params.similarity.translation, [0.0, 0.0, 0.0])
    assert params.similarity.scale == 1.0
    np.testing.assert_array_equal(params.similarity.rotation.as_matrix(), M)


def test_fit_keys_are_read_and_ignored(tmp_path):
    data = _base(rmse=0.003, max_residual=0.007, points=12, translation=[1, 2, 3], scale=1.0001)
    params = read_params(_write_json(tmp_path, data))
    assert params.extras == {"rmse": 0.003, "max_residual": 0.007, "points": 12}
    assert params.similarity.scale == 1.0001


def test_agreeing_human_forms_are_accepted(tmp_path):
    q = SCI.as_quat(scalar_first=True)
    rotvec = SCI.as_rotvec()
    angle = np.linalg.norm(rotvec)
    for extra in [{"opk": OPK}, {"opk": list(np.array(OPK) / 0.9), "units": "gon"},
                  {"opk": list(np.radians(OPK)), "units": "rad"},
                  {"quaternion": list(q)}, {"quaternion": list(-q)},  # −q is the same rotation
                  {"axis_angle": [*(rotvec / angle), math.degrees(angle)]},
                  {"axis_angle": [*(-rotvec / angle), -math.degrees(angle)]}]:
        params = read_params(_write_json(tmp_path, _base(**extra)))
        # M is built independently by scipy from OPK; the agreeing extra form must not alter it.
        np.testing.assert_allclose(params.similarity.rotation.as_matrix(), M, rtol=0, atol=1e-12,
                                   err_msg=str(extra))


@pytest.mark.parametrize("extra, key", [
    ({"opk": [12.5, -33.0, 142.0]}, "opk"),
    ({"opk": OPK, "units": "gon"}, "opk"),
    ({"quaternion": [1.0, 0.0, 0.0, 0.0]}, "quaternion"),
    ({"axis_angle": [0.0, 0.0, 1.0, 10.0]}, "axis_angle"),
])
def test_disagreeing_forms_are_errors(tmp_path, capsys, extra, key):
    path = _write_json(tmp_path, _base(**extra))
    with pytest.raises(DataError, match=f"'{key}' disagrees with 'matrix'"):
        read_params(path)
    code, out, err = _run_main(capsys, ["convert", "--params", str(path), "--to", "quat"])
    assert code == 1 and out == ""
    assert err.startswith(f"rotcli: error: {path}: ") and err.count("\n") == 1


@pytest.mark.parametrize("data, match", [
    (_base(scael=2.0), "unknown key 'scael'"),
    (_base(Translation=[0, 0, 0]), "unknown key 'Translation'"),
    ({"rotcli": 1, "opk": OPK}, "'matrix' is missing"),
    ({"matrix": M.tolist()}, "'rotcli' must be 1"),
    (_base(rotcli=2), "'rotcli' must be 1"),
    (_base(rotcli=True), "'rotcli' must be 1"),
    ({"rotcli": 1, "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}, "orthonormalize"),
    ({"rotcli": 1, "matrix": [[1, 0, 0], [0, 1, 0]]}, "'matrix' must be 3 lists of 3 numbers"),
    ({"rotcli": 1, "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, "x"]]}, "must be 3 lists of 3 numbers .not strings"),
    (_base(scale=0.0), "'scale' must be positive"),
    (_base(scale=-2.0), "'scale' must be positive"),
    (_base(translation=[1, 2]), "'translation' must be a list of 3 numbers"),
    (_base(units="grad"), "'units' must be one of deg, rad, gon, arcsec, mgon"),
    (_base(quaternion=[0.0, 0.0, 0.0, 0.0]), "zero quaternion"),
    ([1, 2, 3], "one JSON object"),
])
def test_bad_files_are_errors(tmp_path, capsys, data, match):
    path = _write_json(tmp_path, data)
    with pytest.raises(DataError, match=match):
        read_params(path)
    code, out, err = _run_main(capsys, ["matrix", "--params", str(path)])
    assert code == 1 and out == "" and "Traceback" not in err
    assert err.startswith("rotcli: error: ") and err.count("\n") == 1


def test_bad_json_and_missing_file(tmp_path, capsys):
    path = tmp_path / "bad.json"
    path.write_text('{"rotcli": 1,\n "matrix": [[1, 0, 0]\n', encoding="utf-8")
    with pytest.raises(DataError, match="not valid JSON") as err:
        read_params(path)
    assert err.value.line is not None
    code, _, err_text = _run_main(capsys, ["matrix", "--params", str(tmp_path / "nope.json")])
    assert code == 1 and "nope.json" in err_text and "cannot read" in err_text
    not_utf8 = tmp_path / "latin1.json"
    not_utf8.write_bytes(b'{"rotcli": 1, "x\xe9": 2}')
    with pytest.raises(DataError, match="not UTF-8"):
        read_params(not_utf8)


def test_params_cannot_be_combined_with_translation_or_scale(tmp_path, capsys):
    path = _write_json(tmp_path, _base())
    code, _, err = _run_main(capsys, ["matrix", "--params", str(path), "--translation", "1", "2", "3"])
    assert code == 2 and "--translation" in err
    code, _, err = _run_main(capsys, ["matrix", "--params", str(path), "--scale", "2"])
    assert code == 2 and "--scale" in err
