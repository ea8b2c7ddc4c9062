"""Dask: ``--scheduler`` on a LocalCluster of processes (byte for byte the local result),
``rotcli.dask`` on dask arrays and dataframes, and the errors without dask or a scheduler."""

from __future__ import annotations

import sys
import time

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")
da = pytest.importorskip("dask.array")
dd = pytest.importorskip("dask.dataframe")
pd = pytest.importorskip("pandas")

from scipy.spatial.transform import Rotation as SciRot  # noqa: E402

import rotcli  # noqa: E402
from cliutil import invoke, run  # noqa: E402

OPK = ("--opk", 1.2, -0.7, 35.5, "--translation", -500000, -4250000, 0)


@pytest.fixture(scope="module")
def scheduler():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=50)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


def tiles(tmp_path, n=3, rows=40):
    rng = np.random.default_rng(11)
    (tmp_path / "in").mkdir()
    paths = []
    for i in range(n):
        pts = (rng.uniform(0, 1000, (rows, 3)) + [500000, 4250000, 0]).tolist()
        path = tmp_path / "in" / f"t{i}.csv"
        path.write_text("x,y,z,note\n" + "".join(f"{a!r},{b!r},{c!r},n{i}\n" for a, b, c in pts))
        paths.append(path)
    return paths


def test_per_file_jobs_match_the_local_run(tmp_path, capsys, scheduler):
    paths = tiles(tmp_path)
    code, _, err = run(capsys, "transform", *paths, *OPK, "--out-dir", tmp_path / "local",
                       "-j", 1)
    assert code == 0, err
    code, _, err = run(capsys, "transform", *paths, *OPK, "--out-dir", tmp_path / "cluster",
                       "--scheduler", scheduler)
    assert code == 0, err
    assert "3 files: 3 written, 0 failed, 120 points" in err
    for p in paths:
        assert (tmp_path / "cluster" / p.name).read_bytes() == \
            (tmp_path / "local" / p.name).read_bytes()


def test_cluster_failure_is_reported_and_the_others_written(tmp_path, capsys, scheduler):
    paths = tiles(tmp_path, n=2)
    bad = tmp_path / "in" / "bad.csv"
    bad.write_text("x,y,z\n1,2,x\n")
    code, _, err = run(capsys, "reproject", *paths, bad, "--from-crs", "EPSG:32633",
                       "--to-crs", "EPSG:4326", "--out-dir", tmp_path / "out",
                       "--scheduler", scheduler)
    assert code == 1
    assert f"rotcli: error: {bad}:2: column 'z': cannot parse 'x' as a number" in err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["t0.csv", "t1.csv"]


def test_unreachable_scheduler_is_one_line_quickly(tmp_path, capsys, monkeypatch):
    import rotcli.cli.cluster

    monkeypatch.setattr(rotcli.cli.cluster, "CONNECT_TIMEOUT", 1)
    paths = tiles(tmp_path, n=1)
    start = time.monotonic()
    code, out, err = run(capsys, "transform", *paths, *OPK, "--out-dir", tmp_path / "out",
                         "--scheduler", "tcp://127.0.0.1:9")
    assert code == 1 and out == "" and time.monotonic() - start < 30
    assert err.startswith("rotcli: error: tcp://127.0.0.1:9: cannot reach the scheduler")
    assert err.count("\n") == 1
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_without_distributed_one_line_saying_what_to_install(tmp_path, capsys, monkeypatch):
    paths = tiles(tmp_path, n=1)
    monkeypatch.setitem(sys.modules, "distributed", None)
    code, _, err = run(capsys, "transform", *paths, *OPK, "--out-dir", tmp_path / "out",
                       "--scheduler", "tcp://127.0.0.1:8786")
    assert code == 1
    assert err == "rotcli: error: --scheduler needs dask.distributed: pip install 'rotcli[dask]'\n"


def sim():
    return rotcli.Similarity(rotcli.Rotation.from_opk([10.0, -20.0, 30.0]),
                             translation=(1.0, 2.0, 3.0), scale=1.5)


def oracle(pts, inverse=False):
    m = SciRot.from_euler("XYZ", [10.0, -20.0, 30.0], degrees=True).as_matrix()
    if inverse:
        return (pts - [1.0, 2.0, 3.0]) @ m / 1.5
    return 1.5 * pts @ m.T + [1.0, 2.0, 3.0]


@pytest.mark.parametrize("inverse", [False, True])
def test_dask_array_lazily(inverse):
    from rotcli.dask import apply_to_array

    pts = np.random.default_rng(2).normal(size=(1000, 3)) * 100
    arr = da.from_array(pts, chunks=(128, 2))     # the coordinate axis split too
    lazy = apply_to_array(sim(), arr, inverse=inverse)
    assert isinstance(lazy, da.Array) and lazy.chunks[0] == arr.chunks[0]
    np.testing.assert_allclose(lazy.compute(), oracle(pts, inverse), rtol=0, atol=1e-9)


