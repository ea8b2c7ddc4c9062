"""``rotcli convert FILE --from … --to …``: batch conversion of camera orientations.

Driven through click (``CliRunner`` on :data:`rotcli.cli.main.cli`, and
:func:`rotcli.cli.main.main` for exit codes and the one-line error).  Every
number is checked against an independent oracle -- scipy's
``Rotation.from_euler('XYZ', …)`` (= R_Ω·R_Φ·R_Κ), ``as_quat(scalar_first=True)``
with rotcli's canonical sign (q0 ≥ 0), ``as_rotvec``, ``as_matrix``, and
transforms3d -- never against rotcli output captured once.  Passthrough is
checked byte for byte against the bytes the test itself wrote.
"""

from __future__ import annotations

import math
import re
import zlib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation as SciRot
from transforms3d import axangles, euler, quaternions

from rotcli.cli.main import cli

from cliutil import invoke, run  # noqa: E402  (tests/cli helpers)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FORMS = ("opk", "quat", "axis-angle", "matrix")
WIDTH = {"opk": 3, "quat": 4, "axis-angle": 4, "matrix": 9}
MATRIX_NAMES = [f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)]
HALF_TURN = {"deg": 180.0, "rad": math.pi, "gon": 200.0}
NUMBER = re.compile(rb"-?[0-9]+\.[0-9]+(e[+-]?[0-9]+)?")
ERROR_LINE = re.compile(r"rotcli: error: (?P<src>[^\n]+?):(?P<line>[0-9]+): (?P<msg>[^\n]+)\n")


# ------------------------------------------------------------------ running rotcli
def one_error(err: str, source, line: int) -> str:
    """The single ``rotcli: error: FILE:LINE: ...`` line; returns its message."""
    assert err.count("\n") == 1, err
    m = ERROR_LINE.fullmatch(err)
    assert m, err
    assert m["src"] == str(source) and int(m["line"]) == line, err
    assert "Traceback" not in err
    return m["msg"]


# ------------------------------------------------------------------ oracles (scipy, transforms3d)
def canonical(q):
    """rotcli's sign rule on scalar-first quaternions: the first non-zero component > 0."""
    q = np.array(q, dtype=float, ndmin=2)
    lead = q[np.arange(len(q)), np.argmax(q != 0, axis=1)]
    return np.where((lead < 0)[:, None], -q, q)


def to_deg(values, units):
    return np.asarray(values, float) * 180.0 / HALF_TURN[units]


def from_deg(values, units):
    return np.asarray(values, float) * HALF_TURN[units] / 180.0


def sci_rotation(form, values, *, units="deg", scalar_last=False) -> SciRot:
    """The rotations that rows of ``form`` denote, built by scipy alone."""
    v = np.array(values, dtype=float, ndmin=2)
    if form == "opk":
        return SciRot.from_euler("XYZ", to_deg(v, units), degrees=True)
    if form == "quat":
        return SciRot.from_quat(v, scalar_first=not scalar_last)
    if form == "axis-angle":
        axis = v[:, :3] / np.linalg.norm(v[:, :3], axis=1, keepdims=True)
        return SciRot.from_rotvec(axis * np.radians(to_deg(v[:, 3], units))[:, None])
    return SciRot.from_matrix(v.reshape(-1, 3, 3))


def sci_form(form, rot: SciRot, *, units="deg", scalar_last=False) -> np.ndarray:
    """Rows of ``form`` for scipy rotations (what a file of that form would hold)."""
    if form == "opk":
        return from_deg(rot.as_euler("XYZ", degrees=True), units)
    if form == "quat":
        q = canonical(rot.as_quat(scalar_first=True))
        return np.roll(q, -1, axis=1) if scalar_last else q
    if form == "axis-angle":
        rv = rot.as_rotvec()
        angle = np.linalg.norm(rv, axis=1)
        axis = rv / np.where(angle > 0, angle, 1.0)[:, None]
        return np.column_stack([axis, from_deg(np.degrees(angle), units)])
    return rot.as_matrix().reshape(-1, 9)


def check_form(form, got, rot: SciRot, *, units="deg", scalar_last=False, atol=1e-12, sample=1):
    """Rows ``got`` written by rotcli in ``form`` are the rotations ``rot`` (and canonical).

    scipy checks every row (vectorised); the per-row transforms3d cross-check takes every
    ``sample``-th row (a stride, for files of many thousand rows).
    """
    got = np.array(got, dtype=float, ndmin=2)
    want_m = rot.as_matrix()
    if form == "opk":
        deg = to_deg(got, units)
        assert np.all(deg[:, [0, 2]] > -180) and np.all(deg[:, [0, 2]] <= 180)
        assert np.all(np.abs(deg[:, 1]) <= 90)
        got_m = SciRot.from_euler("XYZ", deg, degrees=True).as_matrix()
        np.testing.assert_allclose(got_m, want_m, rtol=0, atol=atol * 10)
        # transforms3d: 'rxyz' is R_Ω·R_Φ·R_Κ
        for row, m in zip(np.radians(deg)[::sample], want_m[::sample]):
            np.testing.assert_allclose(euler.euler2mat(*row, "rxyz"), m, rtol=0, atol=atol * 10)
        return
    if form == "quat":
        q = np.roll(got, 1, axis=1) if scalar_last else got
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(canonical(q), q)
        np.testing.assert_allclose(q, canonical(rot.as_quat(scalar_first=True)), rtol=0,
                                   atol=atol)
        # transforms3d's quaternions are (w, x, y, z) too
        for qq, m in zip(q[::sample], want_m[::sample]):
            np.testing.assert_allclose(quaternions.quat2mat(qq), m, rtol=0, atol=atol * 10)
        return
    if form == "axis-angle":
        axis, deg = got[:, :3], to_deg(got[:, 3], units)
        assert np.all(deg >= 0) and np.all(deg <= 180)
        np.testing.assert_allclose(np.linalg.norm(axis, axis=1), 1.0, rtol=0, atol=1e-14)
        np.testing.assert_allclose(axis * np.radians(deg)[:, None], rot.as_rotvec(), rtol=0,
                                   atol=atol * 100)
        for a, d, m in zip(axis[::sample], deg[::sample], want_m[::sample]):
            np.testing.assert_allclose(axangles.axangle2mat(a, math.radians(d)), m, rtol=0,
                                       atol=atol * 100)
        return
    np.testing.assert_allclose(got.reshape(-1, 3, 3), want_m, rtol=0, atol=atol)


def split_all(got):
    """Columns of ``--to all``: opk (3), quat (4), axis-angle (4), matrix (9)."""
    got = np.asarray(got)
    out, at = {}, 0
    for form in FORMS:
        out[form] = got[:, at:at + WIDTH[form]]
        at += WIDTH[form]
    assert at == got.shape[1]
    return out


def new_names(to, scalar_last=False):
    names = {"opk": ["omega", "phi", "kappa"],
             "quat": ["qx", "qy", "qz", "qw"] if scalar_last else ["q0", "q1", "q2", "q3"],
             "axis-angle": ["ax", "ay", "az", "angle"], "matrix": MATRIX_NAMES}
    return [n for f in FORMS for n in names[f]] if to == "all" else names[to]


