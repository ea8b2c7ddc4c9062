"""The README's Quickstart example runs from a fresh copy of examples/ and makes survey sense.

The command line is taken from the README itself (the Quickstart's first line, without
its `pip install . &&`), run by the shell in an empty directory holding a copy of
examples/, with `rotcli` being this interpreter's `python -m rotcli`.  The oracle is an
own least-squares similarity (Umeyama's SVD method in numpy) on the example files,
never rotcli's output.
"""

from __future__ import annotations

import csv
import io
import json
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def quickstart_line() -> str:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split("## Quickstart", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    first = [line for line in block.strip().splitlines() if line.strip()][0]
    assert first.startswith("pip install . && "), first
    return first[len("pip install . && "):]


def read(path: Path, names):
    rows = [r for r in csv.reader(io.StringIO(path.read_text())) if r and not r[0].startswith("#")]
    head = rows[0]
    cols = [head.index(n) for n in names]
    return {r[0]: [float(r[c]) for c in cols] for r in rows[1:]}, rows


def umeyama(x, X):
    mx, mX = x.mean(0), X.mean(0)
    xc, Xc = x - mx, X - mX
    U, D, Vt = np.linalg.svd(Xc.T @ xc / len(x))
    S = np.diag([1.0, 1.0, np.sign(np.linalg.det(U) * np.linalg.det(Vt))])
    Rm = U @ S @ Vt
    s = np.trace(np.diag(D) @ S) / (xc ** 2).sum(1).mean()
    return Rm, mX - s * Rm @ mx, s


def test_quickstart_fits_the_site_to_the_grid_and_moves_the_detail_points(tmp_path):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    rotcli = f"{shlex.quote(sys.executable)} -m rotcli"
    line = " ".join(rotcli if word == "rotcli" else word for word in quickstart_line().split(" "))
    proc = subprocess.run(["bash", "-c", f"set -e; {line}"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    # the grid file lists the control points in another order: paired by id, and said so
    assert "pairing points by the column 'id'" in proc.stderr
    assert "Traceback" not in proc.stderr

    site, _ = read(ROOT / "examples" / "site_control.csv", ["x", "y", "z"])
    grid, _ = read(ROOT / "examples" / "grid_control.csv", ["E", "N", "H"])
    ids = sorted(site)
    assert sorted(grid) == ids and len(ids) >= 6
    x = np.array([site[i] for i in ids])
    X = np.array([grid[i] for i in ids])
    Rm, T, s = umeyama(x, X)

    params = json.loads((tmp_path / "site_to_grid.json").read_text())
    np.testing.assert_allclose(params["matrix"], Rm, rtol=0, atol=1e-9)
    np.testing.assert_allclose(params["translation"], T, rtol=0, atol=1e-4)
    assert abs(params["scale"] - s) < 1e-10
    # survey sense: a levelled instrument, a grid bearing, a UTM-like scale, mm residuals
    omega, phi, kappa = params["opk"]
    assert abs(omega) < 0.05 and abs(phi) < 0.05 and -25 < kappa < -18
    assert 0.9990 < params["scale"] < 1.0010
    assert params["rmse"] < 0.02 and params["points"] == len(ids)

    # the detail points, transformed with those parameters, printed to 3 decimals
    pts, rows = read(ROOT / "examples" / "site_points.csv", ["x", "y", "z"])
    out = list(csv.reader(io.StringIO(proc.stdout.split("id,x,y,z,code,note\n", 1)[1])))
    assert [r[0] for r in out] == [r[0] for r in rows[1:]]
    assert [r[4:] for r in out] == [r[4:] for r in rows[1:]]   # codes and notes untouched
    expect = T + s * np.array([pts[r[0]] for r in out]) @ Rm.T
    got = np.array([[float(v) for v in r[1:4]] for r in out])
    assert all(len(v.split(".")[1]) == 3 for r in out for v in r[1:4])
    np.testing.assert_allclose(got, expect, rtol=0, atol=0.0005 + 1e-9)
    # absolute UTM coordinates and heights of a few tens of metres, near the control
    assert np.all(np.abs(got[:, :2] - X[:, :2].mean(0)) < 500)
    assert np.all((got[:, 2] > 50) & (got[:, 2] < 200))
