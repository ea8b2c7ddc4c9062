"""The kernel's one-pass affine path (rotcli.io.compiled.AffinePath) against the
two-step compiled path, the numpy path, the reference path, and against the
written arithmetic order evaluated with Python floats (no numpy at all).

Skipped where the kernel is not built (the numpy engine then serves)."""

import io

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rotcli.errors import DataError
from rotcli.io import ColumnEdit, PointFileOptions, process_points
from rotcli.io.compiled import kernel_available
from rotcli.math.rotation import Rotation
from rotcli.math.similarity import Similarity, SimilarityMap
from rotcli.math.steps import AffineSteps

from pointgen import point_files

pytestmark = pytest.mark.skipif(not kernel_available(), reason="C kernel not built")


@pytest.fixture(autouse=True)
def kernel_engine(monkeypatch):
    """These tests are about the kernel: use it even in CI's ROTCLI_ENGINE=numpy run."""
    monkeypatch.setenv("ROTCLI_ENGINE", "compiled")


FINITE = st.floats(-3.0, 3.0, allow_nan=False).map(lambda v: 0.0 if abs(v) < 0.3 else v)


@st.composite
def affine_steps(draw, k=3):
    mat = np.array([[draw(FINITE) for _ in range(k)] for _ in range(k)])
    vec = st.one_of(st.none(), st.lists(st.floats(-1e6, 1e6), min_size=k, max_size=k))
    scale = draw(st.sampled_from([1.0, 0.5, 1.0000123, 3.0]))
    return AffineSteps(mat, pre=draw(vec), scale=scale, divide=draw(st.booleans()),
                       post=draw(vec))


def run(data, transform, *, path="auto", precision=None, delim=None, edit=ColumnEdit(),
        chunk=1 << 18, columns=("2", "3", "4"), header=False, decimal_comma=False):
    out, msgs, stats = io.BytesIO(), [], {}
    try:
        process_points(io.BytesIO(data), out, transform,
                       options=PointFileOptions(delimiter=delim, header=header, columns=columns,
                                                precision=precision, skip_invalid=True,
                                                decimal_comma=decimal_comma),
                       edit=edit, report=msgs.append, dims=(2, 3), _path=path,
                       _chunk_size=chunk, _stats=stats)
    except DataError as err:
        return ("error", str(err)), msgs, stats
    return out.getvalue(), msgs, stats


EDITS = [ColumnEdit(), ColumnEdit("replace", ("a", "b", "c")), ColumnEdit("keep", ("a", "b", "c"))]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(point_files(), affine_steps(), st.one_of(st.none(), st.integers(0, 9)),
       st.sampled_from([0, 1, 2]), st.sampled_from([64, 1 << 18]))
def test_affine_path_agrees_with_every_other_path(file, steps, precision, edit, chunk):
    data, delim = file
    kw = dict(precision=precision, delim=delim, edit=EDITS[edit], chunk=chunk)
    fused = run(data, steps, **kw)
    two_step = run(data, lambda v: steps.apply(v), **kw)   # not a PointMap: no affine path
    vec = run(data, steps, path="numpy", **kw)
    ref = run(data, steps, path="slow", **kw)
    assert fused[0] == two_step[0] == vec[0] == ref[0]
    assert fused[1] == two_step[1] == vec[1] == ref[1]
    assert "affine_chunks" not in two_step[2]


def seed_formula(r, t, s, x):
    """X = T + s·R·x with Python floats, in the written order ((r0·x + r1·y) + r2·z)·s + t."""
    return [((r[i][0] * x[0] + r[i][1] * x[1]) + r[i][2] * x[2]) * s + t[i] for i in range(3)]


def test_affine_path_is_the_seed_formula_in_python_floats():
    rng = np.random.default_rng(11)
    pts = np.round(rng.uniform([4.8e5, 4.2e6, 0], [5.2e5, 4.3e6, 500], (20000, 3)), 3)
    text = "id,x,y,z\n" + "".join(f"P{i},{a:.3f},{b:.3f},{c:.3f}\n" for i, (a, b, c)
                                 in enumerate(pts.tolist()))
    sim = Similarity(Rotation.from_opk([1.2, -0.7, 35.5]), translation=(-5e5, -4.25e6, 10.0),
                     scale=1.0000215)
    r, t = sim.rotation.as_matrix().tolist(), sim.translation.tolist()
    given = [[float(v) for v in line.split(",")[1:]] for line in text.splitlines()[1:]]
    for precision in (None, 3, 6):
        out, msgs, stats = run(text.encode(), SimilarityMap(sim), precision=precision,
                               columns=None, header=None, chunk=1 << 16)
        assert stats["affine_chunks"] > 5 and stats["slow_chunks"] == 0
        lines = out.decode().splitlines()
        assert lines[0] == "id,x,y,z"
        for i, (line, x) in enumerate(zip(lines[1:], given, strict=True)):
            want = [repr(v) if precision is None else "%.*f" % (precision, v)
                    for v in seed_formula(r, t, sim.scale, x)]
            assert line == ",".join([f"P{i}"] + want)