# ------------------------------------------------------------------ files
def text(v) -> str:
    return repr(float(v))


def write_csv(path, header, rows, *, sep=",", term="\n"):
    lines = ([sep.join(header)] if header else []) + [sep.join(map(str, r)) for r in rows]
    path.write_bytes("".join(line + term for line in lines).encode("utf-8"))
    return path


def form_file(tmp_path, form, values, *, scalar_last=False, name="in.csv", ids=True):
    """``id,<form columns>,note`` with the values written losslessly."""
    names = new_names(form, scalar_last)
    rows = [([f"P{i}"] if ids else []) + [text(v) for v in row] + [f"n {i}"]
            for i, row in enumerate(np.atleast_2d(values))]
    return write_csv(tmp_path / name, (["id"] if ids else []) + names + ["note"], rows)


def data_rows(stdout: str, sep=","):
    """(header fields, rows of fields) of a text output without comments."""
    lines = [ln for ln in stdout.splitlines() if ln and not ln.startswith("#")]
    return lines[0].split(sep), [ln.split(sep) for ln in lines[1:]]


def numbers_of(rows, start, count):
    return np.array([[float(x) for x in r[start:start + count]] for r in rows])


def random_rotations(n, seed):
    return SciRot.random(n, random_state=seed)


# ================================================================== 1. forms, columns, names
PAIRS = [(a, b) for a in FORMS for b in FORMS + ("all",)]


@pytest.mark.parametrize("from_, to", PAIRS)
def test_every_pair_agrees_with_scipy(tmp_path, from_, to):
    rot = random_rotations(40, seed=zlib.crc32(f"{from_}->{to}".encode()))   # same every run
    src = form_file(tmp_path, from_, sci_form(from_, rot))
    result = invoke("convert", src, "--from", from_, "--to", to)
    assert result.exit_code == 0, (result.stderr, result.exception)
    assert result.stderr == ""
    header, rows = data_rows(result.stdout)
    names = new_names(to)
    assert header == ["id"] + names + ["note"]
    assert [r[0] for r in rows] == [f"P{i}" for i in range(40)]
    assert [r[-1] for r in rows] == [f"n {i}" for i in range(40)]
    got = numbers_of(rows, 1, len(names))
    blocks = split_all(got) if to == "all" else {to: got}
    for form, values in blocks.items():
        check_form(form, values, rot)


@pytest.mark.parametrize("from_, to", [(a, b) for a in FORMS for b in FORMS])
def test_round_trip_through_every_pair(tmp_path, from_, to):
    """from → to → from gives back the input rows (canonical forms, away from gimbal lock)."""
    rot = random_rotations(30, seed=7)
    original = sci_form(from_, rot)
    src = form_file(tmp_path, from_, original)
    mid = tmp_path / "mid.csv"
    back = tmp_path / "back.csv"
    assert invoke("convert", src, "--from", from_, "--to", to, "-o", mid).exit_code == 0
    result = invoke("convert", mid, "--from", to, "--to", from_, "-o", back)
    assert result.exit_code == 0 and result.stderr == ""
    header, rows = data_rows(back.read_text())
    assert header == ["id"] + new_names(from_) + ["note"]
    got = numbers_of(rows, 1, WIDTH[from_])
    tol = {"opk": 1e-9, "quat": 1e-13, "axis-angle": 1e-9, "matrix": 1e-13}[from_]
    if from_ == "opk":   # compare angles modulo a full turn
        diff = (got - original + 180.0) % 360.0 - 180.0
        np.testing.assert_allclose(diff, 0.0, rtol=0, atol=tol)
    else:
        np.testing.assert_allclose(got, original, rtol=0, atol=tol)
    # the untouched columns came back byte for byte
    assert back.read_bytes().splitlines()[1:] and all(
        a.split(b",")[0] == b.split(b",")[0] and a.split(b",")[-1] == b.split(b",")[-1]
        for a, b in zip(src.read_bytes().splitlines(), back.read_bytes().splitlines()))


def test_opk_to_quat_matches_the_formula_and_scipy_exactly_enough(tmp_path):
    # a few hand-picked attitudes of aerial cameras plus the half turns
    opk = np.array([[0, 0, 0], [10, 20, 30], [-1.2, 0.7, 35.5], [180, 0, 0], [0, 0, 180],
                    [0, 180, 0], [-179.999, 45, 179.999], [2.5, -3.1, -92.6]])
    src = form_file(tmp_path, "opk", opk)
    result = invoke("convert", src, "--from", "opk", "--to", "quat")
    _, rows = data_rows(result.stdout)
    q = numbers_of(rows, 1, 4)
    # product of the seed's elementary rotations as quaternions: q = q_x(Ω)·q_y(Φ)·q_z(Κ)
    for (o, p, k), got in zip(np.radians(opk), q):
        qx = [math.cos(o / 2), math.sin(o / 2), 0, 0]
        qy = [math.cos(p / 2), 0, math.sin(p / 2), 0]
        qz = [math.cos(k / 2), 0, 0, math.sin(k / 2)]
        want = quaternions.qmult(quaternions.qmult(qx, qy), qz)
        np.testing.assert_allclose(got, canonical(want)[0], rtol=0, atol=1e-15)
    check_form("quat", q, SciRot.from_euler("XYZ", opk, degrees=True), atol=1e-15)
    assert q[0].tolist() == [1.0, 0.0, 0.0, 0.0]
    assert b"-0.0," not in result.stdout_bytes and b",-0.0\n" not in result.stdout_bytes


@pytest.mark.parametrize("header, order", [
    (["q0", "q1", "q2", "q3"], [0, 1, 2, 3]),
    (["qw", "qx", "qy", "qz"], [0, 1, 2, 3]),
    (["QX", "Qy", "qz", "QW"], [1, 2, 3, 0]),   # names, any case, any order
])
def test_default_quaternion_columns(tmp_path, header, order):
    rot = random_rotations(5, seed=3)
    q = sci_form("quat", rot)
    rows = [["a"] + [text(v) for v in row[order]] + ["z"] for row in q]
    src = write_csv(tmp_path / "q.csv", ["name"] + header + ["t"], rows)
    result = invoke("convert", src, "--from", "quat", "--to", "opk")
    assert result.exit_code == 0, result.stderr
    head, out = data_rows(result.stdout)
    assert head == ["name", "omega", "phi", "kappa", "t"]
    check_form("opk", numbers_of(out, 1, 3), rot)


@pytest.mark.parametrize("form, header", [
    ("opk", ["OMEGA", "Phi", "kappa"]),
    ("axis-angle", ["ax", "ay", "az", "angle"]),
    ("matrix", [n.upper() for n in MATRIX_NAMES]),
])
def test_default_columns_from_the_header(tmp_path, form, header):
    rot = random_rotations(6, seed=11)
    rows = [["x"] + [text(v) for v in row] for row in sci_form(form, rot)]
    src = write_csv(tmp_path / "f.csv", ["label"] + header, rows)
    result = invoke("convert", src, "--from", form, "--to", "quat")
    assert result.exit_code == 0, result.stderr
    head, out = data_rows(result.stdout)
    assert head == ["label", "q0", "q1", "q2", "q3"]
    check_form("quat", numbers_of(out, 1, 4), rot)


