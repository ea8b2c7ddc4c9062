"""Exact number text <-> float64 conversion, vectorised with numpy.

Conventions
-----------
- Accepted number text (the *grammar*): optional sign, then digits with at
  most one decimal separator (``1``, ``1.5``, ``.5``, ``1.``), optional
  exponent (``1e5``, ``2.5E-3``), or ``inf``/``infinity``/``nan`` (any case).
  ASCII only; no surrounding spaces (callers strip them); no ``_``.
  With ``decimal_comma`` the separator is ``,`` and a ``.`` is an error
  (it could be a thousands separator).
- Parsing is exact: the result is always what Python's ``float()`` returns.
  The vectorised path computes ``mantissa / 10**decimals`` for at most 15
  significant digits; both operands are exact doubles, so the one IEEE division
  is correctly rounded (Clinger's fast path) and equals ``float()``.  Anything
  else (exponents, more digits, ``+``, inf/nan) goes through ``float()``.
- Writing, lossless (``precision=None``): Python ``repr(float)``, the shortest
  text that reads back to the same float (``nan``, ``inf``, ``-inf``,
  ``1e+16`` and ``1e-05`` exactly as Python writes them).
- Writing, ``precision=N``: exactly ``'%.Nf' % v`` -- the exact binary value
  correctly rounded to N decimals, exact ties to even, ``nan``/``inf``/``-inf``
  as is.
- Never a negative zero (:mod:`rotcli.numformat`): ``-0.0`` is written
  ``0.0``, ``-0.0001`` at 3 decimals ``0.000``.  Vectorised by
  rounding ``v * 10**N`` to an integer wherever that cannot differ from
  ``'%.Nf'`` (not near a tie, below 2**52); the rest uses ``'%.*f'``.
- With ``decimal_comma`` the written separator is ``,``.

Glossary
--------
span
    ``(start, end)`` byte offsets of one field's text inside a buffer.
right-aligned rows
    Many texts as one ``(n, width)`` ``uint8`` matrix, text ``i`` ending row
    ``i``, plus an ``int64`` array of their lengths (what the engine splices in).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Sequence

import numpy as np

from rotcli.numformat import format_float

__all__ = ["parse_number", "parse_numbers", "format_numbers", "format_matrix", "format_python",
           "parse_spans", "unaligned_words", "is_number", "OutOfRange", "PAD"]

_DIGITS_MAX = 15  # 10**15 < 2**53: every such mantissa is an exact double
_P10 = 10.0 ** np.arange(23)  # 10**0 .. 10**22 are exact doubles
_NUM_RE = {
    False: re.compile(rb"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf|infinity|nan)",
                      re.IGNORECASE),
    True: re.compile(rb"[+-]?(?:(?:[0-9]+,?[0-9]*|,[0-9]+)(?:[eE][+-]?[0-9]+)?|inf|infinity|nan)",
                     re.IGNORECASE),
}


@functools.cache
def _many_re(decimal_comma: bool) -> re.Pattern:
    """Many numbers, one per line; compiled on first use (only parse_numbers' slow path
    needs it, and compiling it cost every start-up ~1 ms)."""
    one = _NUM_RE[decimal_comma]
    return re.compile(b"(?:" + one.pattern + b"\n)*" + one.pattern, re.IGNORECASE)


def parse_number(text: bytes | str, decimal_comma: bool = False) -> float:
    """Parse one number of the grammar above; ``ValueError`` if it is not one.

    Examples
    --------
    >>> parse_number("12.5"), parse_number(b"-1e3"), parse_number("3,25", decimal_comma=True)
    (12.5, -1000.0, 3.25)

    A text that overflows to infinity (``1e400``) raises :class:`OutOfRange`;
    ``inf`` written as such is accepted.
    """
    raw = text.encode("utf-8", "surrogateescape") if isinstance(text, str) else bytes(text)
    if _NUM_RE[decimal_comma].fullmatch(raw) is None:
        raise ValueError(raw)
    if decimal_comma:
        raw = raw.replace(b",", b".")
    value = float(raw)
    if value in (_INF, -_INF) and b"inf" not in raw.lower():
        # 1e400 would silently become inf: a wrong number, so an error instead.
        raise OutOfRange(raw)
    return value


class OutOfRange(ValueError):
    """Number text beyond the range of a 64-bit float (e.g. ``1e400``)."""


_INF = float("inf")


def is_number(text: bytes | str, decimal_comma: bool = False) -> bool:
    """True if ``text`` (spaces and tabs around it allowed) is a number.

    Examples
    --------
    >>> is_number(" 4.5 "), is_number("x")
    (True, False)
    """
    raw = text.encode("utf-8", "surrogateescape") if isinstance(text, str) else bytes(text)
    return _NUM_RE[decimal_comma].fullmatch(raw.strip(b" \t")) is not None


_U = np.uint64
_ASCII0 = _U(0x3030303030303030)
_HI_NIBBLES = _U(0xF0F0F0F0F0F0F0F0)
_SIX = _U(0x0606060606060606)
# _LOW[k]: the k low bytes (the first k characters of a little-endian word) set
_LOW = np.array([(1 << (8 * k)) - 1 for k in range(8)] + [2**64 - 1], dtype=np.uint64)
PAD = 16  # '0' bytes before and after the text in the buffers given to parse_spans


def _word_digits(words: np.ndarray, e: np.ndarray, keep: np.ndarray):
    """Value of the ``keep`` (0..8) digits that end just before ``e``, and a validity mask.

    SWAR: eight ASCII digits in one little-endian uint64 become their integer in
    three multiply-shift steps (the classic parse-eight-digits trick).
    """
    w = words[e + (PAD - 8)]
    rm = _LOW[8 - keep]
    w = (w & ~rm) | (_ASCII0 & rm)   # bytes before the digits read as '0'
    ok = ((w & _HI_NIBBLES) == _ASCII0) & (((w + _SIX) & _HI_NIBBLES) == _ASCII0)
    v = w & _U(0x0F0F0F0F0F0F0F0F)
    v = (v * _U(2561)) >> _U(8)
    v = ((v & _U(0x00FF00FF00FF00FF)) * _U(6553601)) >> _U(16)
    v = ((v & _U(0x0000FFFF0000FFFF)) * _U(42949672960001)) >> _U(32)
    return v, ok


def parse_spans(padded: np.ndarray, starts: np.ndarray, ends: np.ndarray, seps: np.ndarray,
                words: np.ndarray | None = None,
                sep_byte: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised parse of the fields ``text[starts[i]:ends[i]]``.

    ``padded`` is the text with :data:`PAD` ``b"0"`` bytes before and after it
    (offsets are into the text); ``seps`` are the sorted offsets of the decimal
    separator (``sep_byte``, if given, enables the fixed-decimals guess).  Returns ``(values, ok)``; where ``ok`` is False the value is
    undefined and the caller must use :func:`parse_number` on that field (it
    may still be a valid number, e.g. ``1e5``).
    """
    n = len(starts)
    if n == 0:
        return np.empty(0), np.ones(0, bool)
    if words is None:
        words = unaligned_words(padded)
    neg = padded[starts + PAD] == 45  # '-'
    ds = starts + neg
    if sep_byte is not None:
        # guess: every field has as many decimals as the first one (fixed-decimal
        # files); the digit checks below catch any other separator, so a wrong
        # guess only costs the search below
        first = padded[starts[0] + PAD:ends[0] + PAD].tobytes()
        k = first.rfind(bytes([sep_byte]))
        if k >= 0:
            nf0 = len(first) - k - 1
            dp = ends - (nf0 + 1)
            if (padded[dp + PAD] == sep_byte).all():
                values, ok = _parse_at(words, neg, ds, ends, dp, np.full(n, nf0),
                                       np.ones(n, bool))
                if ok.all():
                    return values, ok
    i0 = np.searchsorted(seps, ds)
    ndot = np.searchsorted(seps, ends) - i0
    has = ndot == 1
    dp = np.where(has, seps[np.minimum(i0, len(seps) - 1)], ends) if len(seps) else ends
    values, ok = _parse_at(words, neg, ds, ends, dp, np.where(has, ends - dp - 1, 0), ndot <= 1)
    return values, ok


