"""The C kernel (rotcli.io._kernel) against Python's own float(), repr and '%.Nf',
and the three engine paths (compiled, numpy, reference) against each other.

Skipped where the kernel is not built (the numpy engine then serves)."""

import io
import math
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rotcli.cli.version import engine_line, version_lines
from rotcli.errors import DataError
from rotcli.io import ColumnEdit, PointFileOptions, process_points
from rotcli.io.compiled import engine_name, kernel_available

from pointgen import point_files

needs_kernel = pytest.mark.skipif(not kernel_available(), reason="C kernel not built")


@pytest.fixture(autouse=True)
def kernel_engine(monkeypatch):
    """These tests are about the kernel: use it even in CI's ROTCLI_ENGINE=numpy run."""
    monkeypatch.setenv("ROTCLI_ENGINE", "compiled")


def py_text(v, p=None):
    """Python's own text, without a negative zero (the written rule)."""
    t = repr(v) if p is None else "%.*f" % (p, v)
    return t[1:] if t.startswith("-") and float(t) == 0 else t


def kernel_texts(values, p):
    from rotcli.io import _kernel

    return _kernel.format(np.asarray(values, np.float64).tobytes(), -1 if p is None else p)


def hostile_doubles():
    vals = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 2.225073858507201e-308,
            1.7976931348623157e308, 0.1, 0.2, 0.3, 1 / 3, 2 / 3, 1e16, 9999999999999998.0,
            1e16 - 2, 2.0 ** -13, math.nextafter(2.0 ** -13, 0), math.nextafter(2.0 ** -13, 1),
            1e-4, 0.00012207031249999999, 123456.78901234567, 4503599627370496.5,
            9007199254740993.0, 0.5, 2.5, 0.125, 2.675, 1.0005, 0.0005, 1e15 + 0.5,
            float("nan"), float("inf"), float("-inf")]
    vals += [2.0 ** k for k in range(-1074, 1024)]
    vals += [math.nextafter(2.0 ** k, 0) for k in range(-1000, 1024)]
    vals += [(k + 0.5) / 10 ** d for k in range(0, 2000, 7) for d in range(0, 8)]
    vals += [10.0 ** k for k in range(-20, 20)]
    # integer parts of 8 and 9 digits: where the kernel's word stores give way
    vals += [math.nextafter(1e8, 0), 1e8, 99999999.5, 99999999.99999999, 12345678.123456789,
             math.nextafter(1e7, 0), 1e7 + 0.5]
    rng = np.random.default_rng(5)
    # every binary exponent of '%.Nf''s 64-bit route (m·2^e, -64 < e < 0) and its edges,
    # and exact ties there: (2n + 1)/2^s, whose dropped part is exactly one half
    vals += [math.ldexp(float(m), e) for e in range(-66, 2)
             for m in rng.integers(2 ** 52, 2 ** 53, 12).tolist() + [2 ** 52, 2 ** 53 - 1]]
    vals += [(2 * n + 1) / 2.0 ** s for s in range(1, 24)
             for n in rng.integers(0, 2 ** 20, 12).tolist()]
    vals += rng.integers(0, 2 ** 64, 8000, dtype=np.uint64).view(np.float64).tolist()
    vals += (rng.uniform(-1, 1, 8000) * 10.0 ** rng.integers(-6, 17, 8000)).tolist()
    vals += np.round(rng.uniform(-1e6, 1e6, 5000), 3).tolist()
    return vals + [-v for v in vals]


@needs_kernel
@pytest.mark.parametrize("p", [None, 0, 1, 3, 6, 8, 9, 12, 16, 17, 22])
def test_kernel_texts_are_repr_and_percent_f(p):
    vals = hostile_doubles()
    got = kernel_texts(vals, p)
    fast = 0
    for v, t in zip(vals, got):
        if t is not None:   # None: the kernel hands the value to Python's formatter
            fast += 1
            assert t == py_text(v, p), (v, p)
    # most values take the kernel's own route (past 2^64 * 10^-N Python formats them)
    assert fast > (len(vals) // 3 if p is None or p <= 12 else 8000)


@needs_kernel
@settings(max_examples=150, deadline=None)
@given(st.lists(st.floats(allow_nan=False), min_size=1, max_size=50),
       st.one_of(st.none(), st.integers(0, 22)))
def test_kernel_texts_hypothesis(values, p):
    for v, t in zip(values, kernel_texts(values, p)):
        assert t is None or t == py_text(v, p)


NUMBER_TEXTS = [
    "0", "-0", "+0", "0.0", "-0.000", "0e999", "1", "1.", ".5", "+.5", "-.5e-3", "1e5", "1E+05",
    "2.5E-3", "000.000123", "123456789012345678", "1234567890123456789", "12345678901234567890",
    "9007199254740993", "9007199254740992", "9007199254740994.5", "0.30000000000000004",
    "123456.78901234567", "1.00000000000000011102230246251565404236316680908203125",
    "4.9e-324", "2.4703282292062327e-324", "2.4703282292062328e-324", "2.2250738585072011e-308",
    "1.7976931348623157e308", "1.7976931348623158e308", "1e22", "1e23", "8.41e21",
    "123456789012345678e-21", "0.1e-21", "1e-22", "99999999999999999999e-40", "inf", "-Infinity",
    "nan", "NaN", "-nan", "3.14159265358979323846264338327950288",
]


@needs_kernel
def test_kernel_parses_like_float():
    data = ("id;v\n" + "".join(f"P{i};{t}\n" for i, t in enumerate(NUMBER_TEXTS))).encode()
    vals = []

    def grab(v):
        vals.append(v.copy())
        return v

    stats = {}
    process_points(io.BytesIO(data), io.BytesIO(), grab, dims=(1,),
                   options=PointFileOptions(columns=("2",), header=True), _stats=stats)
    assert stats.get("compiled_chunks") == 1
    got = np.concatenate(vals)[:, 0]
    want = np.array([float(t) for t in NUMBER_TEXTS])
    # bit for bit, signs of zero and nan included
    assert got.view(np.uint64).tolist() == want.view(np.uint64).tolist() or all(
        (math.isnan(a) and math.isnan(b)) or struct.pack("d", a) == struct.pack("d", b)
        for a, b in zip(got, want))


@needs_kernel
@settings(max_examples=150, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=30),
       st.sampled_from(["%r", "%.17g", "%.20e", "%.3f", "%.25g", "%.1e"]))
