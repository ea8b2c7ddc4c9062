"""``rotcli fit`` pairs points by a column both files share (issue 9 item 4).

The truth is a scipy rotation with a scale and a UTM-size translation, exact (no noise):
a fit on correctly paired points has an rmse at rounding level; on wrongly paired
points it has metres.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as SciRot

from cliutil import invoke, run  # noqa: E402  (tests/cli helpers)

R_TRUE = SciRot.from_euler("XYZ", [1.5, -2.0, 33.0], degrees=True).as_matrix()
T_TRUE = np.array([512034.5, 4250987.25, 123.5])
S_TRUE = 1.0003
N = 12
rng = np.random.default_rng(20261221)
SRC = rng.uniform(-60, 60, size=(N, 3))
TGT = T_TRUE + S_TRUE * SRC @ R_TRUE.T
NOTE = "rotcli: pairing points by the column '{}' that both files share (--by-order pairs by row order)\n"


def write(path, header, rows):
    path.write_text("\n".join([",".join(header)] + [",".join(map(str, r)) for r in rows]) + "\n")
    return path


def rows_of(ids, pts, *extra):
    return [[i, *map(repr, p.tolist()), *(e[k] for e in extra)]
            for k, (i, p) in enumerate(zip(ids, pts))]


IDS = [f"B{k:02d}" for k in range(N)]
PERM = rng.permutation(N)


@pytest.fixture
def shuffled(tmp_path):
    src = write(tmp_path / "site.csv", ["id", "x", "y", "z"], rows_of(IDS, SRC))
    tgt = write(tmp_path / "grid.csv", ["id", "E", "N", "H"],
                rows_of([IDS[k] for k in PERM], TGT[PERM]))
    return src, tgt


def fit_json(*args, input=None):
    res = invoke("fit", *args, "--format", "json", input=input)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), res.stderr


def test_shuffled_target_pairs_by_the_shared_id(shuffled):
    p, err = fit_json(*shuffled)
    assert err == NOTE.format("id")
    assert p["rmse"] < 1e-6 and p["points"] == N
    np.testing.assert_allclose(p["matrix"], R_TRUE, rtol=0, atol=1e-10)
    np.testing.assert_allclose(p["translation"], T_TRUE, rtol=0, atol=1e-5)
    assert p["scale"] == pytest.approx(S_TRUE, abs=1e-10)
    # --by-order forces row order: the shuffled rows give a bad fit, and no note
    bad, err = fit_json(*shuffled, "--by-order")
    assert err == "" and bad["rmse"] > 1.0
    # --id gives the same pairing, without the note
    same, err = fit_json(*shuffled, "--id", "id")
    assert err == "" and same["matrix"] == p["matrix"]


def test_residual_ids_and_stdin_target(shuffled):
    src, tgt = shuffled
    res = invoke("fit", src, "-", input=tgt.read_bytes())
    assert res.exit_code == 0, res.output
    assert res.stderr == NOTE.format("id")
    body = res.stdout.split("id dx dy dz d outlier\n", 1)[1].splitlines()
    assert [line.split(" ")[0] for line in body] == IDS   # SOURCE order, by id
    assert max(abs(float(v)) for line in body for v in line.split(" ")[1:5]) < 1e-6


def test_names_match_case_insensitively_in_source_order(tmp_path):
    codes = [f"C{(7 * k) % N}" for k in range(N)]
    src = write(tmp_path / "s.csv", ["Name", "x", "y", "z", "code"], rows_of(IDS, SRC, codes))
    tgt = write(tmp_path / "t.csv", ["code", "E", "N", "H", "NAME"],
                [[codes[k], *map(repr, TGT[k].tolist()), IDS[k]] for k in PERM])
    p, err = fit_json(src, tgt)
    assert err == NOTE.format("Name") and p["rmse"] < 1e-6


def test_a_column_with_repeated_values_is_not_an_id(tmp_path):
    # 'code' is shared but repeats in SOURCE; 'id' exists only in SOURCE: row order
    codes = ["CP" if k % 2 else "TP" for k in range(N)]
    src = write(tmp_path / "s.csv", ["id", "x", "y", "z", "code"], rows_of(IDS, SRC, codes))
    tgt = write(tmp_path / "t.csv", ["E", "N", "H", "code"],
                [[*map(repr, TGT[k].tolist()), f"U{k}"] for k in range(N)])
    p, err = fit_json(src, tgt)
    assert err == "" and p["rmse"] < 1e-6
    # unique in SOURCE but repeated in TARGET: row order as well
    tgt2 = write(tmp_path / "t2.csv", ["E", "N", "H", "code"],
                 [[*map(repr, TGT[k].tolist()), "X" if k < 2 else f"U{k}"] for k in range(N)])
    src2 = write(tmp_path / "s2.csv", ["x", "y", "z", "code"],
                 [[*map(repr, SRC[k].tolist()), f"U{k}"] for k in range(N)])
    p, err = fit_json(src2, tgt2)
    assert err == "" and p["rmse"] < 1e-6


def test_coordinate_and_weight_columns_are_never_ids(tmp_path):
    # TARGET names its coordinates x,y,z like SOURCE; the weights column 'w' is shared
    # and unique: neither pairs, so row order (the rows are in the same order here)
    w = [str(1.0 + k / 10) for k in range(N)]
    src = write(tmp_path / "s.csv", ["x", "y", "z", "w"],
                [[*map(repr, SRC[k].tolist()), w[k]] for k in range(N)])
    tgt = write(tmp_path / "t.csv", ["x", "y", "z", "w"],
                [[*map(repr, TGT[k].tolist()), w[k]] for k in range(N)])
    p, err = fit_json(src, tgt, "--weights", "w")
    assert err == "" and p["rmse"] < 1e-6


def test_no_header_pairs_by_row_order(tmp_path):
    src = write(tmp_path / "s.csv", ["1.0", "2.0", "3.0"], [list(map(repr, p)) for p in SRC.tolist()])
    tgt = write(tmp_path / "t.csv", ["4.0", "5.0", "6.0"], [list(map(repr, p)) for p in TGT.tolist()])
    src.write_text("\n".join(src.read_text().splitlines()[1:]) + "\n")
    tgt.write_text("\n".join(tgt.read_text().splitlines()[1:]) + "\n")
    p, err = fit_json(src, tgt)
    assert err == "" and p["rmse"] < 1e-6


def test_shared_ids_that_do_not_match_are_an_error_that_points_to_by_order(capfd, tmp_path):
    src = write(tmp_path / "s.csv", ["id", "x", "y", "z"], rows_of(IDS, SRC))
    other = [f"Q{k}" for k in range(N)]
    tgt = write(tmp_path / "t.csv", ["id", "E", "N", "H"], rows_of(other, TGT))
    code, out, err = run(capfd, "fit", src, tgt)
    assert code == 1 and out == ""
    lines = err.splitlines()
    assert lines[0] + "\n" == NOTE.format("id")
    assert lines[1].startswith(f"rotcli: error: {src}:2: id 'B00' is not in {tgt}")
    assert "--by-order" in lines[1] and len(lines) == 2


def test_by_order_and_id_together_is_a_usage_error(capfd, shuffled):
    code, out, err = run(capfd, "fit", *shuffled, "--by-order", "--id", "id")
    assert code == 2 and out == "" and "--by-order" in err and "Traceback" not in err
