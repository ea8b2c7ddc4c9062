"""``rotcli fit`` statistics, 2-D fits and ``--format proj`` at the command line.

Oracles: the direct linear 4-parameter solve (2-D), an own σ₀/redundancy from
the printed residuals, pyproj's ``Transformer.from_pipeline`` for the PROJ
step, and ``rotcli transform --params`` for the parameter file.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from cliutil import invoke, run  # noqa: E402  (tests/cli helpers)

rng = np.random.default_rng(5)
N = 12
SRC = rng.uniform(-50, 50, size=(N, 3))
A = np.radians(33.0)
RZ = np.array([[np.cos(A), -np.sin(A), 0], [np.sin(A), np.cos(A), 0], [0, 0, 1]])
TGT = np.array([512000.0, 4251000.0, 110.0]) + 1.000208 * SRC @ RZ.T \
    + rng.normal(size=(N, 3)) * 0.004


def write(path, pts, names=("x", "y", "z")):
    lines = [",".join(("id",) + names)]
    lines += [",".join([f"P{i + 1}", *(repr(float(v)) for v in p)]) for i, p in enumerate(pts)]
    path.write_text("\n".join(lines) + "\n")
    return path


def fields_of(text):
    out = {}
    for line in text.splitlines():
        if line.startswith("id "):
            break
        key, _, value = line.partition(" ")
        out[key] = value
    return out


def rows_of(text):
    lines = text.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("id "))
    return lines[i].split(), [ln.split() for ln in lines[i + 1:]]


@pytest.fixture
def files(tmp_path):
    return write(tmp_path / "s.csv", SRC), write(tmp_path / "t.csv", TGT)


def test_sigma0_redundancy_and_rmse_split(files):
    res = invoke("fit", *files, "--by-order")
    assert res.exit_code == 0, res.output
    f = fields_of(res.stdout)
    header, rows = rows_of(res.stdout)
    assert header == ["id", "dx", "dy", "dz", "d", "outlier"]
    d = np.array([[float(v) for v in r[1:4]] for r in rows])
    assert int(f["redundancy"]) == 3 * N - 7
    assert float(f["sigma0"]) == pytest.approx(np.sqrt((d ** 2).sum() / (3 * N - 7)), rel=1e-12)
    assert float(f["rmse_horizontal"]) == pytest.approx(np.sqrt((d[:, :2] ** 2).sum(1).mean()))
    assert float(f["rmse_vertical"]) == pytest.approx(np.sqrt((d[:, 2] ** 2).mean()))
    assert len(f["std_translation"].split()) == 3 and len(f["std_opk"].split()) == 3
    assert float(f["scale_ppm"]) == pytest.approx((float(f["scale"]) - 1) * 1e6)


def test_std_devs_follow_the_output_unit(files):
    deg = fields_of(invoke("fit", *files, "--by-order").stdout)
    sec = fields_of(invoke("fit", *files, "--by-order", "--units", "arcsec").stdout)
    mgon = fields_of(invoke("fit", *files, "--by-order", "--units", "mgon").stdout)
    d = np.array(deg["std_opk"].split(), float)
    assert np.array(sec["std_opk"].split(), float) == pytest.approx(d * 3600, rel=1e-12)
    assert np.array(mgon["std_opk"].split(), float) == pytest.approx(d / 0.9 * 1000, rel=1e-12)
    assert np.array(sec["opk"].split(), float) == pytest.approx(
        np.array(deg["opk"].split(), float) * 3600, rel=1e-12)


def test_outlier_flag(tmp_path):
    tgt = TGT.copy()
    tgt[6, 0] += 0.2
    s, t = write(tmp_path / "s.csv", SRC), write(tmp_path / "t.csv", tgt)
    res = invoke("fit", s, t, "--by-order")
    f = fields_of(res.stdout)
    _, rows = rows_of(res.stdout)
    assert [r[-1] for r in rows] == ["1" if i == 6 else "0" for i in range(N)]
    assert f["outliers"] == "1" and f["outlier_k"] == "3.0"
    p = json.loads(invoke("fit", s, t, "--by-order", "--format", "json").stdout)
    assert p["outliers"] == ["7"] and p["redundancy"] == 3 * N - 7
    loose = fields_of(invoke("fit", s, t, "--by-order", "--outlier-k", "1000").stdout)
    assert loose["outliers"] == "0"
    assert invoke("fit", s, t, "--outlier-k", "0").exit_code == 2


def test_parameter_file_keeps_statistics_and_is_read_back(tmp_path, files, capfd):
    params = tmp_path / "p.json"
    assert invoke("fit", *files, "--by-order", "-o", params).exit_code == 0
    p = json.loads(params.read_text())
    assert set(p["std"]) == {"tx", "ty", "tz", "omega", "phi", "kappa", "scale_ppm"}
    assert {"sigma0", "redundancy", "rmse_horizontal", "rmse_vertical", "outlier_k",
            "outliers"} <= set(p)
    res = invoke("transform", files[0], "--params", params)
    assert res.exit_code == 0, res.output
    p["sigma_0"] = 1.0   # a typo is still refused
    params.write_text(json.dumps(p))
    code, _, err = run(capfd, "transform", files[0], "--params", params)
    assert code == 1 and "unknown key 'sigma_0'" in err


def test_precision_per_quantity(files):
    f = fields_of(invoke("fit", *files, "--by-order", "--precision", "3").stdout)
    assert len(f["translation"].split()[0].split(".")[1]) == 3
    # a 100 m network at mm: the scale needs 1e-5 relative and more, never 1.0002
    scale = f["scale"]
    assert len(scale.split(".")[1]) >= 6 and float(scale) == pytest.approx(1.000208, abs=3e-5)
    assert len(f["opk"].split()[0].split(".")[1]) >= 5      # degrees: 1e-5° ≈ 0.01 mm at 50 m


def test_format_proj_equals_pyproj(files):
    pyproj = pytest.importorskip("pyproj")
    res = invoke("fit", *files, "--by-order", "--format", "proj")
    assert res.exit_code == 0, res.output
    text = res.stdout.strip()
    assert text.startswith("+proj=helmert") and "+convention=position_vector" in text
    t = pyproj.Transformer.from_pipeline(text)
    got = np.column_stack(t.transform(SRC[:, 0], SRC[:, 1], SRC[:, 2]))
    p = json.loads(invoke("fit", *files, "--by-order", "--format", "json").stdout)
    want = np.array(p["translation"]) + p["scale"] * SRC @ np.array(p["matrix"]).T
    assert np.max(np.abs(got - want)) <= 1e-6


# --------------------------------------------------------------- 2-D

def linear_4param(x, X):
    """Direct solve of X = c + a·x − b·y, Y = d + b·x + a·y; the target's mean is
    taken out first (an exact shift) so that UTM-size numbers keep their digits."""
    shift = X.mean(axis=0)
    X = X - shift
    n = len(x)
    M = np.zeros((2 * n, 4))
    M[0::2] = np.column_stack([np.ones(n), np.zeros(n), x[:, 0], -x[:, 1]])
    M[1::2] = np.column_stack([np.zeros(n), np.ones(n), x[:, 1], x[:, 0]])
    (c, d, a, b), *_ = np.linalg.lstsq(M, X.reshape(-1), rcond=None)
    return np.array([c, d]) + shift, np.degrees(np.arctan2(b, a)), np.hypot(a, b)


@pytest.mark.parametrize("how", [("-c", "x,y"), ("--2d",)])
def test_plane_fit(tmp_path, files, how):
    res = invoke("fit", *files, "--by-order", *how)
    assert res.exit_code == 0, res.output
    f = fields_of(res.stdout)
    header, rows = rows_of(res.stdout)
    assert header == ["id", "dx", "dy", "d", "outlier"]
    t, alpha, s = linear_4param(SRC[:, :2], TGT[:, :2])
    assert float(f["angle"]) == pytest.approx(alpha, abs=1e-9)
    assert float(f["scale"]) == pytest.approx(s, abs=1e-12)
    assert np.array(f["translation"].split(), float) == pytest.approx(t, abs=1e-5)
    assert int(f["redundancy"]) == 2 * N - 4 and "rmse_vertical" not in f
    # the parameter file reproduces the fit on 2-D points
    params = tmp_path / "p2.json"
    assert invoke("fit", *files, "--by-order", *how, "-o", params).exit_code == 0
    out = invoke("transform", files[0], "-c", "x,y", "--params", params)
    assert out.exit_code == 0, out.output
    got = np.array([[float(v) for v in ln.split(",")[1:3]] for ln in out.stdout.splitlines()[1:]])
    want = TGT[:, :2] - np.array([[float(v) for v in r[1:3]] for r in rows])
    assert np.max(np.abs(got - want)) <= 1e-6


def test_plane_fit_proj_step_is_pyproj_2d_helmert(files):
    pyproj = pytest.importorskip("pyproj")
    res = invoke("fit", *files, "--by-order", "--2d", "--format", "proj")
    text = res.stdout.strip()
    assert "+theta=" in text
    t = pyproj.Transformer.from_pipeline(text)
    x, y, _ = t.transform(SRC[:, 0], SRC[:, 1], np.zeros(N))
    tt, alpha, s = linear_4param(SRC[:, :2], TGT[:, :2])
    a = np.radians(alpha)
    want = tt + s * SRC[:, :2] @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]).T
    assert np.max(np.abs(np.column_stack([x, y]) - want)) <= 1e-5


def test_mixed_dimensions_are_an_error(tmp_path, files, capfd):
    t2 = write(tmp_path / "t2.csv", TGT[:, :2], names=("x", "y"))
    code, out, err = run(capfd, "fit", files[0], t2, "--by-order")
    assert code == 1 and "coordinate columns" in err and out == ""