def test_scalar_last_reads_and_writes_xyzw(tmp_path):
    rot = random_rotations(8, seed=5)
    src = form_file(tmp_path, "quat", sci_form("quat", rot, scalar_last=True), scalar_last=True)
    result = invoke("convert", src, "--from", "quat", "--to", "quat", "--scalar-last")
    head, rows = data_rows(result.stdout)
    assert head == ["id", "qx", "qy", "qz", "qw", "note"]
    check_form("quat", numbers_of(rows, 1, 4), rot, scalar_last=True)
    # opk in, x y z w out
    src = form_file(tmp_path, "opk", sci_form("opk", rot), name="o.csv")
    result = invoke("convert", src, "--from", "opk", "--to", "quat", "--scalar-last")
    head, rows = data_rows(result.stdout)
    assert head[1:5] == ["qx", "qy", "qz", "qw"]
    got = numbers_of(rows, 1, 4)
    check_form("quat", got, rot, scalar_last=True)
    np.testing.assert_allclose(got, rot.as_quat() * np.sign(rot.as_quat()[:, 3:]), rtol=0,
                               atol=1e-12)   # scipy's own (x, y, z, w) order


def test_columns_by_index_and_by_name(tmp_path):
    rot = random_rotations(6, seed=8)
    opk = sci_form("opk", rot)
    # no header, orientation in columns 3,5,2 (kappa first in the file)
    rows = [[f"C{i}", text(o[2]), "mid", text(o[0]), "x", text(o[1])] for i, o in enumerate(opk)]
    src = write_csv(tmp_path / "n.csv", None, rows)
    result = invoke("convert", src, "--from", "opk", "--to", "quat", "-c", "4,6,2")
    assert result.exit_code == 0, result.stderr
    out = [ln.split(",") for ln in result.stdout.splitlines()]
    # replaced: the three fields go, the four new ones sit where the leftmost was (field 2)
    assert [r[:1] + r[5:] for r in out] == [[f"C{i}", "mid", "x"] for i in range(6)]
    check_form("quat", numbers_of(out, 1, 4), rot)
    # by name with a header
    src = write_csv(tmp_path / "h.csv", ["id", "K", "note", "O", "x", "P"], rows)
    result = invoke("convert", src, "--from", "opk", "--to", "quat", "-c", "o,p,k")
    head, out = data_rows(result.stdout)
    assert head == ["id", "q0", "q1", "q2", "q3", "note", "x"]
    check_form("quat", numbers_of(out, 1, 4), rot)


def test_keep_puts_the_new_columns_right_after_the_old(tmp_path):
    rot = random_rotations(4, seed=9)
    opk = sci_form("opk", rot)
    src = form_file(tmp_path, "opk", opk)
    result = invoke("convert", src, "--from", "opk", "--to", "all", "--keep")
    assert result.exit_code == 0
    head, rows = data_rows(result.stdout)
    assert head == ["id", "omega", "phi", "kappa"] + new_names("all") + ["note"]
    original = [ln.split(",") for ln in src.read_text().splitlines()[1:]]
    assert [r[:4] for r in rows] == [r[:4] for r in original]   # the old text, unchanged
    assert [r[-1] for r in rows] == [r[-1] for r in original]
    for form, values in split_all(numbers_of(rows, 4, 20)).items():
        check_form(form, values, rot)


def test_units_and_out_units(tmp_path):
    rot = random_rotations(10, seed=12)
    for units, out_units in [("rad", "deg"), ("gon", "rad"), ("deg", "gon"), ("gon", None)]:
        src = form_file(tmp_path, "opk", sci_form("opk", rot, units=units))
        extra = ["--out-units", out_units] if out_units else []
        written = out_units or units
        result = invoke("convert", src, "--from", "opk", "--to", "all", "--units", units, *extra)
        assert result.exit_code == 0, result.stderr
        _, rows = data_rows(result.stdout)
        blocks = split_all(numbers_of(rows, 1, 20))
        check_form("opk", blocks["opk"], rot, units=written)
        check_form("axis-angle", blocks["axis-angle"], rot, units=written)
        check_form("quat", blocks["quat"], rot)
        check_form("matrix", blocks["matrix"], rot)
    # axis-angle read in gon
    src = form_file(tmp_path, "axis-angle", sci_form("axis-angle", rot, units="gon"))
    result = invoke("convert", src, "--from", "axis-angle", "--to", "quat", "--units", "gon")
    check_form("quat", numbers_of(data_rows(result.stdout)[1], 1, 4), rot)
    # exact unit values: 100 gon is a quarter turn
    src = write_csv(tmp_path / "g.csv", ["omega", "phi", "kappa"], [["0", "0", "100"]])
    result = invoke("convert", src, "--from", "opk", "--to", "opk", "--units", "gon",
                    "--out-units", "deg")
    assert data_rows(result.stdout)[1] == [["0.0", "0.0", "90.0"]]


def test_precision(tmp_path):
    rot = random_rotations(20, seed=13)
    src = form_file(tmp_path, "opk", sci_form("opk", rot))
    result = invoke("convert", src, "--from", "opk", "--to", "quat", "--precision", "4")
    _, rows = data_rows(result.stdout)
    assert all(re.fullmatch(r"-?[0-9]+\.[0-9]{4}", x) for r in rows for x in r[1:5])
    np.testing.assert_allclose(numbers_of(rows, 1, 4), sci_form("quat", rot), rtol=0,
                               atol=0.5e-4 + 1e-15)
    assert all(r[0] == f"P{i}" and r[-1] == f"n {i}" for i, r in enumerate(rows))


def test_standard_input_and_output_file(tmp_path):
    rot = random_rotations(5, seed=14)
    data = form_file(tmp_path, "opk", sci_form("opk", rot)).read_bytes()
    result = invoke("convert", "-", "--from", "opk", "--to", "matrix", input=data)
    assert result.exit_code == 0, result.stderr
    check_form("matrix", numbers_of(data_rows(result.stdout)[1], 1, 9), rot)
    out = tmp_path / "out.csv"
    result = invoke("convert", "--from", "opk", "--to", "matrix", "-o", out, input=data)
    assert result.exit_code == 0 and result.stdout == "" and result.stderr == ""
    assert out.read_bytes() == invoke("convert", "-", "--from", "opk", "--to", "matrix",
                                      input=data).stdout_bytes


def test_main_and_cli_give_the_same_bytes(tmp_path, capsys):
    src = form_file(tmp_path, "opk", sci_form("opk", random_rotations(7, seed=15)))
    out = tmp_path / "o.csv"
    code, stdout, stderr = run(capsys, "convert", src, "--from", "opk", "--to", "all", "-o", out)
    assert (code, stdout, stderr) == (0, "", "")
    assert out.read_bytes() == invoke("convert", src, "--from", "opk", "--to", "all").stdout_bytes


