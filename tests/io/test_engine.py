"""Tests of rotcli.io.process_points: passthrough, sniffing, columns, errors, atomic output."""

import io
import os

import numpy as np
import pytest

from rotcli.errors import DataError
from rotcli.io import (ColumnEdit, PointFileOptions, RowResult, atomic_output, process_points,
                       read_points, write_table)


def run(data: bytes, tf=lambda v: v * 2, *, path="auto", chunk=1 << 18, edit=ColumnEdit(),
        dims=(3,), name=None, on_columns=None, **opts):
    src = io.BytesIO(data)
    if name:
        src.name = name
    out, msgs, stats = io.BytesIO(), [], {}
    s = process_points(src, out, tf, options=PointFileOptions(**opts), edit=edit, dims=dims,
                       report=msgs.append, on_columns=on_columns, _path=path, _chunk_size=chunk,
                       _stats=stats)
    return out.getvalue(), s, msgs, stats


def both(data, **kw):
    """Run on the default engine (compiled when built), the numpy path, the reference
    path (and tiny chunks); all must agree."""
    fast = run(data, **kw)
    vec = run(data, path="numpy", **kw)
    slow = run(data, path="slow", **kw)
    tiny = run(data, chunk=7, **kw)
    assert fast[0] == vec[0] == slow[0] == tiny[0]
    assert fast[2] == vec[2] == slow[2] == tiny[2]
    assert fast[1] == vec[1] == slow[1] == tiny[1]
    return fast


def ident(v):
    return v


# ---------------------------------------------------------------- passthrough

def test_passthrough_byte_for_byte():
    data = (b"\xef\xbb\xbf# survey\r\n#  2024\r\nid,X,Y,Z,note\r\n\r\nP1,1.5,2,3,caf\xc3\xa9\r\n"
            b"# mid\r\nP2,-4,5e0,6,\xff\xfe raw\r\n  \t\r\nP3,7,8,9,last")
    out, s, msgs, st = both(data, tf=ident)
    assert out == (b"\xef\xbb\xbf# survey\r\n#  2024\r\nid,X,Y,Z,note\r\n\r\nP1,1.5,2.0,3.0,caf\xc3\xa9\r\n"
                   b"# mid\r\nP2,-4.0,5.0,6.0,\xff\xfe raw\r\n  \t\r\nP3,7.0,8.0,9.0,last")
    assert s.rows == 3 and s.column_names == ("X", "Y", "Z")


def test_mixed_line_endings_kept_per_line():
    out, *_ = both(b"1 2 3\r\n4 5 6\n7 8 9\r\n", tf=ident, precision=1)
    assert out == b"1.0 2.0 3.0\r\n4.0 5.0 6.0\n7.0 8.0 9.0\r\n"


def test_no_final_newline_stays():
    out, *_ = both(b"x,y,z\n1,2,3", tf=ident)
    assert out == b"x,y,z\n1.0,2.0,3.0"


def test_whitespace_mode_keeps_spacing():
    out, *_ = both(b"  1   2\t3  tail\n# c\n4 5 6\n", precision=2)
    assert out == b"  2.00   4.00\t6.00  tail\n# c\n8.00 10.00 12.00\n"


def test_quoted_fields():
    data = b'name,x,y,z\n"a, b",1,"2",3\n"say ""hi""",4, 5 ,6\n'
    out, s, *_ = both(data, tf=ident, precision=1)
    # quotes and spaces around a coordinate stay; only the number text changes
    assert out == b'name,x,y,z\n"a, b",1.0,"2.0",3.0\n"say ""hi""",4.0, 5.0 ,6.0\n'


def test_quoted_header_and_bom_names():
    out, s, *_ = both(b'\xef\xbb\xbf"X";"Y";"Z"\n1;2;3\n', tf=ident)
    assert s.column_names == ("X", "Y", "Z")
    assert out == b'\xef\xbb\xbf"X";"Y";"Z"\n1.0;2.0;3.0\n'


def test_unterminated_quote_is_an_error():
    with pytest.raises(DataError, match=r"^p.csv:2: unterminated quoted field$"):
        run(b'x,y,z,n\n1,2,3,"open\n', name="p.csv")


# ---------------------------------------------------------------- sniffing

