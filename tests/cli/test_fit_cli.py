"""``rotcli fit`` at the command line: recovery of a known similarity, outputs, degenerate input.

The truth is a scipy random rotation with a scale and a UTM-size translation;
the oracle for noisy data is our own weighted Umeyama/Horn solution in numpy
(SVD of the cross-covariance), never rotcli's output.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot


from cliutil import invoke, run  # noqa: E402  (tests/cli helpers)

ROT = SciRot.random(random_state=7)
R_TRUE = ROT.as_matrix()
S_TRUE = 1.0004
T_TRUE = np.array([512034.5, 4250987.25, 123.5])
N = 30
rng = np.random.default_rng(11)
SRC = rng.uniform(-80, 80, size=(N, 3))
NOISE = rng.normal(scale=2e-3, size=(N, 3))
TGT = T_TRUE + S_TRUE * SRC @ R_TRUE.T + NOISE


# ------------------------------------------------------------------ helpers
PAIRED_BY_ID = "rotcli: pairing points by the column 'id' that both files share (--by-order pairs by row order)\n"


def write_points(path: Path, pts, *, ids=None, names=("x", "y", "z"), extra=None):
    ids = [f"P{i + 1}" for i in range(len(pts))] if ids is None else ids
    head = ["id", *names] + ([extra[0]] if extra else [])
    lines = [",".join(head)]
    for i, (ident, p) in enumerate(zip(ids, np.asarray(pts).tolist())):
        fields = [ident, *(repr(v) for v in p)]
        if extra:
            fields.append(repr(float(extra[1][i])))
        lines.append(",".join(fields))
    path.write_text("\n".join(lines) + "\n")
    return path


def umeyama(x, X, w=None, with_scale=True):
    """Own numpy oracle: weighted least squares X ≈ T + s·R·x, det R = +1."""
    w = np.ones(len(x)) if w is None else np.asarray(w, float)
    w = w / w.sum()
    mx, mX = w @ x, w @ X
    xc, Xc = x - mx, X - mX
    cov = (Xc * w[:, None]).T @ xc
    U, D, Vt = np.linalg.svd(cov)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1
    Rm = U @ S @ Vt
    s = np.trace(np.diag(D) @ S) / (w @ (xc ** 2).sum(1)) if with_scale else 1.0
    T = mX - s * Rm @ mx
    return Rm, T, s


def parse_text(out: str):
    lines = out.splitlines()
    fields = {}
    i = 0
    while not lines[i].startswith("id "):
        key, _, rest = lines[i].partition(" ")
        fields[key] = rest
        i += 1
    assert lines[i] == "id dx dy dz d outlier"
    rows = [ln.split(" ") for ln in lines[i + 1:]]
    return fields, rows


def opk_matrix(opk_deg):
    return SciRot.from_euler("XYZ", opk_deg, degrees=True).as_matrix()


@pytest.fixture
def files(tmp_path):
    src = write_points(tmp_path / "src.csv", SRC)
    tgt = write_points(tmp_path / "tgt.csv", TGT, names=("E", "N", "H"))
    return src, tgt


# ------------------------------------------------------------------ recovery
def test_text_output_recovers_the_similarity(files):
    res = invoke("fit", *files)
    assert res.exit_code == 0, res.output
    # both files carry the same unique ids: paired by them, and said so
    assert res.stderr == PAIRED_BY_ID
    fields, rows = parse_text(res.stdout)
    assert set(fields) == {"opk", "units", "quat", "translation", "scale", "scale_ppm",
                           "sigma0", "redundancy", "std_translation", "std_opk",
                           "std_scale_ppm", "rmse", "rmse_horizontal", "rmse_vertical",
                           "max_residual", "points", "outlier_k", "outliers"}
    assert fields["units"] == "deg" and fields["points"] == str(N)
    R_own, T_own, s_own = umeyama(SRC, TGT)
    R_opk = opk_matrix([float(v) for v in fields["opk"].split()])
    q = np.array([float(v) for v in fields["quat"].split()])
    assert q[0] >= 0
    R_q = SciRot.from_quat(q, scalar_first=True).as_matrix()
    T = np.array([float(v) for v in fields["translation"].split()])
    s = float(fields["scale"])
    # the least-squares solution, to rounding ...
    for Rm in (R_opk, R_q):
        np.testing.assert_allclose(Rm, R_own, rtol=0, atol=1e-10)
    np.testing.assert_allclose(T, T_own, rtol=0, atol=1e-6)
    assert s == pytest.approx(s_own, abs=1e-12)
    # ... and close to the truth (noise 2 mm over ±80 m)
    np.testing.assert_allclose(R_q, R_TRUE, rtol=0, atol=1e-4)
    np.testing.assert_allclose(T, T_TRUE, rtol=0, atol=0.02)
    assert s == pytest.approx(S_TRUE, abs=1e-4)
    # residuals X − (T + s·R·x), per point, by the shared id (by row number with --by-order)
    resid = TGT - (T_own + s_own * SRC @ R_own.T)
    assert [r[0] for r in rows] == [f"P{i + 1}" for i in range(N)]
    _, by_order = parse_text(invoke("fit", *files, "--by-order").stdout)
    assert [r[0] for r in by_order] == [str(i + 1) for i in range(N)]
    got = np.array([[float(v) for v in r[1:]] for r in rows])
    np.testing.assert_allclose(got[:, :3], resid, rtol=0, atol=1e-6)
    np.testing.assert_allclose(got[:, 3], np.linalg.norm(resid, axis=1), rtol=0, atol=1e-6)
    assert float(fields["rmse"]) == pytest.approx(np.sqrt((resid ** 2).sum(1).mean()), abs=1e-7)
    assert float(fields["max_residual"]) == pytest.approx(np.linalg.norm(resid, axis=1).max(),
                                                          abs=1e-7)


def test_noise_free_is_exact(tmp_path):
    src = write_points(tmp_path / "s.csv", SRC)
    tgt = write_points(tmp_path / "t.csv", T_TRUE + S_TRUE * SRC @ R_TRUE.T)
    res = invoke("fit", src, tgt, "--format", "json")
    assert res.exit_code == 0, res.output
    p = json.loads(res.stdout)
    np.testing.assert_allclose(p["matrix"], R_TRUE, rtol=0, atol=1e-11)
    np.testing.assert_allclose(p["translation"], T_TRUE, rtol=0, atol=1e-7)
    assert p["scale"] == pytest.approx(S_TRUE, abs=1e-12)
    assert p["rmse"] < 1e-8 and p["max_residual"] < 1e-8


def test_units_gon(files):
    res = invoke("fit", *files, "--units", "gon")
    fields, _ = parse_text(res.stdout)
    assert fields["units"] == "gon"
    opk = np.array([float(v) for v in fields["opk"].split()]) * 360 / 400
    np.testing.assert_allclose(opk_matrix(opk), umeyama(SRC, TGT)[0], rtol=0, atol=1e-10)


def test_pair_by_id_with_shuffled_target(tmp_path):
    ids = [f"pt{i:02d}" for i in range(N)]
    perm = rng.permutation(N)
    src = write_points(tmp_path / "s.csv", SRC, ids=ids)
    tgt = write_points(tmp_path / "t.csv", TGT[perm], ids=[ids[i] for i in perm])
    res = invoke("fit", src, tgt, "--id", "id", "--format", "json")
    assert res.exit_code == 0, res.output
    p = json.loads(res.stdout)
    R_own, T_own, s_own = umeyama(SRC, TGT)
    np.testing.assert_allclose(p["matrix"], R_own, rtol=0, atol=1e-10)
    np.testing.assert_allclose(p["translation"], T_own, rtol=0, atol=1e-6)
    # row order on the shuffled file is a different (bad) fit
    bad = json.loads(invoke("fit", src, tgt, "--by-order", "--format", "json").stdout)
    assert bad["rmse"] > 1.0
    # the residual rows carry the ids, in SOURCE order
    text = invoke("fit", src, tgt, "--id", "id")
    _, rows = parse_text(text.stdout)
    assert [r[0] for r in rows] == ids
    # --id by index
    idx = invoke("fit", src, tgt, "--id", "1", "--format", "json")
    assert idx.exit_code == 0, idx.output
    np.testing.assert_allclose(json.loads(idx.stdout)["matrix"], R_own, rtol=0, atol=1e-10)


def test_no_scale(files):
    res = invoke("fit", *files, "--no-scale", "--format", "json")
    assert res.exit_code == 0, res.output
    p = json.loads(res.stdout)
    R_own, T_own, _ = umeyama(SRC, TGT, with_scale=False)
    assert p["scale"] == 1.0
    np.testing.assert_allclose(p["matrix"], R_own, rtol=0, atol=1e-10)
    np.testing.assert_allclose(p["translation"], T_own, rtol=0, atol=1e-6)


def test_weights_column_of_source(tmp_path):
    tgt_pts = T_TRUE + S_TRUE * SRC @ R_TRUE.T
    tgt_pts[3] += [5.0, -4.0, 3.0]           # a blunder, switched off by weight 0
    w = np.linspace(0.5, 2.0, N)
    w[3] = 0.0
    src = write_points(tmp_path / "s.csv", SRC, extra=("w", w))
    tgt = write_points(tmp_path / "t.csv", tgt_pts)
    res = invoke("fit", src, tgt, "--weights", "w", "--format", "json")
    assert res.exit_code == 0, res.output
    p = json.loads(res.stdout)
    np.testing.assert_allclose(p["matrix"], R_TRUE, rtol=0, atol=1e-11)
    np.testing.assert_allclose(p["translation"], T_TRUE, rtol=0, atol=1e-7)
    # the switched-off point still shows its residual
    assert p["max_residual"] == pytest.approx(np.linalg.norm([5.0, -4.0, 3.0]), abs=1e-6)
    # with noise: our weighted oracle
    src2 = write_points(tmp_path / "s2.csv", SRC, extra=("w", np.linspace(0.5, 2.0, N)))
    tgt2 = write_points(tmp_path / "t2.csv", TGT)
    p2 = json.loads(invoke("fit", src2, tgt2, "--weights", "5", "--format", "json").stdout)
    R_own, T_own, s_own = umeyama(SRC, TGT, np.linspace(0.5, 2.0, N))
    np.testing.assert_allclose(p2["matrix"], R_own, rtol=0, atol=1e-10)
    np.testing.assert_allclose(p2["translation"], T_own, rtol=0, atol=1e-6)
    assert p2["scale"] == pytest.approx(s_own, abs=1e-12)
    unweighted = umeyama(SRC, TGT)[0]
    assert np.abs(unweighted - R_own).max() > 1e-9   # the weights did something


def test_negative_weight_is_an_error(capfd, tmp_path):
    w = np.ones(N)
    w[2] = -1
    src = write_points(tmp_path / "s.csv", SRC, extra=("w", w))
    tgt = write_points(tmp_path / "t.csv", TGT)
    code, out, err = run(capfd, "fit", src, tgt, "--weights", "w", "--by-order")
    assert code == 1 and out == "" and err.startswith("rotcli: error: ")
    assert len(err.splitlines()) == 1


def test_target_columns(tmp_path):
    src = write_points(tmp_path / "s.csv", SRC)
    # numeric columns before the coordinates, names that are not defaults
    lines = ["id,code,u,v,w"] + [f"P{i + 1},{i * 7},{a!r},{b!r},{c!r}"
                                 for i, (a, b, c) in enumerate(TGT.tolist())]
    tgt = tmp_path / "t.csv"
    tgt.write_text("\n".join(lines) + "\n")
    res = invoke("fit", src, tgt, "--target-columns", "u,v,w", "--format", "json")
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(json.loads(res.stdout)["matrix"], umeyama(SRC, TGT)[0], rtol=0,
                               atol=1e-10)
    by_index = invoke("fit", src, tgt, "--target-columns", "3,4,5", "--format", "json")
    np.testing.assert_allclose(json.loads(by_index.stdout)["matrix"], umeyama(SRC, TGT)[0],
                               rtol=0, atol=1e-10)


def test_json_is_a_parameter_file_and_reproduces_the_target(tmp_path, files):
    src, tgt = files
    res = invoke("fit", src, tgt, "--format", "json")
    assert res.exit_code == 0, res.output
    p = json.loads(res.stdout)
    assert p["rotcli"] == 1 and p["points"] == N
    assert {"matrix", "translation", "scale", "rmse", "max_residual", "points"} <= set(p)
    assert np.linalg.det(p["matrix"]) == pytest.approx(1.0, abs=1e-12)
    # -o writes the same file; nothing else on stdout for json? text still printed
    params = tmp_path / "params.json"
    res_o = invoke("fit", src, tgt, "-o", params)
    assert res_o.exit_code == 0
    assert json.loads(params.read_text()) == p
    # transform SOURCE --params reproduces the target within the residuals
    out = invoke("transform", src, "--params", params)
    assert out.exit_code == 0, out.output
    got = np.array([[float(v) for v in ln.split(",")[1:4]] for ln in out.stdout.splitlines()[1:]])
    d = np.linalg.norm(got - TGT, axis=1)
    assert d.max() <= p["max_residual"] + 1e-6
    assert np.sqrt((d ** 2).mean()) == pytest.approx(p["rmse"], abs=1e-6)
    # and --inverse takes the target back onto the source
    back = invoke("transform", tgt, "--params", params, "--inverse")
    assert back.exit_code == 0, back.output
    got = np.array([[float(v) for v in ln.split(",")[1:4]] for ln in back.stdout.splitlines()[1:]])
    assert np.abs(got - SRC).max() < 0.05
    # exactly x = Rᵀ(X − T)/s with the file's own R, T, s (numpy here, not rotcli)
    R_p, T_p, s_p = np.array(p["matrix"]), np.array(p["translation"]), float(p["scale"])
    want = (TGT - T_p) @ R_p / s_p
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-8 * np.abs(want).max())


def test_residuals_file(tmp_path, files):
    src, tgt = files
    res_file = tmp_path / "res.csv"
    res = invoke("fit", src, tgt, "--id", "id", "--residuals", res_file, "--format", "json")
    assert res.exit_code == 0, res.output
    lines = res_file.read_text().splitlines()
    assert lines[0] == "id,dx,dy,dz,d,outlier"
    rows = [ln.split(",") for ln in lines[1:]]
    assert [r[0] for r in rows] == [f"P{i + 1}" for i in range(N)]
    R_own, T_own, s_own = umeyama(SRC, TGT)
    resid = TGT - (T_own + s_own * SRC @ R_own.T)
    got = np.array([[float(v) for v in r[1:]] for r in rows])
    np.testing.assert_allclose(got[:, :3], resid, rtol=0, atol=1e-6)
    np.testing.assert_allclose(got[:, 3], np.linalg.norm(resid, axis=1), rtol=0, atol=1e-6)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res.csv", "src.csv", "tgt.csv"]


def test_source_from_stdin(files):
    src, tgt = files
    res = invoke("fit", "-", tgt, "--format", "json", input=src.read_text())
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(json.loads(res.stdout)["matrix"], umeyama(SRC, TGT)[0], rtol=0,
                               atol=1e-10)


def test_mirrored_target_gives_a_proper_rotation(tmp_path):
    mirrored = SRC * [1, 1, -1]
    src = write_points(tmp_path / "s.csv", SRC)
    tgt = write_points(tmp_path / "t.csv", mirrored)
    res = invoke("fit", src, tgt, "--format", "json")
    assert res.exit_code == 0, res.output
    p = json.loads(res.stdout)
    m = np.array(p["matrix"])
    assert np.linalg.det(m) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(m.T @ m, np.eye(3), rtol=0, atol=1e-12)
    R_own, _, _ = umeyama(SRC, mirrored)
    np.testing.assert_allclose(m, R_own, rtol=0, atol=1e-9)
    assert p["rmse"] > 1.0   # a mirror is not a similarity


# ------------------------------------------------------------------ degenerate input
def _fail(capfd, *args):
    code, out, err = run(capfd, "fit", *args)
    assert code == 1, err
    assert out == ""
    lines = err.splitlines()
    if lines and lines[0] + "\n" == PAIRED_BY_ID:   # checked by the pairing tests
        lines = lines[1:]
    assert len(lines) == 1 and lines[0].startswith("rotcli: error: "), err
    assert "Traceback" not in err
    return lines[0]


def test_fewer_than_three_pairs(capfd, tmp_path):
    a = write_points(tmp_path / "a.csv", SRC[:2])
    b = write_points(tmp_path / "b.csv", TGT[:2])
    assert "at least 3" in _fail(capfd, a, b)


def test_collinear(capfd, tmp_path):
    line = np.outer(np.linspace(-5, 5, 6), [1.0, 2.0, -0.5]) + [100, 200, 300]
    a = write_points(tmp_path / "a.csv", line)
    b = write_points(tmp_path / "b.csv", line @ R_TRUE.T)
    assert "collinear" in _fail(capfd, a, b)


def test_coincident(capfd, tmp_path):
    same = np.tile([10.0, 20.0, 30.0], (5, 1))
    a = write_points(tmp_path / "a.csv", same)
    b = write_points(tmp_path / "b.csv", SRC[:5])
    assert "coincident" in _fail(capfd, a, b)
    # coincident target too
    assert "coincident" in _fail(capfd, b, a)


def test_different_lengths(capfd, tmp_path):
    a = write_points(tmp_path / "a.csv", SRC)
    b = write_points(tmp_path / "b.csv", TGT[:-1])
    msg = _fail(capfd, a, b, "--by-order")
    assert f"{N} points" in msg and f"{N - 1}" in msg
    # without --by-order the shared ids pair them, and the id that has no partner is named
    msg = _fail(capfd, a, b)
    assert f"{a}:{N + 1}:" in msg and f"'P{N}'" in msg and "--by-order" in msg


def test_ids_that_do_not_match(capfd, tmp_path):
    ids = [f"P{i + 1}" for i in range(N)]
    a = write_points(tmp_path / "a.csv", SRC, ids=ids)
    # SOURCE id missing from TARGET
    b = write_points(tmp_path / "b.csv", TGT, ids=ids[:-1] + ["X99"])
    msg = _fail(capfd, a, b, "--id", "id")
    assert f"{a}:{N + 1}:" in msg and f"'P{N}'" in msg and str(b) in msg
    # TARGET has an id SOURCE lacks (more target rows)
    c = write_points(tmp_path / "c.csv", np.vstack([TGT, [[1.0, 2.0, 3.0]]]),
                     ids=ids + ["EXTRA"])
    msg = _fail(capfd, a, c, "--id", "id")
    assert f"{c}:{N + 2}:" in msg and "'EXTRA'" in msg and f"not in {a}" in msg
    # SOURCE has an id TARGET lacks (more source rows)
    d = write_points(tmp_path / "d.csv", TGT[:-1], ids=ids[:-1])
    msg = _fail(capfd, a, d, "--id", "id")
    assert f"{a}:{N + 1}:" in msg and f"'P{N}'" in msg


def test_duplicate_ids(capfd, tmp_path):
    ids = [f"P{i + 1}" for i in range(N)]
    dup = ids[:]
    dup[5] = "P2"
    a = write_points(tmp_path / "a.csv", SRC, ids=ids)
    b = write_points(tmp_path / "b.csv", TGT, ids=dup)
    msg = _fail(capfd, a, b, "--id", "id")
    assert f"{b}:7:" in msg and "'P2'" in msg and "twice" in msg
    msg = _fail(capfd, b, a, "--id", "id")
    assert f"{b}:7:" in msg and "twice" in msg


def test_unknown_id_column(capfd, files):
    msg = _fail(capfd, *files, "--id", "nope")
    assert "nope" in msg


def test_bad_number_names_the_place(capfd, tmp_path, files):
    src, _ = files
    bad = tmp_path / "bad.csv"
    text = src.read_text().splitlines()
    text[4] = "P4,1.0,xyz,3.0"
    bad.write_text("\n".join(text) + "\n")
    assert _fail(capfd, src, bad) == (f"rotcli: error: {bad}:5: column 'y': cannot parse 'xyz' "
                                      "as a number")


def test_both_stdin_is_usage_error(capfd):
    code, out, err = run(capfd, "fit", "-", "-")
    assert code == 2 and "Traceback" not in err


def test_weights_with_source_on_stdin(tmp_path):
    # SOURCE is read twice for --weights: standard input must still work
    w = np.linspace(0.5, 2.0, N)
    src = write_points(tmp_path / "s.csv", SRC, extra=("w", w))
    tgt = write_points(tmp_path / "t.csv", TGT)
    res = invoke("fit", "-", tgt, "--weights", "w", "--format", "json", input=src.read_bytes())
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(json.loads(res.stdout)["matrix"], umeyama(SRC, TGT, w)[0],
                               rtol=0, atol=1e-10)


@pytest.mark.parametrize("which", ["-o", "--residuals"])
@pytest.mark.parametrize("victim", [0, 1])
def test_outputs_never_overwrite_an_input(capfd, files, which, victim):
    before = [f.read_bytes() for f in files]
    msg = _fail(capfd, *files, which, files[victim])
    assert "refusing to write over the input" in msg
    assert [f.read_bytes() for f in files] == before


def test_params_and_residuals_into_one_file_refused(capfd, tmp_path, files):
    same = tmp_path / "out.txt"
    msg = _fail(capfd, *files, "-o", same, "--residuals", same)
    assert "same file" in msg and not same.exists()


@pytest.mark.parametrize("content", ["", "# nothing here\n", "id,x,y,z\n"])
def test_files_without_points(capfd, tmp_path, content):
    empty = tmp_path / "e.csv"
    empty.write_text(content)
    assert "at least 3" in _fail(capfd, empty, empty)