# ================================================================== byte-exact passthrough
def test_in_place_replacement_with_byte_exact_passthrough(tmp_path):
    rot = random_rotations(4, seed=16)
    opk = sci_form("opk", rot)
    t = [[text(v) for v in row] for row in opk]
    raw = b"".join([
        b"\xef\xbb\xbf# survey 2026, flight 3; \xff\xfe not utf-8\r\n",
        b"\r\n",
        b"id;omega;phi;kappa;note;extra\r\n",
        b"A 1;" + ";".join(t[0]).encode() + b";\"quoted; with delim\";\xe9t\xe9\r\n",
        b"# mid comment\n",
        b"   \t\n",
        b"B;" + ";".join(t[1]).encode() + b";;  spaced  \r\n",
        b"C;" + ";".join(t[2]).encode() + b";caf\xc3\xa9;\xff\r\n",
        b"D;" + ";".join(t[3]).encode() + b";last;no newline",
    ])
    src = tmp_path / "p.csv"
    src.write_bytes(raw)
    result = invoke("convert", src, "--from", "opk", "--to", "quat")
    assert result.exit_code == 0, (result.stderr, result.exception)
    out = result.stdout_bytes.split(b"\n")
    lines = raw.split(b"\n")
    assert len(out) == len(lines)
    assert out[0] == lines[0] and out[1] == lines[1] and out[4] == lines[4] and out[5] == lines[5]
    assert out[2] == b"id;q0;q1;q2;q3;note;extra\r"
    tails = [b";\"quoted; with delim\";\xe9t\xe9\r", b";;  spaced  \r", b";caf\xc3\xa9;\xff\r",
             b";last;no newline"]
    heads = [b"A 1;", b"B;", b"C;", b"D;"]
    got = []
    for line, head, tail in zip([out[3], out[6], out[7], out[8]], heads, tails):
        assert line.startswith(head) and line.endswith(tail), line
        middle = line[len(head):len(line) - len(tail)].split(b";")
        assert len(middle) == 4 and all(NUMBER.fullmatch(x) for x in middle)
        got.append([float(x) for x in middle])
    check_form("quat", got, rot)


# ------------------------------------------------------------------ hypothesis: random files
DELIMS = [",", ";", "\t"]
TEXT_ALPHABET = st.characters(codec="utf-8", exclude_characters=",;\t\"\r\n#",
                              exclude_categories=("Cs", "Cc"))


@st.composite
def text_field(draw, delim):
    kind = draw(st.sampled_from(["plain", "plain", "quoted", "bytes", "empty"]))
    if kind == "empty":
        return b""
    if kind == "bytes":   # not UTF-8: must pass through untouched
        return b"x" + draw(st.binary(min_size=1, max_size=3).filter(
            lambda b: not set(b) & set(b",;\t\"\r\n#") and b[:1] not in (b" ",))) + b"\xff"
    s = draw(st.text(TEXT_ALPHABET, min_size=1, max_size=8)).encode("utf-8")
    if kind == "quoted":
        return b'"' + s + delim.encode() + b' "'
    return s


@st.composite
def random_file(draw):
    """A random point file of orientations, and everything needed to check its conversion."""
    form = draw(st.sampled_from(FORMS))
    to = draw(st.sampled_from(FORMS + ("all",)))
    scalar_last = draw(st.booleans())
    keep = draw(st.booleans())
    units = draw(st.sampled_from(["deg", "rad", "gon"]))
    out_units = draw(st.sampled_from([None, "deg", "rad", "gon"]))
    delim = draw(st.sampled_from(DELIMS))
    k = WIDTH[form]
    n_text = draw(st.integers(0, 3))
    perm = draw(st.permutations(range(k + n_text)))
    pos = list(perm[:k])          # file position of each component, in value order
    has_header = draw(st.booleans())
    header_flag = draw(st.sampled_from([None, "--header"] if has_header else [None, "--no-header"]))
    by_index = not has_header or draw(st.booleans())
    n = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**32 - 1))
    rot = random_rotations(n, seed)
    values = sci_form(form, rot, units=units, scalar_last=scalar_last)
    style = draw(st.sampled_from(["repr", "exp", "fixed"] if form in ("opk", "axis-angle")
                                 else ["repr", "exp"]))

    def num(v):
        if style == "repr":
            return repr(float(v)).encode()
        if style == "exp":
            return f"{v:.17e}".encode()
        return f"{v:.9f}".encode()

    d = delim.encode()
    lines = []   # (kind, fields or content, terminator)
    terms = draw(st.lists(st.sampled_from([b"\n", b"\r\n"]), min_size=200, max_size=200))
    ti = iter(terms)

    def extra_lines():
        out = []
        for _ in range(draw(st.integers(0, 2))):
            kind = draw(st.sampled_from(["comment", "blank"]))
            if kind == "comment":
                body = b"#" + draw(st.text(st.characters(codec="utf-8", exclude_characters="\r\n",
                                                         exclude_categories=("Cs",)),
                                           max_size=12)).encode("utf-8")
            else:
                body = draw(st.sampled_from([b"", b" ", b"\t ", b"  "]))
            out.append(("pass", body, next(ti)))
        return out

    if form == "quat":
        names = ["qx", "qy", "qz", "qw"] if scalar_last else draw(st.sampled_from(
            [["q0", "q1", "q2", "q3"], ["qw", "qx", "qy", "qz"]]))
    else:
        names = new_names(form)
    names = [draw(st.sampled_from([nm, nm.upper()])) for nm in names]
    lines += extra_lines()
    if has_header:
        header = [b""] * (k + n_text)
        for i, p in enumerate(pos):
            header[p] = names[i].encode()
        for j, p in enumerate(perm[k:]):
            header[p] = f"c{j}".encode()
        lines.append(("header", header, next(ti)))
    for r in range(n):
        lines += extra_lines()
        fields = [None] * (k + n_text)
        for i, p in enumerate(pos):
            fields[p] = num(values[r, i])
        for p in perm[k:]:
            fields[p] = draw(text_field(delim))
        if fields[0][:1] in (b"#", b" ", b"\t") or all(f.strip(b" \t") == b"" for f in fields):
            fields[0] = b"x" + fields[0]
        lines.append(("row", fields, next(ti)))
    lines += extra_lines()
    if draw(st.booleans()) and lines[-1][1] != b"":   # no final newline
        kind, body, _ = lines[-1]
        lines[-1] = (kind, body, b"")
    raw = b"".join((d.join(body) if kind != "pass" else body) + term for kind, body, term in lines)
    args = ["--from", form, "--to", to, "-d", "\\t" if delim == "\t" else delim]
    # options that do nothing are refused (issue 9): give each only where it acts
    angles_out = to in ("opk", "axis-angle", "all")
    if form in ("opk", "axis-angle") or angles_out:
        args += ["--units", units]
    if out_units and angles_out:
        args += ["--out-units", out_units]
    if scalar_last and "quat" in (form, to) or (scalar_last and to == "all"):
        args.append("--scalar-last")
    if keep:
        args.append("--keep")
    if header_flag:
        args.append(header_flag)
    if by_index:
        args += ["-c", ",".join(str(p + 1) for p in pos)]
    elif draw(st.booleans()):
        args += ["-c", ",".join(names)]
    parsed = np.array([[float(f) for f in (body[p] for p in pos)]
                       for kind, body, _ in lines if kind == "row"])
    return dict(raw=raw, lines=lines, args=args, form=form, to=to, keep=keep, pos=pos, d=d,
                units=units, out_units=out_units or units, scalar_last=scalar_last,
                parsed=parsed)