def test_dask_dataframe_lazily():
    from rotcli.dask import apply_to_dataframe

    rng = np.random.default_rng(4)
    pts = rng.normal(size=(300, 3)) * 50
    frame = pd.DataFrame({"id": [f"P{i}" for i in range(300)], "E": pts[:, 0], "N": pts[:, 1],
                          "H": pts[:, 2], "cls": rng.integers(0, 9, 300)})
    ddf = dd.from_pandas(frame, npartitions=4)
    lazy = apply_to_dataframe(sim(), ddf, columns=("E", "N", "H"))
    assert isinstance(lazy, dd.DataFrame)
    got = lazy.compute()
    np.testing.assert_allclose(got[["E", "N", "H"]].to_numpy(), oracle(pts), atol=1e-9, rtol=0)
    assert got["id"].tolist() == frame["id"].tolist() and (got["cls"] == frame["cls"]).all()


def test_rotcli_dask_without_dask(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.array", None)
    monkeypatch.delitem(sys.modules, "rotcli.dask", raising=False)
    with pytest.raises(ImportError, match=r"pip install 'rotcli\[dask\]'"):
        import rotcli.dask  # noqa: F401


def big_csv(path, rows=6000, bad_line=None):
    rng = np.random.default_rng(8)
    pts = (rng.uniform(0, 1000, (rows, 3)) + [500000, 4250000, 0]).tolist()
    lines = ["# survey 2026", "id;x;y;z;note"]
    for i, (a, b, c) in enumerate(pts):
        end = "\r" if i % 97 == 0 else ""
        lines.append(f'P{i};{a!r};{b!r};{c!r};"gate; {i}"{end}')
        if i % 500 == 0:
            lines += ["", "# block note"]
    if bad_line is not None:
        lines[bad_line - 1] = "Pbad;1;2;oops;x"
    path.write_bytes("\n".join(lines).encode())   # no newline after the last line
    return path


@pytest.mark.parametrize("precision", [None, "3"])
def test_one_big_csv_in_blocks_is_byte_identical(tmp_path, capsys, scheduler, monkeypatch,
                                                 precision):
    import rotcli.cli.cluster

    src = big_csv(tmp_path / "big.csv")
    assert src.stat().st_size > 5 * 40000
    monkeypatch.setattr(rotcli.cli.cluster, "BLOCK_SIZE", 40000)
    extra = ("--precision", precision) if precision else ()
    code, _, err = run(capsys, "transform", src, *OPK, *extra, "-o", tmp_path / "local.csv")
    assert code == 0, err
    code, _, err = run(capsys, "transform", src, *OPK, *extra, "-o", tmp_path / "cluster.csv",
                       "--scheduler", scheduler)
    assert code == 0, err
    assert "1 file: 1 written, 0 failed, 6000 points" in err
    assert (tmp_path / "cluster.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()


def test_blocks_name_the_same_bad_line_as_a_local_run(tmp_path, capsys, scheduler, monkeypatch):
    import rotcli.cli.cluster

    src = big_csv(tmp_path / "big.csv", bad_line=5000)
    monkeypatch.setattr(rotcli.cli.cluster, "BLOCK_SIZE", 40000)
    code, _, local = run(capsys, "transform", src, *OPK, "-o", tmp_path / "local.csv")
    assert code == 1
    code, _, err = run(capsys, "transform", src, *OPK, "-o", tmp_path / "cluster.csv",
                       "--scheduler", scheduler)
    assert code == 1
    assert local.splitlines()[0] in err.splitlines()
    assert ":5000: column 'z': cannot parse 'oops' as a number" in local
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.csv"]
    code, _, local = run(capsys, "transform", src, *OPK, "--skip-invalid",
                         "-o", tmp_path / "local.csv")
    code2, _, err = run(capsys, "transform", src, *OPK, "--skip-invalid",
                        "-o", tmp_path / "cluster.csv", "--scheduler", scheduler)
    assert code == code2 == 0
    assert local.splitlines() == err.splitlines()[:len(local.splitlines())]
    assert (tmp_path / "cluster.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()


def test_laz_tiles_on_the_cluster_match_the_local_run(tmp_path, capsys, scheduler):
    pytest.importorskip("laspy")
    from tests.lasutil import make_las

    srcs = [make_las(tmp_path / f"t{i}.laz", n=300, seed=i) for i in range(2)]
    code, _, err = run(capsys, "transform", *srcs, *OPK[:4], "--out-dir", tmp_path / "local",
                       "-j", 1)
    assert code == 0, err
    code, _, err = run(capsys, "transform", *srcs, *OPK[:4], "--out-dir", tmp_path / "cluster",
                       "--scheduler", scheduler)
    assert code == 0, err
    for s in srcs:
        assert (tmp_path / "cluster" / s.name).read_bytes() == \
            (tmp_path / "local" / s.name).read_bytes()