def test_inverse_two_d_whitespace_crlf_and_decimal_comma():
    sim = Similarity(Rotation.from_opk([0, 0, 33.3]), translation=(100.5, -20.25, 0.0), scale=2.0)
    rows = "".join(f"  P{i}\t{i * 1.25:.2f}   {-i * 3.5:.3f} keep\r\n" if i % 5 else "# c\r\n\r\n"
                   for i in range(4000))
    comma = rows.replace(".", ",")
    for data, delim, dc in ((rows, " ", False), (comma.replace("\t", ";").replace("   ", ";")
                                                  .replace(" keep", ";keep"), ";", True)):
        for inverse in (False, True):
            f = SimilarityMap(sim, inverse)
            kw = dict(columns=("2", "3"), delim=delim, decimal_comma=dc, chunk=1 << 14)
            for precision in (None, 4):
                fused = run(data.encode(), f, precision=precision, **kw)
                ref = run(data.encode(), f, precision=precision, path="slow", **kw)
                assert fused[0] == ref[0] and fused[1] == ref[1]
                assert not isinstance(fused[0], tuple), fused[0]
                assert fused[2]["affine_chunks"] > 3


def test_output_longer_than_the_buffer_guess():
    """Short inputs, long outputs: the kernel grows its bytes object (first 2× + 4 KiB
    without a precision, as here)."""
    data = "".join(f"{i % 10},{i % 7},{i % 3}\n" for i in range(50000)).encode()
    steps = AffineSteps(np.array([[1 / 3, 2 / 7, 1e-3], [-1 / 9, 1 / 11, 5.0], [0.1, 0.2, 0.3]]),
                        post=np.array([1e6 / 7, -1 / 13, 0.0]))
    fused = run(data, steps, columns=("1", "2", "3"), chunk=1 << 20)
    ref = run(data, steps, columns=("1", "2", "3"), path="numpy", chunk=1 << 20)
    assert fused[2]["affine_chunks"] == 1
    assert len(fused[0]) > 5 * len(data)
    assert fused[0] == ref[0]


def test_declined_chunks_take_the_other_paths():
    """A quote, an inf, a 20-digit number, a value past the formatter's range: the
    affine path declines and the two-step paths give the same bytes and messages."""
    steps = AffineSteps(np.eye(3) * 1e300)
    for bad in ('P1,"1",2,3\n', "P1,inf,2,3\n", "P1,1.2345678901234567890123,2,3\n",
                "P1,1e10,2,3\n", "P1,1,2\n", "P1,1,2,3,4,5\n"):
        data = ("P0,1,2,3\n" * 50 + bad + "P2,4,5,6\n" * 50).encode()
        fused = run(data, steps)
        ref = run(data, steps, path="slow")
        assert fused[0] == ref[0] and fused[1] == ref[1], bad
        assert "affine_chunks" not in fused[2]


def test_lines_of_every_length_around_the_newline_search_blocks():
    """The newline is looked for 16 bytes at a time in a line's first 64, then by memchr:
    lines of 5 to 140 bytes (the id pads them), LF and CRLF, the last line without one."""
    steps = AffineSteps(Rotation.from_opk([1.2, -0.7, 35.5]).as_matrix(),
                        post=np.array([-500000.0, -4250000.0, 0.0]))
    lines = [f"{'P' * (n % 97)},{500000 + n / 8},{4250000 - n / 4},{n % 50}.5" for n in range(400)]
    for end in ("\n", "\r\n"):
        data = (end.join(lines) + end + "Q,1,2,3").encode()
        for precision in (None, 6):
            fused = run(data, steps, precision=precision, chunk=1 << 12)
            ref = run(data, steps, precision=precision, path="slow")
            assert fused[0] == ref[0] and fused[1] == ref[1]
            assert fused[2].get("affine_chunks", 0) > 0


@pytest.mark.parametrize("piece", [(0, -1, 99), (0, -3, 2), (1, 3, 0), (1, -1, 0), (5, 0, 0)])
def test_a_piece_out_of_range_is_refused_not_read(piece):
    """The kernel checks the plan's pieces once (cuts of the fields read, or the line's
    two ends; values of the rows mapped) before it indexes with them per row."""
    from rotcli.io import _kernel

    good = np.array([0, -1, -2], np.int32)          # the whole line, untouched
    args = [b"1,2,3\n", ord(","), 0, np.array([0, 1, 2], np.int32), 2, -1, None,
            np.eye(3).tobytes(), 3, b"", 1.0, 0, b"", -1, ord(",")]
    args[6] = good
    assert _kernel.affine(*args) == (b"1,2,3\n", 1)
    args[6] = np.array(piece, np.int32)
    with pytest.raises(ValueError, match="piece"):
        _kernel.affine(*args)
