"""One line of a point file: splitting into fields, sniffing, choosing columns.

This is the reference (per-line, pure Python) reading of SPEC §3; the
vectorised engine in :mod:`rotcli.io.engine` must agree with it byte for byte.

Conventions
-----------
- A line ends at ``\\n``; a ``\\r`` just before it (or at the very end of the
  file) belongs to the terminator, so CRLF files stay CRLF.  A ``\\r`` anywhere
  else is ordinary text.
- Comment line: its first byte is ``#`` (after the BOM on line 1).  Indented
  ``#`` lines are not comments.  Blank line: only spaces and tabs.
- Delimited mode (``,`` ``;`` tab): fields are separated by every single
  delimiter (empty fields count).  Whitespace mode (``" "``): fields are runs
  of non-space/tab bytes; leading and trailing spaces are not fields.
- Quotes (CSV rules, any mode): a field whose first byte is ``"`` runs to the
  matching ``"`` (``""`` is a literal quote), so it may hold delimiters and
  spaces; text after the closing quote up to the next delimiter belongs to the
  field.  A quoted field must close on its line.
- A coordinate field may carry spaces/tabs around its number, and may be
  quoted (``"12.5"``); when rewritten in place the quotes and the spaces are
  kept and only the number text is replaced.
- Header names match case-insensitively, unquoted, spaces stripped, BOM ignored.

Glossary
--------
content
    A line without its terminator.
field tuple
    ``(raw_start, raw_end, value_start, value_end)`` offsets into the content:
    the raw field (quotes included) and the number text inside it.
candidate line
    The first line that is not a comment or blank: the header, or the first data line.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from rotcli.errors import DataError
from rotcli.io.numtext import is_number

__all__ = ["split_line", "sniff_delimiter", "header_names", "resolve_columns", "is_comment",
           "is_blank", "unquote", "column_number", "column_position", "is_column_index",
           "Unterminated", "MAX_COLUMN"]

#: Largest column number ``-c``/``--id`` take (a line of 64 MiB has fewer fields).
MAX_COLUMN = 100_000_000

_WS = re.compile(rb"[ \t]")
_NON_WS = re.compile(rb"[^ \t]")


class Unterminated(ValueError):
    """A quoted field that does not close on its line."""


def is_comment(content: bytes) -> bool:
    """A comment line starts with ``#`` (first byte).

    Examples
    --------
    >>> is_comment(b"# survey 2024"), is_comment(b" # not a comment")
    (True, False)
    """
    return content[:1] == b"#"


def is_blank(content: bytes) -> bool:
    """Only spaces and tabs (or nothing).

    Examples
    --------
    >>> is_blank(b" \\t"), is_blank(b"1")
    (True, False)
    """
    return not content.strip(b" \t")


def _strip(s: bytes, a: int, b: int) -> tuple[int, int]:
    while a < b and s[a] in (32, 9):
        a += 1
    while b > a and s[b - 1] in (32, 9):
        b -= 1
    return a, b


def _close_quote(s: bytes, i: int) -> int:
    """Index of the quote closing the field opened at ``s[i]``."""
    j = i + 1
    while True:
        k = s.find(b'"', j)
        if k < 0:
            raise Unterminated(i)
        if s[k + 1:k + 2] == b'"':
            j = k + 2
            continue
        return k


def _quoted_field(content: bytes, i: int, close: int, e: int) -> tuple[int, int, int]:
    """(end, value start, value end) of a field opening with a quote at ``i``,
    closing it at ``close`` and ending at ``e``: the value is inside the quotes when
    the field is exactly one quoted string without ``""``; else the whole field."""
    if e == close + 1 and b'""' not in content[i + 1:close]:
        vs, ve = _strip(content, i + 1, close)
        return e, vs, ve
    return e, i, e


def split_line(content: bytes, delimiter: bytes | None) -> list[tuple[int, int, int, int]]:
    """Split one line's content into field tuples.

    ``delimiter`` is one byte, or ``None`` for whitespace mode.  Raises
    :class:`Unterminated` for an unclosed quote.

    Examples
    --------
    >>> split_line(b'P1,"a,b", 12.5', b",")
    [(0, 2, 0, 2), (3, 8, 4, 7), (9, 14, 10, 14)]
    >>> split_line(b'  1  "2"', None)
    [(2, 3, 2, 3), (5, 8, 6, 7)]
    """
    out = []
    n = len(content)
    i = 0
    if delimiter is None:
        while True:
            m = _NON_WS.search(content, i)
            if m is None:
                return out
            i = m.start()
            if content[i] == 34:
                close = _close_quote(content, i)
                m = _WS.search(content, close + 1)
                e, vs, ve = _quoted_field(content, i, close, m.start() if m else n)
            else:
                m = _WS.search(content, i)
                e = m.start() if m else n
                vs, ve = i, e
            out.append((i, e, vs, ve))
            i = e
    while True:
        if i < n and content[i] == 34:
            close = _close_quote(content, i)
            e = content.find(delimiter, close + 1)
            e, vs, ve = _quoted_field(content, i, close, n if e < 0 else e)
        else:
            e = content.find(delimiter, i)
            e = n if e < 0 else e
            vs, ve = _strip(content, i, e)
        out.append((i, e, vs, ve))
        if e >= n:
            return out
        i = e + 1


def _count_outside_quotes(content: bytes, delim: int) -> int:
    count, quoted = 0, False
    for ch in content:
        if ch == 34:
            quoted = not quoted
        elif ch == delim and not quoted:
            count += 1
    return count


def sniff_delimiter(samples: Sequence[bytes], decimal_comma: bool = False) -> bytes | None:
    """Guess the delimiter from the first data lines (contents).

    Tab, then ``;``, then ``,`` (never ``,`` with a decimal comma): the first
    that occurs the same, non-zero number of times on every sample line wins;
    else the first that occurs on every line; else whitespace mode (``None``).

    Examples
    --------
    >>> sniff_delimiter([b"id,x,y", b"1,2,3"]), sniff_delimiter([b"1 2  3"])
    (b',', None)
    >>> sniff_delimiter([b"P1;123,45;678,90"])
    b';'
    """
    cands = [b"\t", b";"] + ([] if decimal_comma else [b","])
    samples = [s for s in samples if s]
    if not samples:
        return None
    if not any(b'"' in s for s in samples):
        counts = {c: [s.count(c) for s in samples] for c in cands}
    else:
        counts = {c: [_count_outside_quotes(s, c[0]) for s in samples] for c in cands}
    for c in cands:
        if counts[c][0] > 0 and len(set(counts[c])) == 1:
            return c
    for c in cands:
        if min(counts[c]) > 0:
            return c
    return None


def unquote(raw: bytes) -> bytes:
    """The text of a field: quotes removed (``""`` -> ``"``), spaces stripped.

    Examples
    --------
    >>> unquote(b' "a ""b"" " ')
    b'a "b"'
    """
    raw = raw.strip(b" \t")
    if len(raw) >= 2 and raw[:1] == b'"' and raw[-1:] == b'"':
        raw = raw[1:-1].replace(b'""', b'"').strip(b" \t")
    return raw


def header_names(content: bytes, fields) -> list[str]:
    """Decoded header names of a split line (invalid UTF-8 replaced).

    Examples
    --------
    >>> c = b'id;"X";y '
    >>> header_names(c, split_line(c, b";"))
    ['id', 'X', 'y']
    """
    return [unquote(content[f[0]:f[1]]).decode("utf-8", "replace") for f in fields]


def column_number(column: str | int, option: str) -> str | int:
    """A column as given (``-c``, ``--id``): a 1-based number (``"3"`` → 3) or a name.

    Examples
    --------
    >>> column_number(" 3", "--id"), column_number("E", "--id")
    (3, 'E')
    """
    if isinstance(column, str) and is_column_index(column):
        text = column.strip()
        if len(text) > len(str(MAX_COLUMN)):   # int() of 5000 digits is itself an error
            raise DataError(f"column number {text[:20]}… is too large (at most {MAX_COLUMN})",
                            source=option)
        column = int(text)
    if isinstance(column, int) and not 1 <= column <= MAX_COLUMN:
        raise DataError(f"column number {column} must be 1 to {MAX_COLUMN}", source=option)
    return column


def is_column_index(text: str) -> bool:
    """Whether ``-c``/``--id`` text is a 1-based index: ASCII digits only (``"²"`` is a name).

    Examples
    --------
    >>> is_column_index(" 3"), is_column_index("x"), is_column_index("²")
    (True, False, False)
    """
    text = text.strip()
    return text.isascii() and text.isdigit()


def column_position(column: str | int, names: Sequence[str], *, source: str,
                    line: int | None) -> int:
    """0-based field position of a column (from :func:`column_number`) among header ``names``.

    Examples
    --------
    >>> column_position("n", ["E", "N", "H"], source="p.csv", line=1), column_position(1, [], source="p.csv", line=1)
    (1, 0)
    """
    if isinstance(column, int):
        return column - 1
    lower = [n.lower() for n in names]
    key = column.strip().lower()
    if key not in lower:
        raise DataError(f"no column {column!r} in the header (columns: {', '.join(names)})",
                        source=source, line=line)
    return lower.index(key)


def resolve_columns(
    cand_content: bytes,
    cand_fields,
    next_data: tuple[bytes, list, int] | None,
    *,
    header: bool | None,
    columns: Sequence[str | int] | None,
    default_columns: Sequence[Sequence[str]],
    dims: Sequence[int],
    decimal_comma: bool,
    source: str,
    cand_line: int,
    numeric_fallback: bool = True,
    more_data: Sequence[tuple[bytes, list]] = (),
) -> tuple[bool, list[int] | None, tuple[str, ...], list[str] | None]:
    """Decide header or not and which fields are the coordinates.

    Returns ``(has_header, indices, names, header_names)``; ``indices`` are
    0-based field positions in the caller's order, ``None`` when they cannot be
    known yet (no data line to look at).  With ``numeric_fallback=False`` a
    file whose header names none of ``default_columns`` is an error instead of
    falling back to its first numeric columns.

    Without ``columns`` or a header naming them, the coordinates are the first
    field positions that hold a number on *any* sniffed data line (the
    candidate, ``next_data`` and ``more_data``, the further sampled lines): one
    row with an empty or text field must not shift the columns of every row
    (it is a bad row instead).  That fallback takes the largest of ``dims``
    only: 2-D points come from ``columns`` or an ``x,y`` header.

    Examples
    --------
    >>> c = b"id,E,N,H"
    >>> resolve_columns(c, split_line(c, b","), None, header=None, columns=None,
    ...     default_columns=[("x", "y", "z"), ("E", "N", "H")], dims=(3,),
    ...     decimal_comma=False, source="p.csv", cand_line=1)
    (True, [1, 2, 3], ('E', 'N', 'H'), ['id', 'E', 'N', 'H'])
    """
    dims = tuple(sorted(set(int(d) for d in dims)))
    names = header_names(cand_content, cand_fields)
    lower = [n.lower() for n in names]

    def numeric_positions(content, fields):
        return [j for j, f in enumerate(fields) if is_number(content[f[2]:f[3]], decimal_comma)]

    def dims_text():
        return " or ".join(map(str, dims))

    if columns is not None:
        columns = tuple(columns)
        if len(columns) not in dims:
            shown = ", ".join(map(str, columns))
            raise DataError(f"{len(columns)} columns given ({shown}), expected {dims_text()}",
                            source="--columns")
        by_name = any(isinstance(c, str) and not is_column_index(c) for c in columns)
        if by_name and header is False:
            raise DataError("column names need a header line (or give 1-based column numbers)",
                            source="--columns")
        idx_cols = [column_number(c, "--columns") for c in columns]
        if header is None:
            if by_name:
                header = True
            else:
                # a header if any selected field of the first line is not a number
                header = any(c - 1 < len(cand_fields) and not is_number(
                    cand_content[cand_fields[c - 1][2]:cand_fields[c - 1][3]], decimal_comma)
                    for c in idx_cols)
        out = [column_position(c, names, source=source, line=cand_line) for c in idx_cols]
        if len(set(out)) != len(out):
            raise DataError("a column is selected twice", source="--columns")
        if header:
            labels = tuple(names[j] if j < len(names) else str(j + 1) for j in out)
        else:
            labels = tuple(str(j + 1) for j in out)
        return header, out, labels, (names if header else None)

    # defaults: a known set of header names first
    if header is not False:
        for d in reversed(dims):
            for cand in default_columns:
                if len(cand) >= d and all(n.lower() in lower for n in cand[:d]):
                    out = [lower.index(n.lower()) for n in cand[:d]]
                    return True, out, tuple(names[j] for j in out), names
    if header is None:
        header = len(numeric_positions(cand_content, cand_fields)) < dims[0]
    if header:
        if next_data is None:
            return True, None, (), names
        content, fields, data_line = next_data
    else:
        content, fields, data_line = cand_content, cand_fields, cand_line
    if not numeric_fallback:
        wanted = " or ".join(",".join(cand) for cand in default_columns)
        raise DataError(f"found no header naming the {wanted} columns; choose the "
                        "columns with --columns (names or 1-based numbers)", source=source)
    found = set(numeric_positions(content, fields))
    later = list(more_data) if header or next_data is None else [next_data[:2], *more_data]
    for more_content, more_fields in later:
        found.update(numeric_positions(more_content, more_fields))
    nums = sorted(found)
    if len(nums) < dims[-1]:
        two_d = "; 2-D points" if 2 in dims and len(nums) >= 2 else ""
        raise DataError(f"need {dims[-1]} numeric columns, found {len(nums)}{two_d} "
                        f"(choose them with --columns)", source=source, line=data_line)
    out = nums[:dims[-1]]
    labels = tuple(names[j] if header and j < len(names) else str(j + 1) for j in out)
    return header, out, labels, (names if header else None)
