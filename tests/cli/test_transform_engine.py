"""`rotcli transform` and the engine's affine path: the CLI hands the engine a map
that says its affine steps, and sets the BLAS threads before numpy loads."""

import os
import subprocess
import sys

import numpy as np
import pytest

from rotcli.cli.commands.transform import TransformRecipe
from rotcli.math.rotation import Rotation
from rotcli.math.similarity import Similarity
from rotcli.math.steps import PointMap

from cliutil import invoke  # noqa: E402  (tests/cli helpers)


@pytest.mark.parametrize("inverse", [False, True])
def test_the_recipe_is_a_point_map_with_the_similaritys_steps(inverse):
    sim = Similarity(Rotation.from_opk([10, -20, 30]), translation=(1.0, 2.0, 3.0), scale=1.5)
    f = TransformRecipe(sim, inverse).make()
    assert isinstance(f, PointMap)
    pts = np.random.default_rng(1).normal(0, 100, (50, 3))
    steps = f.affine_steps(3)
    assert steps.divide == inverse and (steps.pre is not None) == inverse
    assert np.array_equal(steps.apply(pts), f(pts))
    assert np.array_equal(f(pts), sim.apply(pts, inverse=inverse))
    assert f.affine_steps(4) is None


def test_a_plane_rotation_on_three_columns_has_no_steps_but_the_error():
    """No steps for a map that cannot take k-D points: the columns check says why."""
    f = TransformRecipe(Similarity(Rotation.from_opk([5, 0, 30])), False).make()
    assert f.affine_steps(2) is None and f.affine_steps(3) is not None


def test_transform_output_is_the_seed_formula(tmp_path):
    src = tmp_path / "p.csv"
    src.write_text("id,x,y,z\nA,1000.125,2000.5,30.25\nB,-5,6,7e2\n")
    res = invoke("transform", str(src), "--opk", "1.5", "-2", "33", "--translation", "10",
                 "20", "30", "--scale", "1.0001")
    assert res.exit_code == 0, res.output
    out = res.stdout
    r = Rotation.from_opk([1.5, -2, 33]).as_matrix().tolist()
    lines = out.splitlines()
    assert lines[0] == "id,x,y,z"
    for line, x in zip(lines[1:], ([1000.125, 2000.5, 30.25], [-5.0, 6.0, 700.0])):
        want = [repr(((r[i][0] * x[0] + r[i][1] * x[1]) + r[i][2] * x[2]) * 1.0001 + t)
                for i, t in enumerate((10.0, 20.0, 30.0))]
        assert line.split(",")[1:] == want


@pytest.mark.parametrize("given", [None, "3"])
def test_the_cli_sets_one_blas_thread_unless_told(given):
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if given:
        env["OPENBLAS_NUM_THREADS"] = given
    code = ("import sys, os; import rotcli.cli.main; "
            "print('numpy' in sys.modules, os.environ['OPENBLAS_NUM_THREADS'])")
    got = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert got == ["False", given or "1"]
