"""Issue 15, the engine: columns never chosen from one row, rows longer than the header,
bounded memory and linear time on long lines and fields, UTF-16 said so."""

from __future__ import annotations

import io
import os

import numpy as np
import pytest

import rotcli.io.chunking as chunking_mod
import rotcli.io.layout as layout_mod
from rotcli.errors import DataError
from rotcli.io import ColumnEdit, PointFileOptions, process_points
from rotcli.io.assemble import MAX_WINDOW


def _run(data: bytes, *, path="auto", **opts):
    out = io.BytesIO()
    msgs = []
    s = process_points(io.BytesIO(data), out, lambda v: v + 1,
                       options=PointFileOptions(**opts), report=msgs.append, _path=path)
    return out.getvalue(), s, msgs


@pytest.mark.parametrize("path", ["auto", "slow"])
def test_columns_not_chosen_from_one_row(path):
    """An empty field in row 1 made every row's columns 3-5 the coordinates (intensity as z)."""
    data = b"P1,,2.5,3.5,100\nP2,4,5,6,200\n"
    with pytest.raises(DataError, match=r"<stdin>:1: column 2: cannot parse '' as a number"):
        _run(data, path=path)
    out, s, msgs = _run(data, path=path, skip_invalid=True)
    assert out == b"P2,5.0,6.0,7.0,200\n" and s.skipped == 1


def test_headerless_two_numeric_columns_need_c():
    with pytest.raises(DataError, match="need 3 numeric columns, found 2"):
        process_points(io.BytesIO(b"1,2\n3,4\n"), io.BytesIO(), lambda v: v, dims=(2, 3))


@pytest.mark.parametrize("path", ["auto", "slow"])
@pytest.mark.parametrize("data, count", [
    (b"name,x,y,z\nP1,1,5,2,5,3,5\nP2,1,2,3\n", 7),   # decimal commas in a comma file
    (b"name,x,y,z\nP1,1,2,3,\nP2,1,2,3\n", 5),        # one trailing empty field
    (b"name x y z\nP1 1 2 3 4\nP2 1 2 3\n", 5),
])
def test_more_fields_than_the_header(path, data, count):
    """`P1,1,5,2,5,3,5` under `name,x,y,z` was read as x=1, y=5, z=2."""
    with pytest.raises(DataError) as err:
        _run(data, path=path)
    assert str(err.value) == (f"<stdin>:2: the line has {count} fields, the header 4 "
                              "(a decimal comma or a stray delimiter?)")
    out, s, msgs = _run(data, path=path, skip_invalid=True)
    assert out.splitlines()[1:] == [data.splitlines()[2].split(b",")[0].split(b" ")[0]
                                    + out.splitlines()[1][2:]] and s.skipped == 1
    assert msgs[0].startswith("skipped: <stdin>:2: the line has")


def test_many_long_rows_stay_vectorised_and_exact():
    """The fast path still takes regular files (the rule did not push them all to the slow one)."""
    rows = b"".join(b"P%d,%d,2,3\n" % (i, i) for i in range(2000))
    stats = {}
    out = io.BytesIO()
    process_points(io.BytesIO(b"n,x,y,z\n" + rows), out, lambda v: v, _stats=stats)
    assert stats["fast_chunks"] >= 1 and stats["slow_chunks"] == 0


def test_line_limit_is_an_error_naming_the_line(monkeypatch):
    """A file without newlines was read for minutes (regrown in 1 MiB steps) into memory."""
    monkeypatch.setattr(chunking_mod, "MAX_LINE", 1 << 20)
    monkeypatch.setattr(layout_mod, "MAX_LINE", 1 << 20)
    big = b"x,y,z\n1,2,3\n" + b"7" * (3 << 20) + b",1,2\n4,5,6\n"
    with pytest.raises(DataError, match=r"<stdin>:3: the line is longer than 1 MiB"):
        _run(big)
    with pytest.raises(DataError, match=r"<stdin>:1: the line is longer than 1 MiB"):
        _run(b"a" * (3 << 20))   # the first line, in the prologue
    # just under the limit: read
    out, s, _ = _run(b"x,y,z,t\n1,2,3," + b"a" * ((1 << 20) - 10) + b"\n")
    assert s.rows == 1