def expected_edit(fields, pos, keep, d):
    """(prefix, suffix) around the new numbers, from the file's own field bytes."""
    sel = set(pos)
    if keep:
        last = max(pos)
        before, after = fields[:last + 1], fields[last + 1:]
    else:
        first = min(pos)
        before = fields[:first]
        after = [f for j, f in enumerate(fields) if j > first and j not in sel]
    prefix = d.join(before) + d if before else b""
    suffix = d + d.join(after) if after else b""
    return prefix, suffix


@settings(max_examples=120, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(case=random_file())
def test_random_files_convert_exactly(case):
    result = invoke("convert", "-", *case["args"], input=case["raw"])
    assert result.exit_code == 0, (result.stderr, result.exception, case["args"])
    assert result.stderr == ""
    out = result.stdout_bytes
    got_lines = re.findall(rb"[^\n]*\n|[^\n]+$", out)
    assert len(got_lines) == len(case["lines"]), (case["args"], case["raw"], out)
    d, to, keep, pos = case["d"], case["to"], case["keep"], case["pos"]
    names = [n.encode() for n in new_names(to, case["scalar_last"])]
    values = []
    for got, (kind, body, term) in zip(got_lines, case["lines"]):
        if kind == "pass":
            assert got == body + term
            continue
        assert got.endswith(term) and (term == b"\r\n" or not got.endswith(b"\r" + term))
        content = got[:len(got) - len(term)]
        prefix, suffix = expected_edit(body, pos, keep, d)
        assert content.startswith(prefix) and content.endswith(suffix), (content, body)
        middle = content[len(prefix):len(content) - len(suffix)].split(d)
        if kind == "header":
            assert middle == names
            continue
        assert len(middle) == len(names) and all(NUMBER.fullmatch(x) for x in middle), middle
        values.append([float(x) for x in middle])
    rot = sci_rotation(case["form"], case["parsed"], units=case["units"],
                       scalar_last=case["scalar_last"])
    got = np.array(values)
    blocks = split_all(got) if to == "all" else {to: got}
    for form, v in blocks.items():
        check_form(form, v, rot, units=case["out_units"], scalar_last=case["scalar_last"],
                   atol=1e-11)


# ================================================================== 3. per-row problems
def test_gimbal_lock_rows_warn_with_line_numbers(tmp_path):
    rows = [["A", "10", "20", "30"], ["B", "10", "90", "30"], ["C", "1", "89.5", "2"],
            ["D", "-5", "-90", "7"]]
    src = write_csv(tmp_path / "g.csv", ["id", "omega", "phi", "kappa"], rows)
    result = invoke("convert", src, "--from", "opk", "--to", "opk")
    assert result.exit_code == 0
    warnings = result.stderr.splitlines()
    assert len(warnings) == 2
    for w, line in zip(warnings, (3, 5)):
        assert f"{src}:{line}:" in w and "warning" in w and "gimbal lock" in w
    assert "warning" not in result.stdout and "gimbal" not in result.stdout
    _, out = data_rows(result.stdout)
    got = numbers_of(out, 1, 3)
    m = SciRot.from_euler("XYZ", [[10, 90, 30], [-5, -90, 7]], degrees=True).as_matrix()
    # locked: Ω = 0, Φ = ±90° exactly, Κ = atan2(r21, r22)
    assert got[1, :2].tolist() == [0.0, 90.0] and got[3, :2].tolist() == [0.0, -90.0]
    np.testing.assert_allclose(got[[1, 3], 2], np.degrees(np.arctan2(m[:, 1, 0], m[:, 1, 1])),
                               rtol=0, atol=1e-9)
    check_form("opk", got, SciRot.from_euler("XYZ", [[10, 20, 30], [10, 90, 30], [1, 89.5, 2],
                                                    [-5, -90, 7]], degrees=True))
    np.testing.assert_allclose(got[[0, 2]], [[10, 20, 30], [1, 89.5, 2]], rtol=0, atol=1e-10)
    # the lock only matters when angles are written
    result = invoke("convert", src, "--from", "opk", "--to", "quat")
    assert result.exit_code == 0 and result.stderr == ""


def test_many_gimbal_lock_rows_end_in_a_summary(tmp_path, capsys):
    rows = [[f"P{i}", str(i % 7), "90" if i % 2 else "-90", str(i)] for i in range(40)]
    src = write_csv(tmp_path / "many.csv", ["id", "omega", "phi", "kappa"], rows)
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "all")
    assert code == 0
    lines = err.splitlines()
    assert 2 <= len(lines) <= 12   # the first ones one by one, then one summary line
    numbered = [int(m.group(1)) for m in (re.search(rf"{re.escape(str(src))}:(\d+):", w)
                                          for w in lines) if m]
    assert numbered == sorted(numbered) and numbered[0] == 2 and numbered == list(
        range(2, 2 + len(numbered)))
    assert "40" in lines[-1] and "gimbal lock" in lines[-1]
    assert "warning" not in out


def test_gimbal_lock_line_numbers_across_chunks(tmp_path, capsys):
    """Line numbers stay right in a file of several engine chunks (> 1 MiB)."""
    n = 40000
    rng = np.random.default_rng(1)
    opk = np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-180, 180, n)])
    locked = [123, 21000, 39990]
    opk[locked, 1] = 90.0
    body = "".join(f"IMG_{i:06d}.JPG,{o!r},{p!r},{k!r},2026-05-01T10:00:{i % 60:02d}Z\n"
                   for i, (o, p, k) in enumerate(opk.tolist()))
    src = tmp_path / "big.csv"
    src.write_text("image,omega,phi,kappa,time\n" + body)
    assert src.stat().st_size > 2 << 20
    out = tmp_path / "big_q.csv"
    code, stdout, err = run(capsys, "convert", src, "--from", "opk", "--to", "opk", "-o", out)
    assert code == 0
    assert [int(re.search(r"^rotcli: warning: .*?:(\d+): ", w).group(1)) for w in err.splitlines()] == [
        i + 2 for i in locked]
    text_out = out.read_text()
    head, rows = data_rows(text_out)
    assert head == ["image", "omega", "phi", "kappa", "time"] and len(rows) == n
    assert [r[0] for r in rows[::997]] == [f"IMG_{i:06d}.JPG" for i in range(0, n, 997)]
    check_form("opk", numbers_of(rows, 1, 3), SciRot.from_euler("XYZ", opk, degrees=True),
               atol=1e-11, sample=997)
    # a bad quaternion deep in the file names its line
    q = canonical(SciRot.from_euler("XYZ", opk, degrees=True).as_quat(scalar_first=True))
    q[31234] = 0.0
    src = tmp_path / "bigq.csv"
    src.write_text("id,q0,q1,q2,q3\n" + "".join(f"P{i},{a!r},{b!r},{c!r},{d!r}\n" for i, (
        a, b, c, d) in enumerate(q.tolist())))
    code, stdout, err = run(capsys, "convert", src, "--from", "quat", "--to", "matrix", "-o", out)
    assert code == 1
    assert "zero quaternion" in one_error(err, src, 31236)
    assert out.read_text() == text_out   # the earlier output is untouched