@pytest.mark.parametrize("data,delim", [
    (b"x,y,z\n1,2,3\n", b","), (b"x;y;z\n1;2;3\n", b";"), (b"x\ty\tz\n1\t2\t3\n", b"\t"),
    (b"x y  z\n1 2  3\n", b" "),
])
def test_sniff_delimiter(data, delim):
    out, s, *_ = both(data, tf=lambda v: v + 1, precision=0)
    assert out == data.replace(b"1", b"A").replace(b"3", b"4").replace(b"2", b"3").replace(b"A", b"2")
    assert s.column_names == ("x", "y", "z")


def test_tsv_name_means_tab():
    out, s, *_ = run(b"a b\tx\ty\tz\nP 1\t1\t2\t3\n", tf=ident, precision=0, name="p.tsv")
    assert out == b"a b\tx\ty\tz\nP 1\t1\t2\t3\n"
    # a space inside a field: only a tab split gives "P 9" | 1 | 2 | 3
    out, *_ = both(b"P 9\t1\t2\t3\n", tf=lambda v: v + 1, header=False, name="p.tsv")
    assert out == b"P 9\t2.0\t3.0\t4.0\n"
    # the name, not sniffing, decides: the second line has no tab, so sniffing would choose
    # whitespace mode; named .tsv it is a one-field line (skipped)
    data = b"P 9\t1\t2\t3\n7 8 9 10\n"
    out, s, msgs, _ = both(data, tf=lambda v: v + 1, header=False, name="P.TSV", skip_invalid=True)
    assert out == b"P 9\t2.0\t3.0\t4.0\n" and s.skipped == 1
    assert msgs == ["skipped: P.TSV:2: column 2: missing (the line has 1 fields)"]
    out, s, *_ = run(data, tf=lambda v: v + 1, header=False, name="p.txt", skip_invalid=True)
    # runs of spaces: fields 1-3 hold numbers on line 2, so they are the columns (issue 15
    # item 2: never chosen from one row); line 1's 'P' there is a bad row
    assert out == b"8.0 9.0 10.0 10\n" and s.skipped == 1


def test_decimal_comma():
    out, s, *_ = both(b"P;x;y;z\nP1;123,45;678,90;12,3\n", decimal_comma=True)
    assert out == b"P;x;y;z\nP1;246,9;1357,8;24,6\n"
    out, *_ = both(b"P1;123,45;678,90;12,3\n", decimal_comma=True, precision=3)
    assert out == b"P1;246,900;1357,800;24,600\n"


def test_decimal_comma_hint():
    with pytest.raises(DataError, match="decimal comma"):
        run(b"P1;123,45;678,90;12,3\n", columns=(2, 3, 4), header=False)


def test_comma_delimiter_with_decimal_comma_refused():
    with pytest.raises(DataError, match="decimal-comma"):
        run(b"1;2;3\n", delimiter=",", decimal_comma=True)


def test_header_sniff_and_force():
    # numeric first line: data
    out, s, *_ = both(b"1,2,3\n4,5,6\n", tf=ident, precision=0)
    assert out == b"1,2,3\n4,5,6\n" and s.rows == 2 and s.column_names == ("1", "2", "3")
    # forced header: the numeric first line passes through untouched
    out, s, *_ = both(b"1,2,3\n4,5,6\n", tf=lambda v: v + 1, precision=0, header=True)
    assert out == b"1,2,3\n5,6,7\n" and s.column_names == ("1", "2", "3")
    # header of unknown names: the numeric columns of the first data line
    out, s, *_ = both(b"id,lon,lat,h\nA,1,2,3\n", tf=ident, precision=0)
    assert s.column_names == ("lon", "lat", "h")
    # forced no header: text in the coordinate field is an error
    with pytest.raises(DataError, match=r"^<stdin>:1: column 1: cannot parse 'x' as a number$"):
        run(b"x,y,z\n1,2,3\n", header=False, columns=(1, 2, 3))


def test_leading_comments_then_header():
    out, s, *_ = both(b"# a\n\n# b\nE,N,H\n1,2,3\n", tf=ident, precision=0)
    assert out == b"# a\n\n# b\nE,N,H\n1,2,3\n" and s.column_names == ("E", "N", "H")


def test_empty_and_comment_only_files():
    assert run(b"")[0] == b""
    assert run(b"# only\n\n")[0] == b"# only\n\n"
    assert run(b"x,y,z\n")[0] == b"x,y,z\n"


# ---------------------------------------------------------------- columns