def test_the_documented_line_limit_on_a_sparse_file(tmp_path):
    """64 MiB, checked cheaply: a sparse file of zeros (2 GB ran out of memory before)."""
    assert layout_mod.MAX_LINE == chunking_mod.MAX_LINE == 64 << 20
    f = tmp_path / "sparse.csv"
    with open(f, "wb") as fh:
        fh.write(b"x,y,z\n" + b"1,2,3\n" * 20000)   # text first (NULs up front are "not text")
        fh.truncate(2 << 30)   # then 2 GB of NUL bytes, no newline
    with pytest.raises(DataError, match=r"sparse.csv:20002: the line is longer than 64 MiB"):
        process_points(str(f), io.BytesIO(), lambda v: v)


def test_long_field_memory_is_bounded():
    """A 36 KB text field per row asked for a (w+1)×w mask: 1.2 GB (3.6 TiB for 2 MB)."""
    import tracemalloc

    wkt = b'"POLYGON((' + b",".join(b"%d %d" % (i, i) for i in range(4000)) + b'))"'
    data = b"wkt,x,y,z\n" + b"".join(wkt + b",%d,2,3\n" % i for i in range(40))
    tracemalloc.start()
    out, s, _ = _run(data)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert s.rows == 40 and out.splitlines()[1].endswith(b",1.0,3.0,4.0")
    assert peak < 40 * len(data), peak   # was ~1.3 GB
    assert MAX_WINDOW <= 4096


@pytest.mark.parametrize("data, match", [
    ("x,y,z\n1,2,3\n".encode("utf-16"), "UTF-16 text .it starts with a UTF-16 byte-order"),
    ("x,y,z\n1,2,3\n".encode("utf-16-le"), "NUL: UTF-16 text without a byte-order mark"),
])
def test_utf16_is_said_so(data, match):
    with pytest.raises(DataError, match=match):
        _run(data)


def test_error_lines_show_at_most_80_characters_of_the_field():
    with pytest.raises(DataError) as err:
        _run(b"x,y,z\n1,2," + b"q" * 5000 + b"\n")
    assert len(str(err.value)) < 160 and "q" * 70 in str(err.value) and "…" in str(err.value)


def test_dev_zero_fails_at_once():
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    with pytest.raises(DataError, match="NUL"):
        process_points("/dev/zero", io.BytesIO(), lambda v: v)


# ---------------------------------------------------------------- issue 10 item 5

METASHAPE = (b"# Cameras (2)\n"
             b"# PhotoID, X, Y, Z, Omega, Phi, Kappa\n"
             b"A.JPG\t10.5\t20.5\t30.5\t1\t2\t3\n"
             b"B.JPG\t11.5\t21.5\t31.5\t4\t5\t6\n")


def test_comment_header_names_the_columns():
    """Metashape's `# PhotoID, X, Y, Z, …` line: its names work for -c (and the defaults)."""
    out, s, _ = _run(METASHAPE, columns=("omega", "Phi", "KAPPA"))
    assert s.column_names == ("Omega", "Phi", "Kappa")
    assert out.splitlines()[2] == b"A.JPG\t10.5\t20.5\t30.5\t2.0\t3.0\t4.0"
    assert out.splitlines()[:2] == METASHAPE.splitlines()[:2]   # comments pass through
    out, s, _ = _run(METASHAPE)                                  # X, Y, Z by default
    assert s.column_names == ("X", "Y", "Z") and out.splitlines()[3].startswith(b"B.JPG\t12.5\t")


def test_comment_header_rewritten_by_convert():
    out = io.BytesIO()
    process_points(io.BytesIO(METASHAPE), out, lambda v: np.c_[v, v[:, :1]],
                   options=PointFileOptions(columns=("Omega", "Phi", "Kappa")),
                   edit=ColumnEdit("replace", ("q0", "q1", "q2", "q3")))
    lines = out.getvalue().splitlines()
    assert lines[1] == b"# PhotoID, X, Y, Z, q0, q1, q2, q3"
    assert lines[2] == b"A.JPG\t10.5\t20.5\t30.5\t1.0\t2.0\t3.0\t1.0"


def test_a_comment_that_is_not_a_header_is_ignored():
    out, s, _ = _run(b"# made by hand\n1 2 3\n4 5 6\n")
    assert s.column_names == ("1", "2", "3") and out.endswith(b"5.0 6.0 7.0\n")
