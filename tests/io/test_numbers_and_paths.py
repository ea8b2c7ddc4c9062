"""Property tests: number text exactness, and fast path == reference path on random files."""

import io

import pytest
from hypothesis import event, given, settings, strategies as st

from rotcli.errors import DataError
from rotcli.io import ColumnEdit, PointFileOptions, format_numbers, parse_numbers, process_points

finite = st.floats(allow_nan=False, allow_infinity=False)


def py_text(v, p=None):
    """Python's own text (repr / '%.Nf'), without a negative zero: the written rule."""
    t = repr(v) if p is None else "%.*f" % (p, v)
    return t[1:] if t.startswith("-") and float(t) == 0 else t

coords = st.floats(min_value=-1e7, max_value=1e7, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(finite, coords, st.sampled_from([0.0005, 2.675, 0.125, 2.5, -0.0, 1e300,
                                                          float("nan"), float("inf")])),
                min_size=1, max_size=40),
       st.integers(0, 12))
def test_precision_is_percent_f(values, p):
    assert format_numbers(values, p) == [py_text(v, p) for v in values]


def test_precision_ties():
    vals = [0.0005, 2.675, 0.125, 0.375, 2.5, 0.5, 1.5, -0.5, 1.0005, 1e15 + 0.5]
    for p in range(5):
        assert format_numbers(vals, p) == [py_text(v, p) for v in vals]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(finite, coords), min_size=1, max_size=40))
def test_lossless_round_trip(values):
    texts = format_numbers(values)
    assert texts == [py_text(v) for v in values]
    assert [float(t) for t in texts] == values


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(
    st.builds(lambda v, p: "%.*f" % (p, v), coords, st.integers(0, 9)),
    st.builds(repr, finite),
    st.sampled_from(["1.", ".5", "-.5", "-0", "00012", "1e5", "+3", "123456789012345",
                     "1234567890123456789", "0.000000001"])), min_size=1, max_size=30))
def test_parse_equals_float(texts):
    assert parse_numbers(texts).tolist() == [float(t) for t in texts]


def test_parse_rejects():
    for bad in ["", "-", ".", "1.2.3", "1,5", "1_000", "١", "abc", "1 2"]:
        with pytest.raises(ValueError):
            parse_numbers(["1.5", bad])
    assert parse_numbers(["1,5"], decimal_comma=True).tolist() == [1.5]
    with pytest.raises(ValueError):
        parse_numbers(["1.5"], decimal_comma=True)


# ------------------------------------------------------------ random files, both paths

text_field = st.text(alphabet="abcXYZ _-é", max_size=6).map(lambda s: s.encode())
quoted_field = st.text(alphabet="ab,; x\"", max_size=5).map(
    lambda s: b'"' + s.encode().replace(b'"', b'""') + b'"')
junk = st.sampled_from([b"\xff\xfe", b"caf\xc3\xa9", b"", b"#x"])


@st.composite
def point_file(draw):
    delim = draw(st.sampled_from([b",", b";", b"\t", b" "]))
    quotes = draw(st.booleans())
    ncols = draw(st.integers(0, 2))
    crlf = draw(st.sampled_from([b"\n", b"\r\n", None]))
    lines = []
    if draw(st.booleans()):
        lines.append(b"# comment")
    header = draw(st.booleans())
    names = [b"id%d" % i for i in range(ncols)] + [b"x", b"y", b"z"]
    order = draw(st.permutations(range(len(names))))
    if header:
        lines.append(delim.join(names[i] for i in order))
    nrows = draw(st.integers(1, 25))
    for _ in range(nrows):
        kind = draw(st.sampled_from(["row"] * 8 + ["comment", "blank"]))
        if kind == "comment":
            lines.append(b"# " + draw(junk))
            continue
        if kind == "blank":
            lines.append(b"")
            continue
        fields = []
        for _ in range(ncols):
            f = draw(quoted_field if quotes else text_field)
            if delim == b" " or not f:
                f = b"t" + f.replace(b" ", b"_").replace(b"\t", b"_")
            if delim != b" " and not quotes:
                f = f.replace(delim, b"_")
            fields.append(f.replace(b"\r", b""))
        for _ in range(3):
            v = draw(coords)
            fmt = draw(st.sampled_from(["%.3f", "%.0f", "%r", "%.6f"]))
            fields.append((fmt % v).encode())
        lines.append(delim.join(fields[i] for i in order))
    term = [draw(st.sampled_from([b"\n", b"\r\n"])) if crlf is None else crlf for _ in lines]
    body = b"".join(a + t for a, t in zip(lines, term))
    if draw(st.booleans()):
        body = body[:-len(term[-1])]
    if draw(st.booleans()):
        body = b"\xef\xbb\xbf" + body
    cols = ("x", "y", "z") if header else tuple(order.index(i) + 1 for i in range(ncols, ncols + 3))
    return body, cols, delim.decode()


def _run(data, cols, delim, path, chunk, edit, precision, header):
    out = io.BytesIO()
    names = ("a", "b", "c") if edit != "inplace" else None
    s = process_points(io.BytesIO(data), out, lambda v: v * 1.5 - 7.25,
                       options=PointFileOptions(columns=cols, delimiter=delim, precision=precision,
                                                header=header),
                       edit=ColumnEdit(edit, names), _path=path, _chunk_size=chunk)
    return out.getvalue(), s


@settings(max_examples=150, deadline=None)
@given(point_file(), st.sampled_from(["inplace", "replace", "keep"]), st.sampled_from([None, 3, 0]),
       st.sampled_from([64, 1 << 18]))