def _parse_at(words, neg, ds, ends, dp, nfrac, ok):
    """Parse given the separator position ``dp`` (``ends`` if none) of every field."""
    nint = dp - ds
    ok = ok & (nint >= 0) & (nint + nfrac >= 1) & (nint + nfrac <= _DIGITS_MAX) & (nfrac <= 8)
    nint = np.clip(nint, 0, 16)
    nfrac = np.clip(nfrac, 0, 8)
    lo, ok1 = _word_digits(words, dp, np.minimum(nint, 8))
    ok &= ok1
    ip = lo
    if int(nint.max()) > 8:
        hi, ok2 = _word_digits(words, dp - 8, np.maximum(nint - 8, 0))
        ok &= ok2
        ip = hi * _U(100000000) + lo
    fp, ok3 = _word_digits(words, ends, np.minimum(nfrac, 8))
    ok &= ok3
    mant = ip * _P10U[nfrac] + fp   # < 10**15: exact
    values = mant.astype(np.float64) / _P10[nfrac]
    np.negative(values, out=values, where=neg)
    return values, ok


_P10U = np.array([10**k for k in range(9)], dtype=np.uint64)


def unaligned_words(padded: np.ndarray) -> np.ndarray:
    """A uint64 view of ``padded`` starting at every byte (little-endian, stride 1)."""
    return np.ndarray((len(padded) - 7,), dtype="<u8", buffer=padded, strides=(1,))