def test_columns_by_name_case_insensitive_and_order():
    seen = []
    out, s, *_ = both(b"id,A,b,C\nP,1,2,3\n", tf=lambda v: (seen.append(v.copy()), v + 0.5)[1],
                      columns=("c", "a", "B"))
    assert np.array_equal(seen[0], [[3, 1, 2]])
    assert s.column_names == ("C", "A", "b")
    assert out == b"id,A,b,C\nP,1.5,2.5,3.5\n"


def test_columns_by_index():
    out, s, *_ = both(b"P 9 1 2 3\n", tf=ident, columns=(3, 4, 5), precision=0)
    assert out == b"P 9 1 2 3\n" and s.column_names == ("3", "4", "5")


def test_defaults_two_d():
    out, s, *_ = both(b"id,x,y\nP,1,2\n", tf=ident, dims=(2, 3), precision=0)
    assert s.n_columns_read == 2 and s.column_names == ("x", "y")
    out, s, *_ = both(b"id,x,y,z\nP,1,2,3\n", tf=ident, dims=(2, 3), precision=0)
    assert s.n_columns_read == 3
    # headerless, two numeric columns: 2-D only by -c (issue 15 item 2), never guessed
    with pytest.raises(DataError, match="need 3 numeric columns, found 2; 2-D points"):
        run(b"P 1 2\n", tf=ident, dims=(2, 3), precision=0)
    out, s, *_ = both(b"P 1 2\n", tf=ident, dims=(2, 3), precision=0, columns=(2, 3))
    assert s.n_columns_read == 2


def test_missing_column_name():
    with pytest.raises(DataError) as e:
        run(b"id,x,y,z\n1,2,3,4\n", columns=("x", "y", "h"), name="pts.csv")
    assert str(e.value) == "pts.csv:1: no column 'h' in the header (columns: id, x, y, z)"


def test_wrong_column_count():
    with pytest.raises(DataError, match=r"^--columns: 2 columns given \(x, y\), expected 3$"):
        run(b"x,y,z\n1,2,3\n", columns=("x", "y"))


def test_too_few_numeric_columns():
    with pytest.raises(DataError, match=r"^<stdin>:2: need 3 numeric columns, found 2"):
        run(b"a,1,2\nb,3,4\n")


def test_on_columns_called_before_transform():
    calls = []

    def oc(k, names):
        calls.append(("cols", k, names))
        raise DataError("--angle needs 2-D points")

    with pytest.raises(DataError, match="--angle"):
        run(b"x,y,z\n1,2,3\n", tf=lambda v: calls.append("tf") or v, on_columns=oc)
    assert calls == [("cols", 3, ("x", "y", "z"))]


# ---------------------------------------------------------------- edits

def test_replace_and_keep():
    data = b"id,x,y,z,t\nP1,1,2,3,T\n# c\nP2,4,5,6,U\n"
    tf = lambda v: np.c_[v.sum(1), v[:, 0]]
    out, *_ = both(data, tf=tf, edit=ColumnEdit("replace", ("s", "a")), precision=0)
    assert out == b"id,s,a,t\nP1,6,1,T\n# c\nP2,15,4,U\n"
    out, *_ = both(data, tf=tf, edit=ColumnEdit("keep", ("s", "a")), precision=0)
    assert out == b"id,x,y,z,s,a,t\nP1,1,2,3,6,1,T\n# c\nP2,4,5,6,15,4,U\n"
    # non-adjacent selection, whitespace file
    out, *_ = both(b"1 a 2 b 3 c\n", tf=tf, edit=ColumnEdit("replace"), columns=(1, 3, 5), precision=0)
    assert out == b"6 1 a b c\n"


def test_replace_needs_names_with_header():
    with pytest.raises(ValueError, match="new_names is required"):
        run(b"x,y,z\n1,2,3\n", edit=ColumnEdit("replace"))


# ---------------------------------------------------------------- errors, skip_invalid

def test_parse_error_message():
    data = b"id,x,y,z\n" + b"P,1,2,3\n" * 15 + b"P,1,2,abc\n"
    for path in ("auto", "slow"):
        with pytest.raises(DataError) as e:
            run(data, name="pts.csv", path=path)
        assert str(e.value) == "pts.csv:17: column 'z': cannot parse 'abc' as a number"
        assert e.value.line == 17 and e.value.column == "z"


def test_non_utf8_in_coordinate_is_error():
    with pytest.raises(DataError, match=r"cannot parse '1\\xff' as a number"):
        run(b"x,y,z\n1,2,1\xff\n")


def test_too_few_fields():
    with pytest.raises(DataError) as e:
        run(b"x,y,z\n1,2,3\n4,5\n", name="p.csv")
    assert str(e.value) == "p.csv:3: column 'z': missing (the line has 2 fields)"


