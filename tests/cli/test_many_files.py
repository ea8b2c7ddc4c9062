"""Several inputs: --out-dir, --suffix, -j worker processes, failures that lose nothing else."""

from __future__ import annotations

import numpy as np
import pytest

from cliutil import invoke, run  # noqa: E402

OPK = ("--opk", 1.2, -0.7, 35.5, "--translation", -500000, -4250000, 0)


def tiles(tmp_path, n=4, rows=50):
    src = tmp_path / "in"
    src.mkdir()
    rng = np.random.default_rng(3)
    paths = []
    for i in range(n):
        pts = (rng.uniform(0, 1000, (rows, 3)) + [500000, 4250000, 0]).tolist()
        text = "id,x,y,z\n" + "".join(f"P{j},{p[0]!r},{p[1]!r},{p[2]!r}\n"
                                      for j, p in enumerate(pts))
        path = src / f"tile{i}.csv"
        path.write_text(text)
        paths.append(path)
    return paths


def single(path, tmp_path, *extra):
    out = tmp_path / f"single_{path.name}"
    res = invoke("transform", path, *OPK, *extra, "-o", out)
    assert res.exit_code == 0, res.stderr
    return out.read_bytes()


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_out_dir_and_workers_match_single_runs(tmp_path, capsys, jobs):
    paths = tiles(tmp_path)
    code, out, err = run(capsys, "transform", *paths, *OPK, "--out-dir", tmp_path / "out",
                         "-j", jobs)
    assert code == 0 and out == ""
    for p in paths:
        assert (tmp_path / "out" / p.name).read_bytes() == single(p, tmp_path)
    assert err.splitlines()[-1].startswith("rotcli: 4 files: 4 written, 0 failed, 200 points, ")


def test_glob_and_suffix(tmp_path, capsys):
    paths = tiles(tmp_path, n=3)
    code, _, err = run(capsys, "transform", str(tmp_path / "in" / "tile*.csv"), *OPK,
                       "--out-dir", tmp_path / "out", "--suffix", "_grid", "-j", 1)
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == \
        ["tile0_grid.csv", "tile1_grid.csv", "tile2_grid.csv"]
    assert (tmp_path / "out" / "tile1_grid.csv").read_bytes() == single(paths[1], tmp_path)


def test_glob_matching_nothing(tmp_path, capsys):
    code, _, err = run(capsys, "transform", str(tmp_path / "nope*.csv"), *OPK,
                       "--out-dir", tmp_path / "out")
    assert code == 1
    assert err == f"rotcli: error: {tmp_path / 'nope*.csv'}: no file matches this pattern\n"
    assert not (tmp_path / "out").exists()


def test_failures_do_not_lose_the_others(tmp_path, capsys):
    paths = tiles(tmp_path, n=3)
    bad = tmp_path / "in" / "bad.csv"
    bad.write_text("x,y,z\n1,2,3\n4,5,abc\n")
    missing = tmp_path / "in" / "missing.csv"
    code, _, err = run(capsys, "transform", *paths, bad, missing, *OPK, "--out-dir",
                       tmp_path / "out", "-j", 2)
    assert code == 1
    assert f"rotcli: error: {bad}:3: column 'z': cannot parse 'abc' as a number\n" in err
    assert f"rotcli: error: {missing}: " in err
    assert "rotcli: 5 files: 3 written, 2 failed, 150 points" in err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == \
        ["tile0.csv", "tile1.csv", "tile2.csv"]   # nothing half-written, no temporary files