def test_kernel_parses_generated_texts_like_float(values, fmt):
    texts = [fmt % v for v in values]
    texts = [t for t in texts if math.isfinite(float(t))] or ["1"]   # '%.1e' may round past the max
    data = "".join(f"{t}\n" for t in texts).encode()
    seen = []
    process_points(io.BytesIO(data), io.BytesIO(), lambda v: seen.append(v.copy()) or v,
                   dims=(1,), options=PointFileOptions(header=False))
    got = np.concatenate(seen)[:, 0] if seen else np.empty(0)
    assert [struct.pack("d", g) for g in got] == [struct.pack("d", float(t)) for t in texts]


def test_one_point_too_far_is_an_error_on_every_path():
    for path in ("auto", "numpy", "slow"):
        with pytest.raises(DataError, match="out of the range"):
            process_points(io.BytesIO(b"1,2,3\n1e400,2,3\n"), io.BytesIO(), lambda v: v,
                           _path=path)


# ------------------------------------------------------------ compiled <-> numpy <-> reference
def _scaled(v):
    with np.errstate(over="ignore", invalid="ignore"):
        return -v * 1.5


def _run(data, delim, path, precision, edit, chunk):
    out, msgs, stats = io.BytesIO(), [], {}
    try:
        process_points(io.BytesIO(data), out, _scaled,
                       options=PointFileOptions(delimiter=delim, header=False,
                                                columns=("2", "3", "4"), precision=precision,
                                                skip_invalid=True),
                       edit=edit, report=msgs.append, _path=path, _chunk_size=chunk,
                       _stats=stats)
    except DataError as err:
        return ("error", str(err)), msgs, stats
    return out.getvalue(), msgs, stats


EDITS = [ColumnEdit(), ColumnEdit("replace", ("a", "b", "c", "d")),
         ColumnEdit("keep", ("a", "b", "c", "d"))]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(point_files(), st.one_of(st.none(), st.integers(0, 9)), st.sampled_from([0, 1, 2]),
       st.sampled_from([64, 1 << 18]))
def test_compiled_numpy_reference_agree(file, precision, edit, chunk):
    data, delim = file
    ed = EDITS[edit]
    if ed.mode != "inplace":
        ed = ColumnEdit(ed.mode, ed.new_names[:3])
    got = _run(data, delim, "auto", precision, ed, chunk)
    vec = _run(data, delim, "numpy", precision, ed, chunk)
    ref = _run(data, delim, "slow", precision, ed, chunk)
    assert got[0] == vec[0] == ref[0]
    assert got[1] == vec[1] == ref[1]


@needs_kernel
def test_the_compiled_path_takes_the_common_files():
    rng = np.random.default_rng(3)
    rows = "".join(f"P{i}; {x:.3f} ;{y!r};{z:.6e}\r\n# c\n\n" if i % 7 == 0 else
                   f"P{i};{x:.3f};{y!r};{z:.6e}\n"
                   for i, (x, y, z) in enumerate(rng.normal(0, 1e5, (3000, 3)).tolist()))
    data = ("\ufeffid;x;y;z\n" + rows).encode()
    outs = []
    for path in ("auto", "numpy", "slow"):
        for prec in (None, 4):
            out, stats = io.BytesIO(), {}
            process_points(io.BytesIO(data), out, lambda v: v * -2.0,
                           options=PointFileOptions(precision=prec), _path=path,
                           _chunk_size=4096, _stats=stats)
            outs.append((path, prec, out.getvalue()))
            if path == "auto":
                assert stats["compiled_chunks"] > 10 and stats["slow_chunks"] == 0
    for prec in (None, 4):
        same = {o for p, q, o in outs if q == prec}
        assert len(same) == 1


def test_version_names_the_engine(monkeypatch):
    monkeypatch.setenv("ROTCLI_ENGINE", "numpy")
    assert engine_name() == "numpy"
    assert engine_line() == "engine numpy (forced by ROTCLI_ENGINE=numpy)" or not kernel_available()
    assert engine_line() in version_lines()
    monkeypatch.delenv("ROTCLI_ENGINE")
    assert engine_name() == ("compiled" if kernel_available() else "numpy")
    assert engine_line().startswith(f"engine {engine_name()} (")


@needs_kernel
def test_kernel_counts_newlines_like_bytes_count():
    # 16-byte blocks summed 255 at a time, then 8-byte words, then bytes: every seam
    from rotcli.io import _kernel

    rng = np.random.default_rng(11)
    for n in (0, 1, 7, 8, 15, 16, 17, 16 * 255 - 1, 16 * 255, 16 * 255 + 9, 3 * 16 * 255 + 23):
        for share in (0.0, 0.03, 0.5, 1.0):
            data = np.where(rng.random(n) < share, 10, rng.integers(0, 256, n)).astype(np.uint8)
            data = data.tobytes()
            assert _kernel.count_lines(data) == data.count(b"\n"), (n, share)
            assert _kernel.count_lines(memoryview(data)[3:]) == data[3:].count(b"\n")