def parse_numbers(texts: Sequence[str | bytes], decimal_comma: bool = False) -> np.ndarray:
    """Parse many numbers (same grammar and result as :func:`parse_number`).

    Raises ``ValueError`` whose ``args[0]`` is the index of the first bad text.

    Examples
    --------
    >>> parse_numbers(["1.5", "-2", "1e3"]).tolist()
    [1.5, -2.0, 1000.0]
    """
    raws = [t.encode("utf-8", "surrogateescape") if isinstance(t, str) else bytes(t) for t in texts]
    lens = np.fromiter(map(len, raws), np.int64, len(raws))
    ends = np.cumsum(lens)
    starts = ends - lens
    data = b"".join(raws)
    buf = np.frombuffer(b"0" * PAD + data + b"0" * PAD, np.uint8)
    seps = np.flatnonzero(buf[PAD:PAD + len(data)] == (44 if decimal_comma else 46))
    values, ok = parse_spans(buf, starts, ends, seps)
    rest = np.flatnonzero(~ok)
    if len(rest) > 64:
        # many texts off the fast path (e.g. 17 significant digits, as repr writes):
        # one grammar check over all of them, then numpy's correctly rounded conversion
        chosen = [raws[i] for i in rest.tolist()]
        joined = b"\n".join(chosen)
        if _many_re(decimal_comma).fullmatch(joined) is not None:
            if decimal_comma:
                chosen = [r.replace(b",", b".") for r in chosen]
            got = np.array(chosen).astype(np.float64)
            over = [i for i in np.flatnonzero(np.isinf(got)).tolist()
                    if b"inf" not in chosen[i].lower()]   # 1e400: out of range, an error
            if not over:
                values[rest] = got
                return values
    for i in rest.tolist():
        try:
            values[i] = parse_number(raws[i], decimal_comma)
        except ValueError:
            raise ValueError(i) from None
    return values


def format_python(values: list[float], precision: int | None) -> list[str]:
    """Python's own texts of ``values`` (``repr`` / ``'%.Nf'``), without negative zeros.

    Examples
    --------
    >>> format_python([-0.0, 2.5, -0.0004], 3)
    ['0.000', '2.500', '0.000']
    """
    return [format_float(v, precision) for v in values]


@functools.cache
def _quads() -> np.ndarray:
    """'0000'..'9999' as uint32 words (four ASCII digits each, little-endian); built on
    first use (~4 ms, which every start-up paid, formatting or not)."""
    return np.frombuffer("".join(f"{i:04d}" for i in range(10000)).encode(), "<u4")


