"""Whole-file reading (``rotcli fit``) and a small table writer (residual files).

Conventions
-----------
- :func:`read_points` reads a point file with exactly the rules and error
  messages of :func:`rotcli.io.process_points` (sniffing, header, columns,
  comments, ``skip_invalid``; the same vectorised and reference paths), but
  returns the numbers instead of writing a file.  It keeps the whole file in
  memory (a fit needs all the points anyway).
- An id column is read as text: quotes removed, spaces around stripped,
  decoded as UTF-8 (undecodable bytes become ``\\udcXX`` surrogates, so two
  different byte strings never compare equal).
- :func:`write_table` writes ``header`` then the rows, ``\\n``-terminated;
  floats as :func:`rotcli.io.format_numbers` writes them, other values with
  ``str``; a text field holding the delimiter, a quote or a newline is quoted
  (CSV rules).  Paths are written atomically.

Glossary
--------
PointTable
    The columns read: ``values (n, k)``, ``ids``, physical ``lines``, ``names``;
    ``header``, every name of the header line (``()`` without one).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

from rotcli.errors import DataError
from rotcli.io.atomic import open_output
from rotcli.io.engine import run_points
from rotcli.io.records import DEFAULT_COLUMNS, PointFileOptions, source_name
from rotcli.io.sink import ChunkOut, ChunkRows, PointSink
from rotcli.io.lines import column_number, column_position, unquote
from rotcli.io.numtext import format_numbers
from rotcli.record import record

__all__ = ["PointTable", "CollectSink", "read_points", "write_table"]


@record
class PointTable:
    """Points read by :func:`read_points`.

    Examples
    --------
    >>> t = PointTable(np.zeros((1, 3)), None, np.array([2]), ("x", "y", "z"), "p.csv")
    >>> t.values.shape
    (1, 3)
    """

    values: np.ndarray            # (n, k) float64
    ids: np.ndarray | None        # (n,) object (str), or None without id_column
    lines: np.ndarray             # (n,) int, physical 1-based line numbers
    names: tuple[str, ...]        # labels of the k columns
    source_name: str
    header: tuple[str, ...] = ()  # every name of the header line, () without a header


class _Null:
    def write(self, data) -> int:
        return len(data)


class CollectSink(PointSink):
    """Rows gathered in memory instead of written (``read_points``): the values,
    line numbers and, with ``id_column``, the id texts."""

    def __init__(self, name: str, id_column=None):
        self.name = name
        self.id_column = id_column
        self.id_pos = None
        self.values, self.lines, self.ids = [], [], []
        self.k = 0
        self.header: tuple[str, ...] = ()

    def extra_columns(self, header_names):
        if self.id_column is None:
            return ()
        c = column_number(self.id_column, "--id")
        names = header_names or ()
        if isinstance(c, str) and not names:
            raise DataError(f"id column {c!r} needs a header line (or give its number)",
                            source=self.name)
        self.id_pos = column_position(c, names, source=self.name, line=None)
        label = names[self.id_pos] if self.id_pos < len(names) else c
        return ((self.id_pos, label),)

    def start(self, layout) -> None:
        self.k = layout.k
        self.header = tuple(layout.header_names or ()) if layout.has_header else ()

    def chunk(self, rows: ChunkRows) -> ChunkOut:
        ids = None
        if self.id_pos is not None:
            # quotes off, spaces stripped: the same text on every path
            ids = [unquote(t).decode("utf-8", "surrogateescape")
                   for t in rows.field_texts(self.id_pos)]
        return ChunkOut(b"", len(rows.values), rows.events, [], rows.path,
                        payload=(rows.values, rows.lines, ids))

    def emit(self, out: ChunkOut) -> None:
        values, lines, ids = out.payload
        self.values.append(values)
        self.lines.append(lines)
        if ids is not None:
            self.ids += ids


def read_points(
    source,
    *,
    options: PointFileOptions = PointFileOptions(),
    default_columns: Sequence[Sequence[str]] = DEFAULT_COLUMNS,
    dims: Sequence[int] = (3,),
    id_column: str | int | None = None,
    report: Callable[[str], None] = lambda msg: None,
    progress: Callable[[int], None] | None = None,
    _path: str = "auto",
    _chunk_size: int = 1 << 20,
) -> PointTable:
    """Read the coordinate columns (and optionally an id column) of a whole file.

    Parameters
    ----------
    source
        A path, ``"-"`` for standard input, or a binary file object.
    options, default_columns, dims
        As for :func:`rotcli.io.process_points` (``precision`` is ignored).
    id_column
        Header name (case-insensitive) or 1-based number of a column read as text.
    report
        Receives the ``skipped`` lines when ``options.skip_invalid``.

    Examples
    --------
    >>> import io
    >>> t = read_points(io.BytesIO(b"id,x,y,z\\nA,1,2,3\\nB,4,5,6\\n"), id_column="id")
    >>> t.values.tolist(), t.ids.tolist(), t.lines.tolist(), t.names
    ([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], ['A', 'B'], [2, 3], ('x', 'y', 'z'))
    >>> t.header
    ('id', 'x', 'y', 'z')
    """
    name = source_name(source)
    sink = CollectSink(name, id_column)
    summary = run_points(source, _Null(), sink, options=options, default_columns=default_columns,
                         dims=dims, report=report, progress=progress, _path=_path,
                         _chunk_size=_chunk_size)
    # No data line at all: the columns were never resolved; give (0, k) for the
    # smallest allowed k so that callers see an empty table of the right shape.
    k = summary.n_columns_read or min(dims)
    values = np.concatenate(sink.values) if sink.values else np.empty((0, k))
    lines = np.concatenate(sink.lines) if sink.lines else np.empty(0, np.int64)
    ids = sink.ids
    id_arr = None
    if id_column is not None:
        id_arr = np.empty(len(ids), dtype=object)
        id_arr[:] = ids
    return PointTable(values, id_arr, lines.astype(np.int64), summary.column_names, name,
                      sink.header)


def _quote(text: str, delimiter: str) -> str:
    if any(ch in text for ch in (delimiter, '"', "\n", "\r")) or (delimiter == " " and not text):
        return '"' + text.replace('"', '""') + '"'
    return text


def write_table(output, header: Sequence[str] | None, rows: Iterable[Sequence], *,
                delimiter: str = ",", precision: int | None = None,
                decimal_comma: bool = False) -> None:
    """Write a small delimited table (e.g. residuals of a fit).

    Parameters
    ----------
    output
        Path (atomic), ``"-"`` (standard output) or a binary file object.
    header
        Column names, or None for no header line.
    rows
        Sequences of floats (formatted like point files) and other values (``str``).

    Examples
    --------
    >>> import io
    >>> buf = io.BytesIO()
    >>> write_table(buf, ["id", "dx"], [["P1", 0.1 + 0.2], ["P,2", 1.0]], precision=3)
    >>> print(buf.getvalue().decode(), end="")
    id,dx
    P1,0.300
    "P,2",1.000
    """
    if decimal_comma and delimiter == ",":
        raise ValueError("a decimal comma needs a delimiter other than ','")
    lines = []
    if header is not None:
        lines.append(delimiter.join(_quote(str(h), delimiter) for h in header))
    for row in rows:
        cells = []
        for v in row:
            if isinstance(v, (float, np.floating)):
                cells.append(format_numbers([float(v)], precision, decimal_comma)[0])
            else:   # ints, ids, text
                cells.append(_quote(str(v), delimiter))
        lines.append(delimiter.join(cells))
    data = "".join(line + "\n" for line in lines).encode("utf-8", "surrogateescape")
    with open_output(output) as fh:
        fh.write(data)