def test_skip_invalid_reports_and_counts():
    data = b"x,y,z\n1,2,3\n1,x,3\n\n4,5\n7,8,9\n"
    out, s, msgs, _ = both(data, tf=ident, skip_invalid=True, precision=0, name="p.csv")
    assert out == b"x,y,z\n1,2,3\n\n7,8,9\n"
    assert msgs == ["skipped: p.csv:3: column 'y': cannot parse 'x' as a number",
                    "skipped: p.csv:5: column 'z': missing (the line has 2 fields)"]
    assert (s.rows, s.skipped) == (2, 2)


def test_rowresult_invalid_and_warn():
    data = b"x,y,z\n" + b"".join(b"%d,0,0\n" % i for i in range(15))

    def tf(v):
        return RowResult(v, invalid=v[:, 0] == 3, invalid_reason=[f"r{int(a)}" for a in v[:, 0]],
                         warnings=[(v[:, 0] >= 1, "far")])

    with pytest.raises(DataError, match=r"^p.csv:5: r3$"):
        run(data, tf=tf, name="p.csv")
    out, s, msgs, _ = both(data, tf=tf, skip_invalid=True, name="p.csv", precision=0)
    assert b"\n3,0,0" not in out and s.skipped == 1 and s.rows == 14
    warn = [m for m in msgs if "warning" in m]
    assert len(warn) == 11 and warn[-1] == "warning: p.csv: far on 13 rows in total"
    assert "skipped: p.csv:5: r3" in msgs
    assert s.warned == 13


# ---------------------------------------------------------------- files

def test_atomic_output_on_failure(tmp_path):
    src = tmp_path / "in.csv"
    src.write_bytes(b"x,y,z\n" + b"1,2,3\n" * 50000)
    target = tmp_path / "out.csv"
    target.write_bytes(b"old")
    calls = []

    def tf(v):
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("boom")
        return v

    with pytest.raises(RuntimeError):
        process_points(str(src), str(target), tf, _chunk_size=4096)
    assert target.read_bytes() == b"old"
    assert sorted(os.listdir(tmp_path)) == ["in.csv", "out.csv"]
    with pytest.raises(KeyboardInterrupt):
        process_points(str(src), str(target), lambda v: (_ for _ in ()).throw(KeyboardInterrupt))
    assert sorted(os.listdir(tmp_path)) == ["in.csv", "out.csv"]
    s = process_points(str(src), str(target), ident)
    assert s.rows == 50000 and target.read_bytes().startswith(b"x,y,z\n1.0,2.0,3.0\n")


def test_refuse_overwrite_input(tmp_path):
    src = tmp_path / "in.csv"
    src.write_bytes(b"1,2,3\n")
    with pytest.raises(DataError, match="refusing to write over the input file"):
        process_points(str(src), str(src), ident)
    os.link(src, tmp_path / "hard.csv")
    with pytest.raises(DataError, match="refusing"):
        process_points(str(src), str(tmp_path / "hard.csv"), ident)
    assert src.read_bytes() == b"1,2,3\n"


def test_unreadable_file(tmp_path):
    with pytest.raises(DataError, match="cannot read"):
        process_points(str(tmp_path / "nope.csv"), "-", ident)


def test_atomic_output_context_manager(tmp_path):
    t = tmp_path / "a.txt"
    with pytest.raises(ValueError):
        with atomic_output(t) as fh:
            fh.write(b"partial")
            raise ValueError
    assert os.listdir(tmp_path) == []


def test_progress_reports_bytes(tmp_path):
    src = tmp_path / "in.csv"
    data = b"x,y,z\n" + b"1,2,3\n" * 1000
    src.write_bytes(data)
    seen = []
    process_points(str(src), io.BytesIO(), ident, progress=seen.append, _chunk_size=1000)
    assert seen == sorted(seen) and seen[-1] == len(data)


