"""Issue 9 item 5: no written number is ever a negative zero, in any command."""

import re

from cliutil import invoke

# a '-' directly before a number that is all zeros: -0, -0.0, -0.000, -0,00
NEG_ZERO = re.compile(r"(?<![0-9.eE])-0+(?:[.,]0*)?(?![0-9.eE])")


def test_the_pattern_finds_negative_zeros_only():
    assert NEG_ZERO.search("1 -0.000 2") and NEG_ZERO.search("[-0.0, 1]") and NEG_ZERO.search("-0,00")
    assert not NEG_ZERO.search("-0.001 1e-05 -10.0 0.0 2e-0")


def test_one_shot_outputs(tmp_path):
    runs = [("matrix", "--opk", "0", "0", "0"), ("matrix", "--opk", "0", "0", "180"),
            ("matrix", "--opk", "0", "0", "0", "--format", "json"),
            ("matrix", "--opk", "0", "0", "180", "--format", "csv", "--precision", "3"),
            ("convert", "--opk", "0", "0", "180", "--to", "all"),
            ("convert", "--opk", "0", "0", "180", "--to", "all", "--precision", "3"),
            ("convert", "--opk", "-0.00001", "0", "0", "--to", "opk", "--precision", "3"),
            ("convert", "--quat", "1", "0", "0", "0", "--to", "all")]
    for args in runs:
        res = invoke(*args)
        assert res.exit_code == 0, (args, res.output)
        assert not NEG_ZERO.search(res.stdout), (args, res.stdout)


def test_point_files_and_batch_convert(tmp_path):
    pts = tmp_path / "pts.csv"
    pts.write_text("id,x,y,z\nA,0,0,0\nB,-0.0001,0.00004,-0.0\nC,1,2,3\n")
    for extra in ([], ["--precision", "3"], ["--precision", "0"]):
        res = invoke("transform", pts, "--opk", "0", "0", "180", *extra)
        assert res.exit_code == 0, res.output
        assert not NEG_ZERO.search(res.stdout), res.stdout
    # values that round to zero at 3 decimals lose their sign; others keep it
    res = invoke("transform", pts, "--opk", "0", "0", "180", "--precision", "3")
    assert res.stdout.splitlines()[2:] == ["B,0.000,0.000,0.000", "C,-1.000,-2.000,3.000"]
    poses = tmp_path / "poses.csv"
    poses.write_text("name,omega,phi,kappa\nP,0,0,180\nQ,-0.0,0,0\n")
    for extra in ([], ["--precision", "3"]):
        res = invoke("convert", poses, "--from", "opk", "--to", "quat", *extra)
        assert res.exit_code == 0, res.output
        assert not NEG_ZERO.search(res.stdout), res.stdout