def format_matrix(values: np.ndarray, precision: int | None = None,
                  decimal_comma: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Format a 1-D float array as right-aligned rows: ``(matrix (n, w) uint8, lengths)``.

    Text ``i`` is the last ``lengths[i]`` bytes of row ``i``; the texts are
    exactly those of :func:`format_numbers`.  The engine splices such rows
    into the lines without a per-byte gather.
    """
    values = np.ascontiguousarray(values, dtype=np.float64).ravel()
    if len(values) == 0:
        return np.zeros((0, 0), np.uint8), np.zeros(0, np.int64)
    if precision is None:
        m, lengths = _format_repr(values)
    else:
        m, lengths = _format_fixed(values, int(precision))
    if decimal_comma:
        m[m == 46] = 44
    return m, lengths


def _format_repr(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right-aligned ``repr`` texts: an ``(n, width)`` byte matrix and the lengths."""
    texts = list(map(repr, (values + 0.0).tolist()))   # -0.0 + 0.0 is 0.0
    lengths = np.fromiter(map(len, texts), np.int64, len(texts))
    width = int(lengths.max())
    m = np.zeros((len(texts), width), np.uint8)
    # The right-aligned cells, row by row, are exactly the joined texts.
    m[np.arange(width) >= (width - lengths)[:, None]] = np.frombuffer(
        "".join(texts).encode("ascii"), np.uint8)
    return m, lengths


def _format_fixed(values: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Right-aligned ``'%.{p}f'`` texts: an ``(n, width)`` byte matrix and the lengths."""
    n = len(values)
    with np.errstate(invalid="ignore", over="ignore"):
        s = values * (10.0 ** p) if p <= 22 else np.full(n, np.inf)
        a = np.abs(s)
        frac = a - np.floor(a)
        # rint(s) equals '%.Nf' unless the exact v*10**N may sit on the other side
        # of a .5 boundary: the product's error is below one ulp (<= a * 2**-52)
        fast = (a < 2.0**52) & (np.abs(frac - 0.5) > a * 9e-16 + 1e-300)
    r = np.rint(a, where=fast, out=np.zeros(n)).astype(np.int64)
    neg = np.signbit(values) & ((r != 0) | ~fast)   # a value that rounds to 0 has no sign
    if p < 19:
        ip, fp = np.divmod(r, 10 ** p)
    else:
        ip, fp = np.zeros(n, np.int64), r
    # digits of the integer part (at least 1); comparisons beat a search for few digits
    nint = np.ones(n, np.int64)
    for k in range(1, int(np.searchsorted(_I10, ip.max(initial=0), side="right"))):
        nint += ip >= _I10[k]
    lengths = neg + nint + (p + 1 if p > 0 else 0)
    g_int = -(-int(nint.max()) // 4)
    g_frac = -(-p // 4)
    width = 1 + 4 * g_int + (1 + p if p > 0 else 0)   # sign slot, digits, '.', decimals
    slow = np.flatnonzero(~fast)
    slow_texts = format_python(values[slow].tolist(), p) if len(slow) else []
    if slow_texts:
        width = max(width, max(map(len, slow_texts)))
    m = np.zeros((n, width), np.uint8)
    quads = _quads()
    if p > 0:
        # decimals first: their leading word may overlap the '.' and integer digits,
        # which are written after
        q = fp
        for g in range(g_frac):
            q, rem = np.divmod(q, 10000)
            m[:, width - 4 * (g + 1):width - 4 * g].view("<u4")[:, 0] = quads[rem]
    int_end = width - (1 + p if p > 0 else 0)
    q = ip
    for g in range(g_int):
        q, rem = np.divmod(q, 10000)
        m[:, int_end - 4 * (g + 1):int_end - 4 * g].view("<u4")[:, 0] = quads[rem]
    if p > 0:
        m[:, int_end] = 46
    rows = np.flatnonzero(neg & fast)
    m[rows, width - lengths[rows]] = 45
    for i, t in zip(slow.tolist(), slow_texts):
        lengths[i] = len(t)
        m[i, width - len(t):] = np.frombuffer(t.encode("ascii"), np.uint8)
    return m, lengths.astype(np.int64)


_I10 = 10 ** np.arange(19, dtype=np.int64)


def format_numbers(values, precision: int | None = None, decimal_comma: bool = False) -> list[str]:
    """Format numbers as rotcli writes them (see the module conventions).

    Examples
    --------
    >>> format_numbers([0.1 + 0.2, -0.0, 2.675], precision=None)
    ['0.30000000000000004', '0.0', '2.675']
    >>> format_numbers([2.675, 0.0005, -0.0001], precision=3)
    ['2.675', '0.001', '0.000']
    >>> format_numbers([12.5], precision=2, decimal_comma=True)
    ['12,50']
    """
    m, lengths = format_matrix(values, precision, decimal_comma)
    w = m.shape[1]
    return [row[w - n:].tobytes().decode("ascii") for row, n in zip(m, lengths.tolist())]
