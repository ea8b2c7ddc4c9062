"""Point-file I/O for rotcli (SPEC §3): streaming, exact, byte-preserving.

numpy only: no click, no rich, no pyproj, and nothing is printed -- messages
go to the ``report`` callback and progress to the ``progress`` callback that
the CLI supplies.

Conventions
-----------
- Everything the tool does not rewrite passes through byte for byte (see
  :mod:`rotcli.io.engine` and :mod:`rotcli.io.lines` for the line rules).
- Numbers read are exactly ``float()``; numbers written are ``repr(float)``
  (lossless) or ``'%.Nf'`` (``precision=N``), see :mod:`rotcli.io.numtext`.
- Output files appear only complete (:func:`atomic_output`).

Glossary
--------
point file
    Delimited text, one point (or rotation) per line, with optional header,
    comment lines (``#``) and blank lines.
coordinate columns
    The fields given to the transform (``-c``, or the defaults).

Examples
--------
>>> import io, rotcli.io as rio
>>> out = io.BytesIO()
>>> _ = rio.process_points(io.BytesIO(b"1 2 3\\n"), out, lambda v: v + 1)
>>> out.getvalue()
b'2.0 3.0 4.0\\n'
"""

from rotcli.lazy import lazy_attributes
from rotcli.io.atomic import atomic_output, atomic_outputs, check_not_input, open_output
from rotcli.io.engine import process_points, run_points
from rotcli.io.layout import Layout
from rotcli.io.records import (DEFAULT_COLUMNS, GEOGRAPHIC_COLUMNS, WARN_LIMIT, ColumnEdit,
                               PointFileOptions, RowResult, Summary, check_delimiter, source_name)
from rotcli.io.sink import ChunkOut, ChunkRows, PointSink, TransformSink
from rotcli.io.numtext import format_numbers, is_number, parse_number, parse_numbers

# Served on first use (module __getattr__): the whole-table reader and writer (fit,
# poses) are not needed by the streaming commands, whose start-up stays short.
_LAZY = {"PointTable": "rotcli.io.table", "read_points": "rotcli.io.table",
         "write_table": "rotcli.io.table"}

__all__ = [
    "PointFileOptions",
    "ColumnEdit",
    "RowResult",
    "Summary",
    "process_points",
    "run_points",
    "PointSink",
    "TransformSink",
    "ChunkRows",
    "ChunkOut",
    "Layout",
    "source_name",
    "check_delimiter",
    "read_points",
    "PointTable",
    "write_table",
    "atomic_output",
    "atomic_outputs",
    "open_output",
    "check_not_input",
    "format_numbers",
    "parse_numbers",
    "parse_number",
    "is_number",
    "DEFAULT_COLUMNS",
    "GEOGRAPHIC_COLUMNS",
    "WARN_LIMIT",
]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)
