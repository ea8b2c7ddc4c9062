"""The layout of a point file: what the prologue sniffed, decided once per file.

Conventions
-----------
- The prologue reads the BOM, the leading comment/blank lines and the first
  data lines (:data:`PROLOGUE` bytes), sniffs the delimiter and the header and
  resolves the columns (rules of :mod:`rotcli.io.lines`).  The result is one
  frozen :class:`Layout` that every path and sink reads; nothing re-derives it.
- The row-length rule lives here, once: a data line must have field
  :attr:`Layout.need` (0-based), the last of the coordinate and extra columns;
  :meth:`Layout.missing` names the first column a shorter line lacks.
- The head (BOM, leading comments, header, renamed when columns are replaced
  or added) is returned, not written: the engine writes it with the first
  chunk that passed, so an error leaves standard output empty.

Glossary
--------
extra columns
    Other fields a data line must have, e.g. the id column of ``read_points``.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Sequence

from rotcli.errors import DataError
from rotcli.io.lines import (Unterminated, is_blank, is_comment, resolve_columns, sniff_delimiter,
                             split_line)
from rotcli.io.numtext import is_number
from rotcli.io.plan import EditPlan
from rotcli.io.records import ColumnEdit, PointFileOptions, check_delimiter
from rotcli.record import record

__all__ = ["Layout", "Prologue", "read_prologue", "Reader", "PROLOGUE", "MAX_LINE",
           "line_too_long"]

PROLOGUE = 1 << 16   # bytes looked at for sniffing (the first data lines)
#: Longest line read (bytes): a longer one is an error naming it (/dev/zero, a file
#: without newlines), instead of minutes of reading and gigabytes of memory.
MAX_LINE = 64 << 20
_SAMPLE_LINES = 50
_BOM = b"\xef\xbb\xbf"
DECIMAL_COMMA_LIKE = re.compile(rb"[+-]?[0-9]*,[0-9]+")


@record(frozen=True)
class Layout:
    """A point file's delimiter, header and columns, and the rules of its data lines.

    Examples
    --------
    >>> lay = Layout("p.csv", b",", PointFileOptions(), True, ("id", "x", "y", "z"),
    ...              (1, 2, 3), ("x", "y", "z"), ColumnEdit())
    >>> lay.need, lay.k, lay.edited, lay.missing(2)
    (3, 3, (1, 2, 3), 'y')
    """

    source: str                                  #: name for messages (path or ``<stdin>``)
    delimiter: bytes | None                      #: one byte, or None: runs of spaces/tabs
    options: PointFileOptions
    has_header: bool
    header_names: tuple[str, ...] | None         #: decoded header fields, when there is a header
    columns: tuple[int, ...]                     #: 0-based positions of the k coordinate fields
    labels: tuple                                #: their names (header) or 1-based numbers
    edit: ColumnEdit
    extra: tuple[tuple[int, str | int], ...] = ()   #: (position, label) of other needed fields

    @property
    def k(self) -> int:
        """Number of coordinate fields given to the transform."""
        return len(self.columns)

    @property
    def edited(self) -> tuple[int, ...]:
        """The fields rewritten (the coordinate fields but the ``edit.context`` last)."""
        return self.columns[:self.k - self.edit.context]

    @property
    def sep(self) -> bytes:
        """Separator written between inserted values."""
        return self.delimiter if self.delimiter is not None else b" "

    @property
    def need(self) -> int:
        """The last field (0-based) a data line must have."""
        return max(list(self.columns) + [j for j, _ in self.extra])

    @property
    def max_fields(self) -> int | None:
        """Most fields a data line may have: the header's count (None without a header).
        A line with more (``P1,1,5,2,5,3,5`` under ``name,x,y,z``: decimal commas in a
        comma file; ``P1,1,2,3,``) would be read with shifted columns."""
        return len(self.header_names) if self.has_header and self.header_names else None

    def too_many(self, nfields: int) -> str:
        """The message of a line with more fields than the header."""
        return (f"the line has {nfields} fields, the header {self.max_fields} "
                "(a decimal comma or a stray delimiter?)")

    def missing(self, nfields: int):
        """Label of the first needed column beyond a line of ``nfields`` fields."""
        cols = list(zip(self.columns, self.labels)) + list(self.extra)
        return next(lab for j, lab in cols if j >= nfields)

    @functools.cached_property
    def plan(self) -> EditPlan:
        """The one edit plan of the data lines (and of the header)."""
        return EditPlan(self.edit.mode, self.edited, self.sep)

    def pieces(self, m: int):
        """The plan's pieces of a data line for ``m`` new values, after the checks every
        path makes: ``m`` equals the edited fields in place, or the new column names.

        Examples
        --------
        >>> lay = Layout("p.csv", b",", PointFileOptions(), True, ("id", "x", "y", "z"),
        ...              (1, 2, 3), ("x", "y", "z"), ColumnEdit("keep", ("a", "b")))
        >>> lay.pieces(3)
        Traceback (most recent call last):
        ...
        ValueError: 2 new_names for 3 output columns
        """
        pieces = self.plan.pieces(m)   # checks m for in-place edits
        if self.has_header and self.edit.mode != "inplace" and len(self.edit.new_names) != m:
            raise ValueError(f"{len(self.edit.new_names)} new_names for {m} output columns")
        return pieces

    def fail(self, message: str, line: int, column=None) -> tuple[int, str]:
        """A bad row: raise DataError, or with ``skip_invalid`` its ``(line, report)``."""
        err = DataError(message, source=self.source, line=line, column=column)
        if not self.options.skip_invalid:
            raise err
        return (line, f"skipped: {err}")


def line_too_long(source, line, limit: int = MAX_LINE) -> DataError:
    """The error of a line over the limit (no newline within ``limit`` bytes).

    Examples
    --------
    >>> print(line_too_long("p.csv", 7))
    p.csv:7: the line is longer than 64 MiB (no line end in 67108864 bytes): not a point file?
    """
    return DataError(f"the line is longer than {limit >> 20} MiB (no line end in {limit} "
                     "bytes): not a point file?", source=source, line=line)


def _grow(buf: bytes, reader: "Reader", source, line, start: int, limit: int) -> bytes:
    """``buf`` with about as much again read (geometric growth: linear time), or the
    error of a line (from ``start``) without an end within ``limit`` bytes."""
    if len(buf) - start > limit:
        raise line_too_long(source, line, limit)
    return buf + reader.read(max(PROLOGUE, len(buf)))


def _check_text(buf: bytes, name: str) -> None:
    """UTF-16 (or binary) input is said so at once, not misread as one long line."""
    if buf.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise DataError("UTF-16 text (it starts with a UTF-16 byte-order mark); rotcli reads "
                        "UTF-8: convert it first, e.g. iconv -f UTF-16 -t UTF-8", source=name)
    if len(buf) >= 2 and buf.count(0) * 4 >= len(buf):
        raise DataError("a quarter or more of the first bytes are NUL: UTF-16 text without a "
                        "byte-order mark, or not text; rotcli reads UTF-8 (iconv -f UTF-16 "
                        "-t UTF-8)", source=name)


class Reader:
    """A binary file read in pieces, remembering end of file."""

    def __init__(self, fh):
        self.fh = fh
        self.eof = False

    def read(self, n: int) -> bytes:
        if self.eof:
            return b""
        data = self.fh.read(n)
        if not data:
            self.eof = True
        return data


@record
class Prologue:
    """What :func:`read_prologue` found: ``layout`` (None when no column could be
    resolved), the ``head`` bytes to write first, the unread ``rest`` of the buffer,
    the line number of its first line and the bytes consumed."""

    layout: Layout | None
    head: bytes
    rest: bytes
    lineno: int
    consumed: int


def _comment_header(last_comment, delim, cand, cand_fields, decimal_comma):
    """Column names in the last leading comment line (Metashape's ``# PhotoID, X, Y, Z,
    …``): ``(synthetic header, its fields, separator)`` when that line has one name per
    field of the first data line, the names are not numbers and that line holds some
    number; else None."""
    if last_comment is None:
        return None
    text = last_comment[1].lstrip(b"#").strip()
    # names separated by the delimiter, ',', tab or ';' (never by spaces alone: prose)
    for sep in ([delim] if delim else []) + [b",", b"\t", b";"]:
        names = [n.strip() for n in text.split(sep)]
        if len(names) == len(cand_fields) and all(names):
            break
    else:
        return None
    if any(is_number(n, decimal_comma) for n in names) or not any(
            is_number(cand[f[2]:f[3]], decimal_comma) for f in cand_fields):
        return None
    joiner = delim if delim else b" "
    synthetic = joiner.join(names)
    shown_sep = (sep + b" ") if sep in (b",", b";") and sep + b" " in text else sep
    return synthetic, split_line(synthetic, delim), shown_sep


def _renamed_comment(content: bytes, chead, layout: Layout, edit: ColumnEdit) -> bytes:
    """The comment header with the new column names (``convert``), in its own style."""
    synthetic, fields, shown_sep = chead
    new = [n.encode("utf-8") for n in edit.new_names]
    edited = layout.plan.edit_line(synthetic, fields, new)
    names = [edited[f[0]:f[1]] for f in split_line(edited, layout.delimiter)]
    prefix = content[:len(content) - len(content.lstrip(b"#").lstrip())]
    return prefix + shown_sep.join(names)


def _delimiter_byte(options: PointFileOptions, name: str, samples) -> bytes | None:
    d = options.delimiter
    if d is None:
        if name.lower().endswith(".tsv"):
            d = "\t"
        else:
            return sniff_delimiter(samples, options.decimal_comma)
    d = check_delimiter(d)
    if d == " ":
        return None
    if d == "," and options.decimal_comma:
        raise DataError("',' cannot be the delimiter of a decimal-comma file (use ';')",
                        source="--delimiter")
    return d.encode()


def _content(raw: bytes) -> bytes:
    raw = raw.rstrip(b"\n")
    return raw[:-1] if raw.endswith(b"\r") else raw


def read_prologue(reader: Reader, name: str, options: PointFileOptions, edit: ColumnEdit, *,
                  default_columns: Sequence[Sequence[str]], dims: Sequence[int],
                  numeric_fallback: bool = True,
                  extra_columns: Callable[[tuple[str, ...] | None], Sequence] | None = None,
                  max_line: int | None = None) -> Prologue:
    """Read up to the first data line and decide the :class:`Layout`.

    ``extra_columns(header_names)`` gives the (position, label) of other fields
    the data lines must have (a sink's, e.g. an id column).
    """
    buf = b""
    while len(buf) < PROLOGUE and not reader.eof:
        buf += reader.read(PROLOGUE)
    _check_text(buf, name)
    pos, lineno, head = 0, 1, []
    if buf.startswith(_BOM):
        head.append(_BOM)
        pos = 3
    limit = MAX_LINE if max_line is None else max_line
    last_comment = None   # (index in head, content, terminator) of the last comment line
    while True:   # leading comment and blank lines
        while pos >= len(buf) and not reader.eof:
            buf += reader.read(PROLOGUE)
        if pos >= len(buf):   # only comments and blank lines
            return Prologue(None, b"".join(head), b"", lineno, len(buf))
        while True:
            e = buf.find(b"\n", pos)
            if e >= 0 or reader.eof:
                end = e + 1 if e >= 0 else len(buf)
                break
            buf = _grow(buf, reader, name, lineno, pos, limit)
        if end - pos > limit:
            raise line_too_long(name, lineno, limit)
        content = _content(buf[pos:end])
        if not (is_comment(content) or is_blank(content)):
            break
        if is_comment(content):
            last_comment = (len(head), content, buf[pos + len(content):end])
        head.append(buf[pos:end])
        pos, lineno = end, lineno + 1
    cand, cand_pos, cand_end, cand_line = content, pos, end, lineno
    # the first data lines, for the delimiter and the numeric columns
    samples, sample_lines, p, ln = [cand], [cand_line], cand_end, cand_line + 1
    while len(samples) < _SAMPLE_LINES and p < len(buf):
        e = buf.find(b"\n", p)
        if e < 0 and not reader.eof:
            break
        end = len(buf) if e < 0 else e + 1
        c = _content(buf[p:end])
        if not (is_comment(c) or is_blank(c)):
            samples.append(c)
            sample_lines.append(ln)
        p, ln = end, ln + 1
    delim = _delimiter_byte(options, name, samples)

    def split(c, line):
        try:
            return split_line(c, delim)
        except Unterminated:
            raise DataError("unterminated quoted field", source=name, line=line) from None

    cand_fields = split(cand, cand_line)
    next_data = None
    more = []
    if len(samples) > 1:
        next_data = (samples[1], split(samples[1], sample_lines[1]), sample_lines[1])
        for c, ln in zip(samples[2:], sample_lines[2:]):
            try:
                more.append((c, split_line(c, delim)))
            except Unterminated:   # that line's own error comes when it is read
                pass
    chead = None if options.header is not None else _comment_header(
        last_comment, delim, cand, cand_fields, options.decimal_comma)
    if chead is not None:   # names in the last comment line, data from the first line on
        has_header, sel, labels, hnames = resolve_columns(
            chead[0], chead[1], (cand, cand_fields, cand_line), header=True,
            columns=options.columns, default_columns=default_columns, dims=dims,
            decimal_comma=options.decimal_comma, source=name, cand_line=cand_line - 1,
            numeric_fallback=numeric_fallback, more_data=more)
        if sel is not None:
            layout = Layout(name, delim, options, False, tuple(hnames), tuple(sel),
                            tuple(labels), edit)
            if extra_columns is not None:
                layout = Layout(name, delim, options, False, tuple(hnames), layout.columns,
                                layout.labels, edit, tuple(extra_columns(tuple(hnames))))
            if edit.mode != "inplace" and edit.new_names is not None:
                at, content, term = last_comment
                head[at] = _renamed_comment(content, chead, layout, edit) + term
            return Prologue(layout, b"".join(head), buf[cand_pos:], cand_line, cand_pos)
    has_header, sel, labels, hnames = resolve_columns(
        cand, cand_fields, next_data, header=options.header, columns=options.columns,
        default_columns=default_columns, dims=dims, decimal_comma=options.decimal_comma,
        source=name, cand_line=cand_line, numeric_fallback=numeric_fallback, more_data=more)
    if sel is not None and not 0 <= edit.context < len(sel):
        raise ValueError(f"ColumnEdit.context={edit.context} needs more than that many "
                         f"selected columns, got {len(sel)}")
    layout = None
    if sel is not None:
        hn = tuple(hnames) if hnames is not None else None
        layout = Layout(name, delim, options, has_header, hn, tuple(sel),
                        tuple(lab if has_header else int(lab) for lab in labels), edit)
        if extra_columns is not None:
            layout = Layout(name, delim, options, has_header, hn, layout.columns, layout.labels,
                            edit, tuple(extra_columns(hn)))
    if has_header:
        if sel is not None and edit.mode != "inplace":
            if edit.new_names is None:
                raise ValueError("ColumnEdit.new_names is required for a file with a header")
            if max(sel) >= len(cand_fields):
                raise DataError(f"the header has {len(cand_fields)} fields, column {max(sel) + 1}"
                                " is beyond it", source=name, line=cand_line)
            new = [n.encode("utf-8") for n in edit.new_names]
            term = buf[cand_pos + len(cand):cand_end]
            head.append(layout.plan.edit_line(cand, cand_fields, new) + term)
        else:
            head.append(buf[cand_pos:cand_end])
        pos, lineno = cand_end, cand_line + 1
    else:
        pos, lineno = cand_pos, cand_line
    return Prologue(layout, b"".join(head), buf[pos:], lineno, pos)
