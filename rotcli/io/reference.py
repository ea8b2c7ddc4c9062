"""The reference path: a chunk split and parsed line by line, in plain Python.

It takes every chunk (the vectorised paths hand over what they cannot take)
and produces the precise error messages.  Lines follow :mod:`rotcli.io.lines`,
numbers :func:`rotcli.io.numtext.parse_number`; output numbers are formatted
with Python's own ``repr`` / ``'%.Nf'`` (an independent check of the
vectorised formatters), edits by the layout's :class:`~rotcli.io.plan.EditPlan`.
"""

from __future__ import annotations

import numpy as np

from rotcli.io.layout import DECIMAL_COMMA_LIKE, Layout
from rotcli.io.lines import Unterminated, is_blank, is_comment, split_line
from rotcli.io.numtext import OutOfRange, format_python, parse_number
from rotcli.io.sink import ChunkRows

__all__ = ["ReferencePath", "ReferenceRows"]


def _shown(raw: bytes) -> str:
    return raw.decode("utf-8", "backslashreplace")


class ReferenceRows(ChunkRows):
    """Rows of a chunk read by the reference path.

    ``parts`` are the chunk's passthrough lines (bytes) and row indices, in
    file order; ``rows`` the ``(content, fields, terminator)`` of each row.
    """

    path = "reference"

    def __init__(self, layout: Layout, parts, rows, values, lines, events):
        self.layout = layout
        self.parts = parts
        self.rows = rows
        self.values = values
        self.lines = lines
        self.events = events

    def field_texts(self, j: int) -> list[bytes]:
        return [content[f[j][0]:f[j][1]] for content, f, _ in self.rows]

    def rewrite(self, new, keep=None):
        lay = self.layout
        texts = []
        for c in range(new.shape[1]):
            col = format_python(new[:, c].tolist(), lay.options.precision)
            if lay.options.decimal_comma:
                col = [t.replace(".", ",") for t in col]
            texts.append([t.encode("ascii") for t in col])
        plan = lay.plan
        out = []
        for part in self.parts:
            if isinstance(part, bytes):
                out.append(part)
            elif keep is None or keep[part]:
                content, fields, term = self.rows[part]
                out.append(plan.edit_line(content, fields, [t[part] for t in texts]) + term)
        return b"".join(out)


#: Characters of a bad field shown in a message (then "…").
SHOWN_CHARS = 80


def shorten(text: str, limit: int = SHOWN_CHARS) -> str:
    """At most ``limit`` characters of a field for a message.

    Examples
    --------
    >>> shorten("1" * 100)[-3:], len(shorten("1" * 100))
    ('11…', 81)
    """
    return text if len(text) <= limit else text[:limit] + "…"


class ReferencePath:
    """Line-by-line split and parse of any chunk (never declines one)."""

    name = "reference"

    def __init__(self, layout: Layout):
        self.layout = layout

    def parse(self, data: bytes, first_line: int) -> ReferenceRows:
        lay = self.layout
        dc = lay.options.decimal_comma
        need = lay.need
        parts: list = []
        rows = []
        vals: list = []
        lines: list = []
        events = []
        raw_lines = data.split(b"\n")
        ends_nl = data.endswith(b"\n")
        if ends_nl:
            raw_lines.pop()
        nlast = len(raw_lines) - 1
        for i, raw in enumerate(raw_lines):
            line = first_line + i
            nl = b"\n" if (i < nlast or ends_nl) else b""
            content, term = raw, nl
            if content.endswith(b"\r"):
                content, term = content[:-1], b"\r" + nl
            if is_comment(content) or is_blank(content):
                parts.append(raw + nl)
                continue
            try:
                fields = split_line(content, lay.delimiter)
            except Unterminated:
                events.append(lay.fail("unterminated quoted field", line))
                continue
            if lay.max_fields is not None and len(fields) > lay.max_fields:
                events.append(lay.fail(lay.too_many(len(fields)), line))
                continue
            if len(fields) <= need:
                events.append(lay.fail(f"missing (the line has {len(fields)} fields)", line,
                                       lay.missing(len(fields))))
                continue
            row = self._numbers(content, fields, line, events)
            if row is None:
                continue
            parts.append(len(rows))
            rows.append((content, fields, term))
            vals.append(row)
            lines.append(line)
        values = np.array(vals, dtype=np.float64).reshape(len(rows), lay.k)
        return ReferenceRows(lay, parts, rows, values, np.array(lines, dtype=np.int64), events)

    def _numbers(self, content, fields, line, events):
        lay = self.layout
        dc = lay.options.decimal_comma
        row = []
        for c, j in enumerate(lay.columns):
            f = fields[j]
            try:
                row.append(parse_number(content[f[2]:f[3]], dc))
            except OutOfRange:
                shown = shorten(_shown(content[f[0]:f[1]]))
                events.append(lay.fail(f"'{shown}' is out of the range of a 64-bit float",
                                       line, lay.labels[c]))
                return None
            except ValueError:
                shown = shorten(_shown(content[f[0]:f[1]]))
                msg = f"cannot parse '{shown}' as a number"   # bad bytes shown as \xNN
                if not dc and DECIMAL_COMMA_LIKE.fullmatch(content[f[2]:f[3]]):
                    msg += " (a decimal comma? use --decimal-comma)"
                events.append(lay.fail(msg, line, lay.labels[c]))
                return None
        return row