def test_same_output_name_twice_is_an_error(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    (a / "t.csv").write_text("x,y,z\n1,2,3\n")
    (b / "t.csv").write_text("x,y,z\n1,2,3\n")
    res = invoke("transform", a / "t.csv", b / "t.csv", *OPK, "--out-dir", tmp_path / "out")
    assert res.exit_code == 2 and "would both be written to" in res.stderr
    assert not (tmp_path / "out").exists()


def test_out_dir_over_the_inputs_is_refused(tmp_path, capsys):
    paths = tiles(tmp_path, n=2)
    code, _, err = run(capsys, "transform", *paths, *OPK, "--out-dir", tmp_path / "in")
    assert code == 1 and "refusing to write over the input file" in err


@pytest.mark.parametrize("args,message", [
    (("IN", "IN2"), "several inputs need --out-dir DIR"),
    (("IN", "IN2", "--out-dir", "OUT", "-o", "x.csv"), "-o is for one input"),
    (("IN", "--suffix", "_a"), "--suffix goes with --out-dir"),
    (("IN", "-j", "2"), "-j/--jobs goes with --out-dir"),
    (("-", "--out-dir", "OUT"), "standard input cannot be written to --out-dir"),
])
def test_usage_errors(tmp_path, args, message):
    paths = tiles(tmp_path, n=2)
    names = {"IN": str(paths[0]), "IN2": str(paths[1]), "OUT": str(tmp_path / "out")}
    res = invoke("transform", *[names.get(a, a) for a in args], *OPK)
    assert res.exit_code == 2 and message in res.stderr


def test_many_las_files_with_workers(tmp_path, capsys):
    laspy = pytest.importorskip("laspy")
    from tests.lasutil import make_las, xyz

    srcs = [make_las(tmp_path / f"t{i}.laz", n=100, seed=i) for i in range(3)]
    code, _, err = run(capsys, "reproject", *srcs, "--from-crs", "EPSG:32633", "--to-crs",
                       "EPSG:25833", "--out-dir", tmp_path / "out", "-j", 2)
    assert code == 0, err
    assert "3 files: 3 written, 0 failed, 300 points" in err
    assert "LAS/LAZ largest quantisation error" in err
    for s in srcs:
        res = invoke("reproject", s, "--from-crs", "EPSG:32633", "--to-crs", "EPSG:25833",
                     "-o", tmp_path / f"single_{s.name}")
        assert res.exit_code == 0
        a = laspy.read(tmp_path / "out" / s.name)
        b = laspy.read(tmp_path / f"single_{s.name}")
        assert np.array_equal(a.points.array, b.points.array)
        assert np.array_equal(xyz(a), xyz(b))


def test_poses_in_several_files(tmp_path, capsys):
    from test_poses_cli import COLMAP   # noqa: E402  (a COLMAP images.txt of that test module)

    srcs = []
    for i in range(3):
        d = tmp_path / f"block{i}"
        d.mkdir()
        (d / f"images{i}.txt").write_text(COLMAP)
        srcs.append(d / f"images{i}.txt")
    code, _, err = run(capsys, "poses", str(tmp_path / "block*" / "images*.txt"), "--to",
                       "nerfstudio", "--out-dir", tmp_path / "out", "--suffix", "_ns", "-j", 2)
    assert code == 0, err
    assert "3 files: 3 written, 0 failed, " in err and " cameras, " in err
    for i, s in enumerate(srcs):
        res = invoke("poses", s, "--to", "nerfstudio", "-o", tmp_path / f"single{i}.json")
        assert res.exit_code == 0, res.stderr
        assert (tmp_path / "out" / f"images{i}_ns.txt").read_bytes() == \
            (tmp_path / f"single{i}.json").read_bytes()
    res = invoke("poses", *srcs, "--out-dir", tmp_path / "o2")
    assert res.exit_code == 2 and "give --to FORMAT with --out-dir" in res.stderr


def test_ctrl_c_leaves_no_partial_output_and_starts_nothing_more(tmp_path):
    import glob
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    rng = np.random.default_rng(1)
    block = "".join(f"{a:.3f},{b:.3f},{c:.3f}\n" for a, b, c in rng.uniform(0, 1e6, (20000, 3)))
    srcs = []
    for i in range(6):
        srcs.append(tmp_path / f"t{i}.csv")
        srcs[-1].write_text("x,y,z\n" + block * 12)
    out = tmp_path / "out"
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "rotcli", "transform", *map(str, srcs),
                             "--opk", "1", "2", "3", "--out-dir", str(out), "-j", "2"],
                            stderr=subprocess.PIPE, env=env, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(glob.glob(str(out / ".*.tmp"))) < 2:
        time.sleep(0.02)   # both workers inside a job
    assert proc.poll() is None, "finished before the interrupt: make the files bigger"
    os.killpg(proc.pid, signal.SIGINT)   # as a terminal's Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert b"Traceback" not in err
    time.sleep(0.5)
    left = sorted(p.name for p in out.iterdir())
    assert not [n for n in left if n.endswith(".tmp")]
    assert len(left) <= 2     # at most the files that were finishing; none started after


def test_a_second_ctrl_c_in_a_worker_does_not_cut_its_clean_up_short(tmp_path, monkeypatch):
    # A terminal's Ctrl-C reaches a -j worker, and the parent forwards it too: the second
    # one landed while the first one's unwinding removed the temporary output (a .tmp was
    # left behind).  Here both are sent by the job itself, the second as the clean-up begins.
    import os
    import signal

    from rotcli.cli import jobs
    from rotcli.io import PointFileOptions, atomic
    from rotcli.io.lasoptions import LasOptions

    class Interrupted(jobs.Recipe):
        processes = False

        def make(self):
            def transform(values):
                os.kill(os.getpid(), signal.SIGINT)   # the first Ctrl-C, during the job
                return values
            return transform

    discard = atomic._Pending.discard

    def second_ctrl_c_then_discard(pending):
        os.kill(os.getpid(), signal.SIGINT)
        discard(pending)

    monkeypatch.setattr(atomic._Pending, "discard", second_ctrl_c_then_discard)
    monkeypatch.setattr(jobs, "_INTERRUPTED", False)
    src, dst = tmp_path / "p.csv", tmp_path / "out.csv"
    src.write_text("x,y,z\n1,2,3\n")
    spec = jobs.JobSpec(PointFileOptions(), LasOptions())
    previous = signal.signal(signal.SIGINT, jobs._note_interrupt)   # as worker_start sets it
    try:
        with pytest.raises(KeyboardInterrupt):
            jobs.job_in_worker(Interrupted(), spec, str(src), str(dst))
        assert jobs._INTERRUPTED
        # and the next job is not started
        assert "not started" in jobs.job_in_worker(Interrupted(), spec, str(src), str(dst)).error
    finally:
        signal.signal(signal.SIGINT, previous)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.csv"]