QUAT_HEADER = ["id", "q0", "q1", "q2", "q3"]


@pytest.mark.parametrize("bad, words", [
    (["0", "0", "0", "0"], ["zero quaternion"]),
    (["2", "0", "0", "0"], ["not unit", "--normalize"]),
    (["0.9999", "0", "0", "0"], ["not unit", "--normalize"]),
    (["nan", "0", "0", "0"], ["non-finite"]),
])
def test_bad_quaternion_fails_with_file_and_line(tmp_path, capsys, bad, words):
    rows = [["A", "1", "0", "0", "0"], ["B"] + bad, ["C", "1", "0", "0", "0"]]
    src = write_csv(tmp_path / "q.csv", QUAT_HEADER, rows)
    code, out, err = run(capsys, "convert", src, "--from", "quat", "--to", "opk")
    assert code == 1 and out == ""
    msg = one_error(err, src, 3)
    assert all(w in msg for w in words), msg


def test_quaternion_within_tolerance_is_renormalised(tmp_path):
    q = canonical(random_rotations(3, seed=21).as_quat(scalar_first=True)) * (1 + 9e-7)
    src = form_file(tmp_path, "quat", q)
    result = invoke("convert", src, "--from", "quat", "--to", "quat")
    assert result.exit_code == 0
    check_form("quat", numbers_of(data_rows(result.stdout)[1], 1, 4),
               SciRot.from_quat(q, scalar_first=True), atol=1e-15)


def test_normalize_repairs_non_unit_quaternions(tmp_path, capsys):
    q = np.array([[2.0, 0, 0, 2.0], [0.1, 0.2, -0.3, 0.4], [-3.0, 1, 1, 1]])
    src = form_file(tmp_path, "quat", q)
    result = invoke("convert", src, "--from", "quat", "--to", "quat", "--normalize")
    assert result.exit_code == 0, result.stderr
    got = numbers_of(data_rows(result.stdout)[1], 1, 4)
    check_form("quat", got, SciRot.from_quat(q, scalar_first=True))   # scipy normalises
    np.testing.assert_allclose(got[0], [math.sqrt(0.5), 0, 0, math.sqrt(0.5)], rtol=0, atol=1e-15)
    # the zero quaternion stays an error
    src = write_csv(tmp_path / "z.csv", QUAT_HEADER, [["A", "2", "0", "0", "0"],
                                                      ["B", "0", "0", "0", "0"]])
    code, out, err = run(capsys, "convert", src, "--from", "quat", "--to", "opk", "--normalize")
    assert code == 1 and "zero quaternion" in one_error(err, src, 3)


def perturbed(m, eps, seed):
    return m + np.random.default_rng(seed).uniform(-eps, eps, m.shape)


@pytest.mark.parametrize("kind", ["not orthonormal", "reflection", "singular", "nan"])
def test_bad_matrix_fails_with_file_and_line(tmp_path, capsys, kind):
    good = random_rotations(3, seed=22).as_matrix()
    bad = {"not orthonormal": perturbed(good[1], 1e-4, 1),
           "reflection": good[1] @ np.diag([1.0, 1.0, -1.0]),
           "singular": np.zeros((3, 3)),
           "nan": np.where(np.eye(3) > 0, np.nan, good[1])}[kind]
    rows = [[f"P{i}"] + [text(v) for v in m.ravel()] for i, m in enumerate([good[0], bad, good[2]])]
    src = write_csv(tmp_path / "m.csv", ["id"] + MATRIX_NAMES, rows)
    code, out, err = run(capsys, "convert", src, "--from", "matrix", "--to", "quat")
    assert code == 1 and out == ""
    msg = one_error(err, src, 3)
    if kind == "nan":
        assert "non-finite" in msg
    else:
        assert "--orthonormalize" in msg
    if kind == "reflection":
        assert "det" in msg


def test_orthonormalize_gives_the_nearest_rotation(tmp_path, capsys):
    good = random_rotations(6, seed=23).as_matrix()
    noisy = np.array([perturbed(m, 1e-3, i) for i, m in enumerate(good)])
    src = form_file(tmp_path, "matrix", noisy.reshape(-1, 9))
    result = invoke("convert", src, "--from", "matrix", "--to", "matrix", "--orthonormalize")
    assert result.exit_code == 0, result.stderr
    got = numbers_of(data_rows(result.stdout)[1], 1, 9).reshape(-1, 3, 3)
    want = np.array([scipy.linalg.polar(m)[0] for m in noisy])   # orthogonal polar factor
    assert np.all(np.linalg.det(want) > 0)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-13)
    # a reflection becomes a proper rotation, never a reflection
    src = form_file(tmp_path, "matrix", (good[0] @ np.diag([1.0, 1.0, -1.0])).reshape(1, 9),
                    name="refl.csv")
    result = invoke("convert", src, "--from", "matrix", "--to", "matrix", "--orthonormalize")
    got = numbers_of(data_rows(result.stdout)[1], 1, 9).reshape(3, 3)
    np.testing.assert_allclose(np.linalg.det(got), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.T @ got, np.eye(3), rtol=0, atol=1e-12)
    # a singular matrix has no nearest rotation
    src = form_file(tmp_path, "matrix", np.zeros((1, 9)), name="zero.csv")
    code, out, err = run(capsys, "convert", src, "--from", "matrix", "--to", "quat",
                         "--orthonormalize")
    assert code == 1 and "singular" in one_error(err, src, 2)


@pytest.mark.parametrize("axis, angle, words", [
    (["0", "0", "0"], "10", ["axis", "zero"]),
    (["1", "0", "0"], "nan", ["finite"]),
    (["inf", "0", "0"], "10", ["finite"]),
])
def test_bad_axis_angle_fails_with_file_and_line(tmp_path, capsys, axis, angle, words):
    rows = [["A", "0", "0", "1", "5"], ["B"] + axis + [angle]]
    src = write_csv(tmp_path / "a.csv", ["id", "ax", "ay", "az", "angle"], rows)
    code, out, err = run(capsys, "convert", src, "--from", "axis-angle", "--to", "quat")
    assert code == 1 and out == ""
    msg = one_error(err, src, 3)
    assert all(w in msg for w in words), msg


def test_zero_axis_with_zero_angle_is_the_identity(tmp_path):
    src = write_csv(tmp_path / "a.csv", ["ax", "ay", "az", "angle"], [["0", "0", "0", "0"],
                                                                      ["0", "0", "-2", "90"]])
    result = invoke("convert", src, "--from", "axis-angle", "--to", "all")
    blocks = split_all(numbers_of(data_rows(result.stdout)[1], 0, 20))
    assert blocks["quat"][0].tolist() == [1.0, 0.0, 0.0, 0.0]
    assert blocks["axis-angle"][0].tolist() == [0.0, 0.0, 1.0, 0.0]
    check_form("matrix", blocks["matrix"], SciRot.from_rotvec([[0, 0, 0], [0, 0, -math.pi / 2]]))
    check_form("axis-angle", blocks["axis-angle"],
               SciRot.from_rotvec([[0, 0, 0], [0, 0, -math.pi / 2]]))