def test_read_points_and_write_table(tmp_path):
    p = tmp_path / "a.csv"
    p.write_bytes(b"# c\nid;E;N;H\n\"A 1\";1,5;2;3\nB;x;2;3\nC;4;5;6\n")
    msgs = []
    t = read_points(str(p), options=PointFileOptions(decimal_comma=True, skip_invalid=True),
                    id_column="ID", report=msgs.append)
    assert t.values.tolist() == [[1.5, 2, 3], [4, 5, 6]]
    assert t.ids.tolist() == ["A 1", "C"] and t.lines.tolist() == [3, 5]
    assert t.names == ("E", "N", "H") and msgs == [f"skipped: {p}:4: column 'E': cannot parse 'x' as a number"]
    with pytest.raises(DataError, match="no column 'nr'"):
        read_points(str(p), options=PointFileOptions(decimal_comma=True), id_column="nr")
    out = tmp_path / "r.csv"
    write_table(str(out), ["id", "dx"], [["A,1", 0.125], ["B", -1.0]], precision=2)
    assert out.read_bytes() == b'id,dx\n"A,1",0.12\nB,-1.00\n'


def test_stdin_and_stdout(monkeypatch, capsysbinary):
    class Std:
        def __init__(self, data):
            self.buffer = io.BytesIO(data)

    monkeypatch.setattr("sys.stdin", Std(b"x,y,z\n1,2,oops\n"))
    with pytest.raises(DataError, match=r"^<stdin>:2: column 'z': cannot parse 'oops' as a number$"):
        process_points("-", "-", ident)
    monkeypatch.setattr("sys.stdin", Std(b"1 2 3\n"))
    process_points("-", "-", ident, options=PointFileOptions(precision=2))
    assert capsysbinary.readouterr().out == b"1.00 2.00 3.00\n"


def test_whitespace_mode_quotes_and_string_indices():
    out, s, *_ = both(b'"Point 1"  1 2 3\n"P 2" 4 5 6\n', tf=ident, columns=("2", "3", "4"),
                      precision=0)
    assert out == b'"Point 1"  1 2 3\n"P 2" 4 5 6\n' and s.column_names == ("2", "3", "4")


def test_nan_inf_written_like_python_and_never_a_negative_zero():
    out, *_ = both(b"1,2,3\n", tf=lambda v: np.array([[-0.0, np.nan, -np.inf]]), precision=2)
    assert out == b"0.00,nan,-inf\n"
    out, *_ = both(b"1,2,3\n", tf=lambda v: np.array([[-0.0, np.nan, np.inf]]))
    assert out == b"0.0,nan,inf\n"
    # values that round to zero lose their sign too; those that do not keep it
    out, *_ = both(b"1,2,3\n", tf=lambda v: np.array([[-0.0001, -0.00049, -0.0006]]), precision=3)
    assert out == b"0.000,0.000,-0.001\n"
    out, *_ = both(b"1;2;3\n", tf=lambda v: np.array([[-0.0004, -1e-300, -5e-324]]), precision=3,
                   delimiter=";", decimal_comma=True)
    assert out == b"0,000;0,000;0,000\n"


def test_big_chunks_fast_path_matches_reference():
    rng = np.random.default_rng(7)
    n = 20000
    x, y, z = rng.uniform(-5e5, 5e5, n), rng.uniform(4.2e6, 4.3e6, n), rng.uniform(0, 500, n)
    data = b"id,x,y,z\n" + "".join(f"P{i},{a:.3f},{b:.4f},{c:.2f}\n" for i, a, b, c in
                                   zip(range(n), x, y, z)).encode()
    m = np.array([[0.8, -0.6, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, 1.0]])

    def tf(v):
        return v @ m.T + [1e5, -4e6, 0.5]

    for precision in (3, None, 0):
        fast = run(data, tf=tf, precision=precision, chunk=1 << 16)
        slow = run(data, tf=tf, precision=precision, path="slow")
        assert fast[0] == slow[0] and fast[3]["slow_chunks"] == 0


def test_read_points_fast_equals_reference():
    rng = np.random.default_rng(3)
    lines = [b"# head", b"nr;E;N;H"]
    for i in range(3000):
        if i % 500 == 7:
            lines.append(b"# note")
        e, n, h = (float(t) for t in rng.normal(size=3) * 1e5)
        lines.append(b"%s;%.3f;%.2f;%r" % (b"N%d " % i if i % 3 else b"N%d" % i, e, n, h))
    data = b"\r\n".join(lines) + b"\r\n"
    opts = PointFileOptions()
    a = read_points(io.BytesIO(data), options=opts, id_column="NR", _chunk_size=4096)
    b = read_points(io.BytesIO(data), options=opts, id_column="NR", _path="slow")
    assert np.array_equal(a.values, b.values) and np.array_equal(a.lines, b.lines)
    assert a.ids.tolist() == b.ids.tolist() and a.ids[1] == "N1"
    assert a.lines[0] == 3 and len(a.values) == 3000