def test_fast_path_equals_reference(pf, edit, precision, chunk):
    data, cols, delim = pf
    header = isinstance(cols[0], str)
    ref = _run(data, cols, delim, "slow", 1 << 18, edit, precision, header)
    got = _run(data, cols, delim, "auto", chunk, edit, precision, header)
    assert got == ref


def test_fast_path_is_used():
    data = b"id,x,y,z\n" + b"".join(b"P%d,%d.125,2.5,-3\n" % (i, i) for i in range(2000))
    stats = {}
    process_points(io.BytesIO(data), io.BytesIO(), lambda v: v, _stats=stats, _chunk_size=4096)
    assert stats["fast_chunks"] > 5 and stats["slow_chunks"] == 0


tricky_text = st.text(alphabet='ab,;"\t x', max_size=8).map(lambda s: s.encode())
# CSV-valid text fields: unquoted (no quote, no delimiter) or quoted as a whole with "" escapes
plain_text = st.text(alphabet="ab x", max_size=8).map(lambda s: s.encode())
quoted_text = st.text(alphabet='ab,;"\t x', max_size=8).map(
    lambda s: b'"' + s.encode().replace(b'"', b'""') + b'"')
valid_text = st.one_of(plain_text, quoted_text)
# stray quotes: anywhere (balanced or not), or a pair inside a field that does not open with
# one, around delimiters: literal quotes for the CSV rules, not quoting
mid_quotes = st.builds(lambda a, b, c: a + b'"' + b + b'"' + c,
                       st.sampled_from([b"a", b"b x"]), tricky_text, st.sampled_from([b"", b"a"]))
stray_text = st.one_of(tricky_text, mid_quotes)
# first field: not empty and not starting with white space (one such line sends the chunk to
# the reference path, and the point of the property is the fast path on quoted text; the
# stray-quote minority below has those too)
lead_text = st.one_of(plain_text.map(lambda b: b.lstrip() or b"a"), quoted_text)


@st.composite
def quoted_rows(draw):
    """Rows (text, number, text) of mostly CSV-valid fields; in a minority of files a few
    fields are replaced by stray-quote text (quotes anywhere, balanced or not)."""
    rows = draw(st.lists(st.tuples(lead_text, st.floats(-1e6, 1e6, allow_nan=False), valid_text),
                         min_size=1, max_size=40))
    if draw(st.integers(0, 4)) == 0:
        for _ in range(draw(st.integers(1, 3))):
            i = draw(st.integers(0, len(rows) - 1))
            a, v, b = rows[i]
            if draw(st.booleans()):
                a = draw(stray_text)
            else:
                b = draw(stray_text)
            rows[i] = (a, v, b)
    return rows


def _quotes_file(rows, delim):
    return b"".join(a + delim + repr(v).encode() + delim + b + b"\n" for a, v, b in rows)


def _run_quotes_file(data, delim, precision, path):
    out, stats = io.BytesIO(), {}
    try:
        process_points(io.BytesIO(data), out, lambda v: v * 2,
                       options=PointFileOptions(columns=(2,), delimiter=delim.decode(),
                                                precision=precision, header=False,
                                                skip_invalid=True),
                       dims=(1,), _path=path, _chunk_size=1 << 18, _stats=stats)
    except DataError as err:
        return ("error", str(err)), stats
    return out.getvalue(), stats


@settings(max_examples=200, deadline=None)
@given(quoted_rows(), st.sampled_from([b",", b";", b"\t"]), st.sampled_from([None, 3]))
def test_quotes_anywhere_fast_path_equals_reference(rows, delim, precision):
    # Quoted text columns (mostly valid, sometimes with stray quotes): wherever the
    # vectorised path takes a chunk with quotes, it must agree with the per-line rules.
    data = _quotes_file(rows, delim)
    got, stats = _run_quotes_file(data, delim, precision, "auto")
    ref, _ = _run_quotes_file(data, delim, precision, "slow")
    event("error" if isinstance(ref, tuple) else "output")
    event(f"fast chunks: {bool(stats.get('fast_chunks'))}")
    assert got == ref


@pytest.mark.parametrize("delim", [b",", b";", b"\t"])
def test_valid_quoted_text_fields_take_the_fast_path(delim):
    # The property above only means something if valid quoted files reach the fast path.
    # (an empty first field of a tab file is left to the reference path: not used here)
    texts = [b"ab", b'"a, b"', b'"say ""hi"""', b'""', b'"x;\ty"', b"a x", b'" a "', b""]
    rows = [(texts[i % 7], i * 0.125 - 3.0, texts[(3 * i + 1) % 8]) for i in range(200)]
    data = _quotes_file(rows, delim)
    got, stats = _run_quotes_file(data, delim, None, "auto")
    ref, _ = _run_quotes_file(data, delim, None, "slow")
    assert not isinstance(ref, tuple) and got == ref
    assert stats["fast_chunks"] > 0 and stats["slow_chunks"] == 0
    assert got.splitlines()[2] == b'"say ""hi"""' + delim + b"-5.5" + delim
    assert got.splitlines()[6] == b'" a "' + delim + b"-4.5" + delim + b'""'
    assert got.splitlines()[4] == b'"x;\ty"' + delim + b"-5.0" + delim + b"a x"


def test_quoted_text_columns_stay_on_the_fast_path():
    data = b"id,x,y,z,note\n" + b"".join(
        b'"P %d",%d.125,2.5,-3,"gate, post ""%d"""\n' % (i, i, i) for i in range(3000))
    stats, out = {}, io.BytesIO()
    process_points(io.BytesIO(data), out, lambda v: v, _stats=stats, _chunk_size=8192)
    assert stats["slow_chunks"] == 0 and stats["fast_chunks"] > 5
    assert out.getvalue().splitlines()[5] == b'"P 4",4.125,2.5,-3.0,"gate, post ""4"""'
