"""The edit plan: how the new values go into a data line, written once for every path.

Conventions
-----------
- A line's output is a sequence of *pieces*: bytes copied from the line
  (between two *cuts*), one new value text, or one separator.  The compiled,
  numpy and reference paths all resolve the same pieces (:meth:`EditPlan.pieces`),
  so they cannot disagree about where a value goes.
- A cut is an int: :data:`LINE_START`, :data:`LINE_END`, or ``4 * j + edge``
  for field ``j`` (0-based) with ``edge`` the index into the field tuple of
  :func:`rotcli.io.lines.split_line`: 0 raw start, 1 raw end, 2 value start,
  3 value end.  ``LINE_END`` is the end of the bytes the path keeps for the
  line (the reference path adds the terminator after it, the vectorised paths
  include it).
- Modes (:class:`rotcli.io.ColumnEdit`): ``inplace`` replaces each edited
  field's value text (quotes and spaces around it stay); ``replace`` removes the
  edited fields (the first with its field text, each later one with the
  delimiter before it) and inserts the new values, separated by the delimiter,
  where the leftmost was; ``keep`` inserts the new values, each after one
  delimiter, right after the rightmost edited field.
- The vectorised paths take a line only when its edited fields hold nothing but
  the number (raw span == value span), so they may resolve value edges with
  the raw spans.

Examples
--------
>>> from rotcli.io.lines import split_line
>>> plan = EditPlan("replace", edited=(1, 2), sep=b",")
>>> c = b"P1,10,20,z"
>>> plan.edit_line(c, split_line(c, b","), [b"a", b"b", b"c"])
b'P1,a,b,c,z'
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import NamedTuple

__all__ = ["EditPlan", "Piece", "SRC", "NEW", "SEP", "LINE_START", "LINE_END", "cut"]

SRC, NEW, SEP = 0, 1, 2
LINE_START, LINE_END = -1, -2
RAW_START, RAW_END, VALUE_START, VALUE_END = 0, 1, 2, 3


def cut(field: int, edge: int) -> int:
    """The cut of ``edge`` (0..3, as in a field tuple) of field ``field``.

    Examples
    --------
    >>> cut(2, 1)
    9
    """
    return 4 * field + edge


class Piece(NamedTuple):
    """One run of output bytes of a line.

    ``kind`` is :data:`SRC` (the line's bytes from cut ``a`` to cut ``b``),
    :data:`NEW` (the text of new value ``a``) or :data:`SEP` (one delimiter).
    """

    kind: int
    a: int = 0
    b: int = 0


class EditPlan:
    """Where ``m`` new values go in a line whose ``edited`` fields are rewritten.

    Parameters
    ----------
    mode
        ``"inplace"``, ``"replace"`` or ``"keep"`` (see the module conventions).
    edited
        0-based positions of the rewritten fields, in the transform's order.
    sep
        The separator between inserted values (the delimiter, one space in
        whitespace mode).

    Examples
    --------
    >>> EditPlan("inplace", (3, 1), b",").pieces(2)
    (Piece(kind=0, a=-1, b=6), Piece(kind=1, a=1, b=0), Piece(kind=0, a=7, b=14), Piece(kind=1, a=0, b=0), Piece(kind=0, a=15, b=-2))
    """

    def __init__(self, mode: str, edited: Sequence[int], sep: bytes):
        if mode not in ("inplace", "replace", "keep"):
            raise ValueError(f"unknown edit mode {mode!r}")
        self.mode = mode
        self.edited = tuple(int(j) for j in edited)
        self.sep = bytes(sep)

    @functools.lru_cache(maxsize=8)
    def pieces(self, m: int) -> tuple[Piece, ...]:
        """The pieces of a data line for ``m`` new values (``m`` must equal the number
        of edited fields in ``inplace`` mode)."""
        sel = self.edited
        out: list[Piece] = []
        if self.mode == "inplace":
            if m != len(sel):
                raise ValueError(f"in-place edit needs {len(sel)} output columns, transform gave {m}")
            pos = LINE_START
            for i in sorted(range(len(sel)), key=lambda i: sel[i]):
                out += [Piece(SRC, pos, cut(sel[i], VALUE_START)), Piece(NEW, i)]
                pos = cut(sel[i], VALUE_END)
            out.append(Piece(SRC, pos, LINE_END))
        elif self.mode == "replace":
            ps = sorted(sel)
            out.append(Piece(SRC, LINE_START, cut(ps[0], RAW_START)))
            for c in range(m):
                out += [Piece(SEP)] * (c > 0) + [Piece(NEW, c)]
            pos = cut(ps[0], RAW_END)
            for s in ps[1:]:
                out.append(Piece(SRC, pos, cut(s - 1, RAW_END)))
                pos = cut(s, RAW_END)
            out.append(Piece(SRC, pos, LINE_END))
        else:
            q = cut(max(sel), RAW_END)
            out.append(Piece(SRC, LINE_START, q))
            for c in range(m):
                out += [Piece(SEP), Piece(NEW, c)]
            out.append(Piece(SRC, q, LINE_END))
        # empty copies (a cut to itself) are dropped: every path skips them anyway
        return tuple(p for p in out if not (p.kind == SRC and p.a == p.b))

    def cuts(self, m: int) -> list[int]:
        """Every field cut the pieces use (what a path must locate in each line)."""
        return sorted({c for p in self.pieces(m) if p.kind == SRC for c in (p.a, p.b)
                       if c >= 0})

    def edit_line(self, content: bytes, fields, new: Sequence[bytes]) -> bytes:
        """The reference edit of one line's content (no terminator).

        ``fields`` are the line's field tuples, ``new`` the texts of the new values.
        """
        n = len(content)

        def at(c):
            return 0 if c == LINE_START else n if c == LINE_END else fields[c >> 2][c & 3]

        out = []
        for p in self.pieces(len(new)):
            if p.kind == SRC:
                out.append(content[at(p.a):at(p.b)])
            elif p.kind == NEW:
                out.append(new[p.a])
            else:
                out.append(self.sep)
        return b"".join(out)