def test_skip_invalid_drops_and_reports_each_row(tmp_path, capsys):
    good = canonical(random_rotations(4, seed=24).as_quat(scalar_first=True))
    rows = [["A"] + [text(v) for v in good[0]],
            ["B", "0", "0", "0", "0"],
            ["C"] + [text(v) for v in good[1]],
            ["D", "3", "0", "0", "0"],
            ["E", "abc", "0", "0", "0"],
            ["F"] + [text(v) for v in good[2]],
            ["G", "1", "0", "0"],
            ["H"] + [text(v) for v in good[3]]]
    src = write_csv(tmp_path / "s.csv", QUAT_HEADER, rows)
    code, out, err = run(capsys, "convert", src, "--from", "quat", "--to", "quat",
                         "--skip-invalid")
    assert code == 0
    head, kept = data_rows(out)
    assert head == QUAT_HEADER and [r[0] for r in kept] == ["A", "C", "F", "H"]
    check_form("quat", numbers_of(kept, 1, 4), SciRot.from_quat(good, scalar_first=True))
    lines = err.splitlines()
    assert [re.search(rf"skipped: {re.escape(str(src))}:(\d+): ", w).group(1)
            for w in lines[:-1]] == ["3", "5", "6", "8"]
    assert "zero quaternion" in lines[0] and "--normalize" in lines[1]
    assert "'abc'" in lines[2] and "q0" in lines[2]
    assert "skipped 4 invalid rows" in lines[-1]


def test_skip_invalid_matrices_and_non_finite_opk(tmp_path, capsys):
    good = random_rotations(2, seed=25)
    m = good.as_matrix().reshape(-1, 9)
    rows = [["A"] + [text(v) for v in m[0]], ["B"] + ["1"] * 9, ["C"] + [text(v) for v in m[1]]]
    src = write_csv(tmp_path / "m.csv", ["id"] + MATRIX_NAMES, rows)
    code, out, err = run(capsys, "convert", src, "--from", "matrix", "--to", "opk",
                         "--skip-invalid")
    assert code == 0 and [r[0] for r in data_rows(out)[1]] == ["A", "C"]
    check_form("opk", numbers_of(data_rows(out)[1], 1, 3), good)
    assert f"skipped: {src}:3: " in err and "--orthonormalize" in err
    src = write_csv(tmp_path / "o.csv", ["id", "omega", "phi", "kappa"],
                    [["A", "1", "2", "3"], ["B", "inf", "0", "0"], ["C", "4", "5", "6"]])
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat")
    assert code == 1 and "finite" in one_error(err, src, 3)
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat", "--skip-invalid")
    assert code == 0 and [r[0] for r in data_rows(out)[1]] == ["A", "C"]
    assert f"skipped: {src}:3: " in err and "warning" not in err


def test_unparseable_number_and_missing_columns(tmp_path, capsys):
    src = write_csv(tmp_path / "u.csv", ["id", "omega", "phi", "kappa"],
                    [["A", "1", "2", "3"], ["B", "1", "x2", "3"]])
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat")
    assert code == 1 and out == ""
    msg = one_error(err, src, 3)
    assert "'phi'" in msg and "'x2'" in msg
    # short line
    src = write_csv(tmp_path / "s.csv", ["id", "omega", "phi", "kappa"],
                    [["A", "1", "2", "3"], ["B", "1"]])
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat")
    assert code == 1 and "missing" in one_error(err, src, 3)
    # a header without the default names of the form: never a guess (here X Y Z are numbers too)
    src = write_csv(tmp_path / "h.csv", ["id", "x", "y", "z", "yaw", "pitch", "roll"],
                    [["A", "100", "200", "300", "1", "2", "3"]])
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat")
    assert code == 1 and out == "" and err.startswith("rotcli: error: ") and err.count("\n") == 1
    assert "omega,phi,kappa" in err and "-c" in err
    # nor in a file without a header
    src = write_csv(tmp_path / "nh.csv", None, [["A", "1", "2", "3"]])
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat")
    assert code == 1 and out == "" and err.count("\n") == 1 and "-c" in err
    # Metashape's comment header names Omega, Phi, Kappa (issue 10 item 5): no -c needed
    code, out, err = run(capsys, "convert", EXAMPLES / "metashape_opk.txt", "--from", "opk",
                         "--to", "quat")
    assert code == 0 and out.splitlines()[1].startswith("# PhotoID, X, Y, Z, q0, q1, q2, q3, r11")
    # a named column that is not there
    src = write_csv(tmp_path / "n.csv", ["id", "omega", "phi", "kappa"], [["A", "1", "2", "3"]])
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat", "-c", "o,p,k")
    assert code == 1 and err.startswith("rotcli: error: ") and err.count("\n") == 1
    # the wrong number of columns for the form
    code, out, err = run(capsys, "convert", src, "--from", "quat", "--to", "opk", "-c", "2,3,4")
    assert code == 1 and err.startswith("rotcli: error: ") and "Traceback" not in err
    # an unreadable file
    code, out, err = run(capsys, "convert", tmp_path / "nope.csv", "--from", "opk", "--to", "quat")
    assert code == 1 and err.startswith("rotcli: error: ") and "nope.csv" in err


def test_error_with_output_file_leaves_no_partial_file(tmp_path, capsys):
    rows = [["A", "1", "0", "0", "0"], ["B", "0", "0", "0", "0"]]
    src = write_csv(tmp_path / "q.csv", QUAT_HEADER, rows)
    out = tmp_path / "out.csv"
    code, _, err = run(capsys, "convert", src, "--from", "quat", "--to", "opk", "-o", out)
    assert code == 1 and not out.exists()
    assert list(tmp_path.iterdir()) == [src]
    out.write_bytes(b"previous\n")
    code, _, err = run(capsys, "convert", src, "--from", "quat", "--to", "opk", "-o", out)
    assert code == 1 and out.read_bytes() == b"previous\n"
    # writing over the input is refused, and the input survives
    before = src.read_bytes()
    code, _, err = run(capsys, "convert", src, "--from", "quat", "--to", "opk", "-o", src,
                       "--skip-invalid")
    assert code == 1 and src.read_bytes() == before and err.startswith("rotcli: error: ")


@pytest.mark.parametrize("args", [
    ["--from", "opk"],                                     # no --to
    ["--from", "opk", "--to", "quat", "--opk", "1", "2", "3"],
    ["--from", "opk", "--to", "quat", "--format", "csv"],
    ["--from", "opk", "--to", "sideways"],
    ["--from", "euler", "--to", "quat"],
    ["--to", "quat"],                                      # a FILE without --from
    ["--from", "opk", "--to", "quat", "--crs", "EPSG:32633"],
    ["--from", "opk", "--to", "quat", "-c", "0,1,2"],
    ["--from", "opk", "--to", "quat", "--precision", "-1"],
])
def test_bad_usage_exits_2(tmp_path, capsys, args):
    src = write_csv(tmp_path / "o.csv", ["omega", "phi", "kappa"], [["1", "2", "3"]])
    code, out, err = run(capsys, "convert", src, *args)
    assert code == 2 and out == "" and "Traceback" not in err
    assert CliRunner().invoke(cli, ["convert", str(src), *args]).exit_code == 2


