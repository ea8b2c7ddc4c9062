"""The records of the point-file engine: options, edits, results, naming.

These are the public, plain-data parts of :mod:`rotcli.io.engine`; every path
(compiled, numpy, reference) and every sink reads them, none changes them.

Conventions
-----------
- A point file's columns default to the header names of :data:`DEFAULT_COLUMNS`
  (case-insensitive), else the first numeric columns (SPEC §3).
- Messages name a source by its path, or ``<stdin>``.
- The first :data:`WARN_LIMIT` warned rows are reported one by one, then one
  count per reason; a notice (``RowResult.notices``) once per file and reason,
  with its count and first line.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import Literal

import numpy as np

from rotcli.errors import DataError
from rotcli.record import record

__all__ = ["PointFileOptions", "ColumnEdit", "RowResult", "Summary", "source_name", "open_source",
           "check_delimiter", "DEFAULT_COLUMNS", "GEOGRAPHIC_COLUMNS", "WARN_LIMIT"]

#: Header names of point coordinates (SPEC §3), matched case-insensitively.
DEFAULT_COLUMNS = (("x", "y", "z"), ("X", "Y", "Z"), ("E", "N", "H"),
                   ("easting", "northing", "height"))
#: Header names of geographic coordinates (lon, lat, ellipsoidal height).
GEOGRAPHIC_COLUMNS = (("lon", "lat", "h"), ("longitude", "latitude", "height"),
                      ("lon", "lat", "height"))
#: Warned rows reported one by one before the per-reason counts.
WARN_LIMIT = 10


@record(frozen=True)
class PointFileOptions:
    """How to read a point file (SPEC §3).

    Examples
    --------
    >>> PointFileOptions(delimiter=";", decimal_comma=True, precision=3).precision
    3
    """

    delimiter: str | None = None      # None = sniff; ',', ';', '\t', or ' ' = runs of spaces/tabs
    header: bool | None = None        # None = sniff
    columns: tuple[str | int, ...] | None = None   # names (case-insensitive) or 1-based ints
    decimal_comma: bool = False
    precision: int | None = None      # None = shortest lossless text; N = N decimals
    skip_invalid: bool = False


@record(frozen=True)
class ColumnEdit:
    """Where the transform's ``m`` output columns go.

    ``inplace``: each replaces its own coordinate field (m == k), header untouched.
    ``replace``: the k fields are removed and the m new ones inserted where the
    first (leftmost) of them was.  ``keep``: the new ones are inserted right
    after the last (rightmost) selected field.  ``new_names`` head the inserted
    columns when the file has a header.  In whitespace mode inserted fields are
    separated by one space.  ``context`` trailing selected columns are read
    only: the edit applies to the others.

    Examples
    --------
    >>> ColumnEdit("replace", ("q0", "q1", "q2", "q3")).mode
    'replace'
    """

    mode: Literal["inplace", "replace", "keep"] = "inplace"
    new_names: tuple[str, ...] | None = None
    #: The last ``context`` selected columns are read and given to ``transform``
    #: but never rewritten (e.g. camera positions for yaw-pitch-roll).
    context: int = 0


@record
class RowResult:
    """What ``transform`` may return instead of a plain ``(n, m)`` array.

    Examples
    --------
    >>> import numpy as np
    >>> r = RowResult(np.zeros((2, 3)), invalid=np.array([False, True]), invalid_reason="no fix")
    >>> r.invalid.sum()
    np.int64(1)
    """

    values: np.ndarray
    invalid: np.ndarray | None = None
    invalid_reason: str | Sequence[str] = "invalid row"
    #: Rows that are written but warned about: (mask (n,) bool, reason) pairs.
    warnings: Sequence[tuple[np.ndarray, str]] = ()
    #: Rows warned about once per file, after the last chunk, with their count and the
    #: first one's line (``warning: <source>:<line>: <reason> (N rows, this the first)``):
    #: (mask (n,) bool, reason) pairs, e.g. points outside a CRS's area of use.
    notices: Sequence[tuple[np.ndarray, str]] = ()


@record
class Summary:
    """What :func:`process_points` did.

    Examples
    --------
    >>> Summary(rows=3, skipped=0, warned=0, n_columns_read=3, column_names=("x", "y", "z")).rows
    3
    """

    rows: int
    skipped: int
    warned: int
    n_columns_read: int
    column_names: tuple[str, ...]


def source_name(source) -> str:
    """How messages name ``source``: its path, or ``<stdin>`` for ``-`` and unnamed streams.

    Examples
    --------
    >>> source_name("-"), source_name("pts.csv")
    ('<stdin>', 'pts.csv')
    """
    if source is None or (isinstance(source, str) and source == "-"):
        return "<stdin>"
    if isinstance(source, (str, os.PathLike)):
        return os.fspath(source)
    name = getattr(source, "name", None)
    return name if isinstance(name, str) and name else "<stdin>"


def open_source(source):
    """``(name, binary file, must_close)`` of a path, ``"-"`` (stdin) or a file object.

    Examples
    --------
    >>> import io
    >>> open_source(io.BytesIO(b""))[0], open_source(io.BytesIO(b""))[2]
    ('<stdin>', False)
    """
    name = source_name(source)
    if source is None or (isinstance(source, str) and source == "-"):
        return name, sys.stdin.buffer, False
    if isinstance(source, (str, os.PathLike)):
        try:
            return name, open(name, "rb"), True
        except OSError as err:
            raise DataError(f"cannot read: {err.strerror}", source=name) from None
    return name, source, False


def check_delimiter(d: str) -> str:
    r"""A usable delimiter (the two characters ``\t``, as typed in a shell, become a tab;
    ``" "`` means runs of spaces), else DataError: one ASCII character that cannot be
    part of a number, a quote, a comment mark or a line end.

    Examples
    --------
    >>> check_delimiter(";"), check_delimiter("\\t"), check_delimiter("\t")
    (';', '\t', '\t')
    """
    if d == "\\t":
        d = "\t"
    if (len(d) != 1 or d in '"\r\n#.-+' or ord(d) > 127 or d.isalnum()):
        raise DataError(f"delimiter must be one character (',', ';', tab or ' '), got {d!r}",
                        source="--delimiter")
    return d