# ================================================================== 4. the examples
def test_example_poses_csv():
    src = EXAMPLES / "poses.csv"
    raw = src.read_bytes()
    result = invoke("convert", src, "--from", "opk", "--to", "quat")
    assert result.exit_code == 0 and result.stderr == ""
    out_lines = result.stdout_bytes.split(b"\n")
    in_lines = raw.split(b"\n")
    assert len(out_lines) == len(in_lines)
    assert out_lines[0] == in_lines[0].replace(b"omega,phi,kappa", b"q0,q1,q2,q3")
    opk, q = [], []
    for a, b in zip(in_lines[1:], out_lines[1:]):
        if not a:
            assert a == b
            continue
        fa, fb = a.split(b","), b.split(b",")
        assert fb[0] == fa[0] and fb[5:] == fa[4:]   # image and time byte for byte
        opk.append([float(x) for x in fa[1:4]])
        q.append([float(x) for x in fb[1:5]])
    assert len(q) == 6
    check_form("quat", q, SciRot.from_euler("XYZ", opk, degrees=True))


def test_example_metashape_opk_txt(tmp_path):
    src = EXAMPLES / "metashape_opk.txt"
    raw = src.read_bytes()
    in_lines = raw.split(b"\n")
    assert in_lines[0].startswith(b"#") and b"\t" in in_lines[2]
    result = invoke("convert", src, "--from", "opk", "--to", "quat", "-c", "5,6,7")
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""
    out_lines = result.stdout_bytes.split(b"\n")
    assert len(out_lines) == len(in_lines)
    cams = 0
    # the comment header is rewritten with the new names (issue 10 item 5)
    assert out_lines[1] == in_lines[1].replace(b"Omega, Phi, Kappa", b"q0, q1, q2, q3")
    for a, b in zip(in_lines, out_lines):
        if not a or a.startswith(b"#"):
            assert a == b or a == in_lines[1]
            continue
        cams += 1
        fa, fb = a.split(b"\t"), b.split(b"\t")
        assert len(fb) == len(fa) + 1
        assert fb[:4] == fa[:4] and fb[8:] == fa[7:]   # PhotoID, X, Y, Z and r11..r33 untouched
        opk = [float(x) for x in fa[4:7]]
        q = np.array([float(x) for x in fb[4:8]])
        check_form("quat", q, SciRot.from_euler("XYZ", [opk], degrees=True))
        # the file's own matrix (6 decimals) is M(q) of the converted quaternion
        r = np.array([float(x) for x in fa[7:16]]).reshape(3, 3)
        np.testing.assert_allclose(quaternions.quat2mat(q), r, rtol=0, atol=1e-5)
    assert cams == 8
    # --keep: the angles stay, the quaternion follows them
    result = invoke("convert", src, "--from", "opk", "--to", "quat", "-c", "5,6,7", "--keep")
    for a, b in zip(in_lines, result.stdout_bytes.split(b"\n")):
        if a and not a.startswith(b"#"):
            fa, fb = a.split(b"\t"), b.split(b"\t")
            assert fb[:7] == fa[:7] and fb[11:] == fa[7:] and len(fb) == len(fa) + 4
    # the matrix columns of the same file give the same rotations (to the file's 6 decimals)
    cols = ",".join(str(i) for i in range(8, 17))
    result = invoke("convert", src, "--from", "matrix", "--to", "opk", "-c", cols,
                    "--orthonormalize")
    assert result.exit_code == 0, result.stderr
    for a, b in zip(in_lines, result.stdout_bytes.split(b"\n")):
        if a and not a.startswith(b"#"):
            fa, fb = a.split(b"\t"), b.split(b"\t")
            assert fb[:7] == fa[:7] and len(fb) == len(fa) - 6
            np.testing.assert_allclose([float(x) for x in fb[7:10]],
                                       [float(x) for x in fa[4:7]], rtol=0, atol=2e-3)


def test_huge_finite_values_never_give_nan_or_numpy_warnings(tmp_path, capsys):
    # 1e308° is finite but not in radians: an error naming the line, never 'nan' written
    src = write_csv(tmp_path / "o.csv", ["id", "omega", "phi", "kappa"],
                    [["A", "1", "2", "3"], ["B", "1e308", "0", "0"]])
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat")
    assert code == 1 and out == "" and "too large" in one_error(err, src, 3)
    code, out, err = run(capsys, "convert", src, "--from", "opk", "--to", "quat", "--skip-invalid")
    assert code == 0 and "nan" not in out and "warning" not in err
    # a huge axis is still a direction; a huge quaternion is reported with its norm
    src = write_csv(tmp_path / "a.csv", ["ax", "ay", "az", "angle"], [["1e300", "1e300", "0", "10"]])
    code, out, err = run(capsys, "convert", src, "--from", "axis-angle", "--to", "quat")
    assert code == 0 and err == ""
    check_form("quat", numbers_of(data_rows(out)[1], 0, 4),
               SciRot.from_rotvec([[1, 1, 0]] / np.sqrt(2) * math.radians(10)))
    src = write_csv(tmp_path / "q.csv", QUAT_HEADER, [["A", "1e200", "0", "0", "1e200"]])
    code, out, err = run(capsys, "convert", src, "--from", "quat", "--to", "quat")
    assert code == 1 and "1.41421356e+200" in one_error(err, src, 2)
    code, out, err = run(capsys, "convert", src, "--from", "quat", "--to", "quat", "--normalize")
    # renormalised, and said so (as for a single --quat), but no numpy warning
    assert code == 0 and err == f"rotcli: warning: {src}:2: quaternion renormalised to unit length\n"
    np.testing.assert_allclose(numbers_of(data_rows(out)[1], 1, 4),
                               [[math.sqrt(0.5), 0, 0, math.sqrt(0.5)]], rtol=0, atol=1e-15)


def test_renormalised_quaternions_warn_beside_gimbal_lock(tmp_path, capsys):
    # Two kinds of warning in one file: each row reported with its own reason.
    c = math.sqrt(0.5)
    rows = [["A", "1", "0", "0", "0"],
            ["B", repr(c * (1 + 5e-7)), "0", "0", repr(c * (1 + 5e-7))],   # within 1e-6: renormalised
            ["C", repr(c), "0", repr(c), "0"]]                                # phi = 90: gimbal lock
    src = write_csv(tmp_path / "w.csv", QUAT_HEADER, rows)
    code, out, err = run(capsys, "convert", src, "--from", "quat", "--to", "opk")
    assert code == 0
    lines = err.splitlines()
    assert lines[0] == f"rotcli: warning: {src}:3: quaternion renormalised to unit length"
    assert lines[1].startswith(f"rotcli: warning: {src}:4: gimbal lock")
    assert len(lines) == 2
