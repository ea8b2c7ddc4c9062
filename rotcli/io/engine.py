"""The streaming point-file engine: read, parse, transform, write -- exact and fast.

Conventions
-----------
- The file is read in chunks of whole lines (1 MiB), so memory does not
  grow with the file.  Each chunk is parsed, given to ``transform`` (one call per
  chunk, rows in file order) and written out in order.  Two worker threads
  process consecutive chunks (numpy releases the GIL in its loops; at most
  three chunks are in flight); reading, writing and ``report`` calls stay in the
  calling thread.  So ``transform`` must be thread-safe (pure and vectorised).
  With ``processes=True`` (the CLI) and more than 4 MiB of input, the workers
  are instead processes forked from this one (at most four chunks in flight),
  because ``repr`` and much of the line work hold the GIL: measured 1.5× faster
  on 2 cores for lossless output.
- Every byte the tool does not rewrite passes through unchanged: comment and
  blank lines, the header (unless columns are replaced or added), untouched
  columns, delimiters, quotes, each line's own terminator (LF or CRLF), a
  missing final newline, a UTF-8 BOM, bytes that are not UTF-8.
- Line/field rules are those of :mod:`rotcli.io.lines`; number rules those of
  :mod:`rotcli.io.numtext`.
- Two paths give identical bytes: a vectorised *fast path* for the common
  chunk (no ``"`` in it, every data line has the selected fields, every
  coordinate is plain number text) and the per-line *reference path*, used for
  any other chunk; it also produces the precise error messages.
- A chunk is fully checked (parsing, and ``RowResult.invalid``) before any of
  it is written, so on standard output an error leaves only whole earlier chunks
  (the BOM, leading comments and header are held back until the first chunk passed).
- Speed: ~1.7-1.8 M points/s with ``precision=N`` (numbers parsed with SWAR
  digit arithmetic on 8-byte words, formatted through a 4-digit table, lines
  rebuilt as one byte matrix); lossless output is bound by Python's
  ``repr(float)`` (~0.45 M points/s in threads, ~0.7 M points/s with the forked
  workers of the CLI).
- Warnings: the first :data:`WARN_LIMIT` rows are reported one by one, then one
  summary line per reason, ``warning: <source>: <reason> on N rows in total``.
  Report lines name their kind first, like the CLI's errors:
  ``warning: pts.csv:17: <reason>``, ``skipped: pts.csv:17: <message>``.

Glossary
--------
data line / row
    A line that is not a comment or blank and not the header.
coordinate fields
    The ``k`` fields given to ``transform`` (``columns``, or the defaults).
edit
    How the ``m`` new values go into the line: see :class:`ColumnEdit`.
piece
    A (source offset, length) run of output bytes; a chunk's output is the
    concatenation of its pieces, taken from the input chunk or the new number texts.
"""

from __future__ import annotations

import functools
import itertools
import os
import signal
import threading
import re
import sys
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import BrokenExecutor, Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from rotcli.errors import DataError
from rotcli.io.atomic import check_not_input, open_output
from rotcli.io.lines import (Unterminated, is_blank, is_comment, resolve_columns, sniff_delimiter,
                             split_line)
from rotcli.io.numtext import (PAD, OutOfRange, _format_python, format_matrix, parse_number,
                              parse_spans, unaligned_words)

__all__ = ["PointFileOptions", "ColumnEdit", "RowResult", "Summary", "process_points",
           "source_name", "check_delimiter", "DEFAULT_COLUMNS", "GEOGRAPHIC_COLUMNS", "WARN_LIMIT"]

#: Header names of point coordinates (SPEC §3), matched case-insensitively.
DEFAULT_COLUMNS = (("x", "y", "z"), ("X", "Y", "Z"), ("E", "N", "H"),
                   ("easting", "northing", "height"))
#: Header names of geographic coordinates (lon, lat, ellipsoidal height).
GEOGRAPHIC_COLUMNS = (("lon", "lat", "h"), ("longitude", "latitude", "height"),
                      ("lon", "lat", "height"))
WARN_LIMIT = 10
CHUNK_SIZE = 1 << 20  # 1 MiB: measured fastest with two workers (bench_engine.py)
_PROCESSES_AFTER = 4   # chunks read ahead; more than that and processes may be forked
_FORKED = None         # the engine a forked chunk worker runs


def _chunk_in_worker(data: bytes, first_line: int):
    return _FORKED._chunk(data, first_line)


def _ignore_sigint() -> None:
    # Ctrl-C is the parent's to handle: it removes the temporary -o file.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
_PROLOGUE = 1 << 16   # bytes looked at for sniffing (the first data lines)
_SAMPLE_LINES = 50
_BOM = b"\xef\xbb\xbf"
_DECIMAL_COMMA_LIKE = re.compile(rb"[+-]?[0-9]*,[0-9]+")


@dataclass(frozen=True)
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


@dataclass(frozen=True)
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


@dataclass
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


@dataclass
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


@dataclass
class _ChunkOut:
    data: bytes | np.ndarray   # anything with the buffer protocol
    rows: int
    events: list = field(default_factory=list)   # (line, message) skip reports
    warn_lines: list = field(default_factory=list)   # (line, reason) of rows that warn
    fast: bool = False

    @property
    def skipped(self) -> int:
        return len(self.events)   # one report per skipped row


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


def _open_source(source):
    """(name, binary file, must_close)"""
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


def _shown(raw: bytes) -> str:
    return raw.decode("utf-8", "backslashreplace")


def _edit_line(content: bytes, fields, sel, new: Sequence[bytes], mode: str, sep: bytes) -> bytes:
    """Reference edit of one line's content (no terminator)."""
    if mode == "inplace":
        out, pos = [], 0
        for i in sorted(range(len(sel)), key=lambda i: sel[i]):
            f = fields[sel[i]]
            out += [content[pos:f[2]], new[i]]
            pos = f[3]
        out.append(content[pos:])
        return b"".join(out)
    ps = sorted(sel)
    if mode == "replace":
        removed = [(fields[ps[0]][0], fields[ps[0]][1])]
        removed += [(fields[s - 1][1], fields[s][1]) for s in ps[1:]]
        out, pos = [content[:removed[0][0]], sep.join(new)], removed[0][1]
        for a, b in removed[1:]:
            out.append(content[pos:a])
            pos = b
        out.append(content[pos:])
        return b"".join(out)
    e = fields[ps[-1]][1]
    return content[:e] + b"".join(sep + x for x in new) + content[e:]


class _Reader:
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


class _Engine:
    def __init__(self, name, transform, options, edit, default_columns, dims, report, progress,
                 on_columns, path, chunk_size, stats, workers=2, *, processes=False,
                 numeric_fallback=True):
        self.name = name
        self.transform = transform
        self.opt = options
        self.edit = edit
        self.default_columns = default_columns
        self.dims = tuple(dims)
        self.report = report
        self.progress = progress
        self.on_columns = on_columns
        self.path = path
        self.chunk_size = int(chunk_size)
        self.workers = int(workers)
        self.processes = processes   # fork chunk workers on big inputs (see process_points)
        self.numeric_fallback = numeric_fallback
        self.stats = stats if stats is not None else {}
        self.stats.setdefault("fast_chunks", 0)
        self.stats.setdefault("slow_chunks", 0)
        if options.precision is not None and int(options.precision) < 0:
            raise ValueError("precision must be >= 0")
        if edit.mode not in ("inplace", "replace", "keep"):
            raise ValueError(f"unknown edit mode {edit.mode!r}")
        self.has_header = False
        self.header_names: list[str] | None = None
        self.extra_columns: list = []   # (position, label) of other fields that must exist
        self.head: bytes | None = None  # BOM, leading comments, header: not yet written

    # ------------------------------------------------------------------ prologue
    def run(self, fh, out) -> Summary:
        reader = _Reader(fh)
        buf = b""
        while len(buf) < _PROLOGUE and not reader.eof:
            buf += reader.read(_PROLOGUE)
        pos, lineno, head = 0, 1, []
        if buf.startswith(_BOM):
            head.append(_BOM)
            pos = 3

        def line_at(p):
            """(content, end) of the line starting at p, reading more if needed."""
            nonlocal buf
            while True:
                e = buf.find(b"\n", p)
                if e >= 0:
                    end = e + 1
                    break
                if reader.eof:
                    end = len(buf)
                    break
                buf += reader.read(_PROLOGUE)
            content = buf[p:end].rstrip(b"\n")
            if content.endswith(b"\r"):
                content = content[:-1]
            return content, end

        while True:
            while pos >= len(buf) and not reader.eof:
                buf += reader.read(_PROLOGUE)
            if pos >= len(buf):   # only comments and blank lines
                out.write(b"".join(head))
                return Summary(0, 0, 0, 0, ())
            content, end = line_at(pos)
            if not (is_comment(content) or is_blank(content)):
                break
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
            c = buf[p:end].rstrip(b"\n")
            c = c[:-1] if c.endswith(b"\r") else c
            if not (is_comment(c) or is_blank(c)):
                samples.append(c)
                sample_lines.append(ln)
            p, ln = end, ln + 1
        opt = self.opt
        self.delim = _delimiter_byte(opt, self.name, samples)

        def split(c, line):
            try:
                return split_line(c, self.delim)
            except Unterminated:
                raise DataError("unterminated quoted field", source=self.name, line=line) from None

        cand_fields = split(cand, cand_line)
        next_data = None
        if len(samples) > 1:
            next_data = (samples[1], split(samples[1], sample_lines[1]), sample_lines[1])
        has_header, sel, labels, hnames = resolve_columns(
            cand, cand_fields, next_data, header=opt.header, columns=opt.columns,
            default_columns=self.default_columns, dims=self.dims,
            decimal_comma=opt.decimal_comma, source=self.name, cand_line=cand_line,
            numeric_fallback=self.numeric_fallback)
        self.has_header = has_header
        self.header_names = hnames
        self.sep = self.delim if self.delim is not None else b" "
        if sel is not None and not 0 <= self.edit.context < len(sel):
            raise ValueError(f"ColumnEdit.context={self.edit.context} needs more than that many "
                             f"selected columns, got {len(sel)}")
        if has_header:
            if sel is not None and self.edit.mode != "inplace":
                if self.edit.new_names is None:
                    raise ValueError("ColumnEdit.new_names is required for a file with a header")
                if max(sel) >= len(cand_fields):
                    raise DataError(f"the header has {len(cand_fields)} fields, column {max(sel) + 1}"
                                    " is beyond it", source=self.name, line=cand_line)
                new = [n.encode("utf-8") for n in self.edit.new_names]
                term = buf[cand_pos + len(cand):cand_end]
                head.append(_edit_line(cand, cand_fields, sel[:len(sel) - self.edit.context],
                                       new, self.edit.mode, self.sep) + term)
            else:
                head.append(buf[cand_pos:cand_end])
            pos, lineno = cand_end, cand_line + 1
        else:
            pos, lineno = cand_pos, cand_line
        if sel is None:
            # a header and no data line in the first 64 KiB: pass through, nothing to transform
            out.write(b"".join(head))
            for chunk in self._chunks(reader, buf[pos:]):
                for c in chunk.split(b"\n"):
                    c = c.rstrip(b"\r")
                    if not (is_comment(c) or is_blank(c)):
                        raise DataError("no data line in the first 64 KiB after the header; "
                                        "choose the columns with --columns", source=self.name)
                out.write(chunk)
            return Summary(0, 0, 0, 0, ())
        self.sel = list(sel)
        self.labels = [lab if has_header else int(lab) for lab in labels]
        self.k = len(self.sel)
        self.sel_edit = self.sel[:self.k - self.edit.context]   # the columns rewritten
        self.k_edit = len(self.sel_edit)
        self._columns_known()
        # the last field a data line must have (0-based): coordinates and extra columns
        self.need = max(self.sel + [j for j, _ in self.extra_columns])
        if self.on_columns is not None:
            self.on_columns(self.k, tuple(labels))
        # the head is written with the first chunk: an error in it leaves stdout empty
        self.head = b"".join(head)
        consumed = pos
        if self.progress is not None:
            self.progress(consumed)
        return self._stream(reader, buf[pos:], lineno, out, consumed, tuple(labels))

    def _columns_known(self) -> None:
        """Hook for subclasses, called once the columns are resolved."""

    # ------------------------------------------------------------------ streaming
    def _chunks(self, reader, buf):
        size = self.chunk_size
        want = size
        while True:
            while len(buf) < want and not reader.eof:
                data = reader.read(want - len(buf))
                buf = buf + data if buf else data
            if not buf:
                return
            cut = buf.rfind(b"\n", 0, max(want, size)) + 1
            if cut == 0:
                cut = buf.rfind(b"\n") + 1
            if reader.eof and len(buf) <= size:
                if cut:
                    yield buf[:cut] if cut < len(buf) else buf
                if cut < len(buf):
                    yield buf[cut:]   # last line without a newline: its own (reference-path) chunk
                return
            if cut == 0:   # a line longer than the chunk
                if reader.eof:
                    yield buf
                    return
                want = len(buf) + size
                continue
            want = size
            yield buf[:cut]
            buf = buf[cut:]

    def _stream(self, reader, rest, lineno, out, consumed, labels) -> Summary:
        rows = skipped = warned = 0
        warn_counts: dict[str, int] = {}
        pending: deque = deque()

        def emit(item):
            nonlocal rows, skipped, warned, consumed
            fut, nbytes = item
            res = fut.result()
            events = list(res.events)
            for ln, reason in res.warn_lines:
                if warned < WARN_LIMIT:
                    events.append((ln, f"warning: {self.name}:{ln}: {reason}"))
                warned += 1
                warn_counts[reason] = warn_counts.get(reason, 0) + 1
            events.sort(key=lambda e: e[0])
            if self.head is not None:
                out.write(self.head)
                self.head = None
            out.write(res.data)
            for _, msg in events:
                self.report(msg)
            rows += res.rows
            skipped += res.skipped
            self.stats["fast_chunks" if res.fast else "slow_chunks"] += 1
            consumed += nbytes
            if self.progress is not None:
                self.progress(consumed)

        chunks = self._chunks(reader, rest)
        # Read ahead before choosing threads or forked processes: a fork must
        # come before any thread starts, and is worth it only for big inputs.
        ahead = list(itertools.islice(chunks, _PROCESSES_AFTER))
        pool, submit, depth = self._executor(big=len(ahead) == _PROCESSES_AFTER)
        with pool:
            try:
                for chunk in itertools.chain(ahead, chunks):
                    if self.workers:
                        fut = submit(chunk, lineno)
                    else:   # synchronous (profiling, debugging)
                        fut = Future()
                        fut.set_result(self._chunk(chunk, lineno))
                    pending.append((fut, len(chunk)))
                    lineno += chunk.count(b"\n")
                    if len(pending) >= depth:
                        emit(pending.popleft())
                while pending:
                    emit(pending.popleft())
            except BrokenExecutor:   # a forked worker died (the kernel's OOM killer, say)
                raise DataError("a worker process stopped unexpectedly (out of memory?)",
                                source=self.name) from None
            finally:   # on an error: do not start the chunks still queued
                for fut, _ in pending:
                    fut.cancel()
        if self.head is not None:   # no data lines at all
            out.write(self.head)
            self.head = None
        if warned > WARN_LIMIT:
            for reason, count in warn_counts.items():
                self.report(f"warning: {self.name}: {reason} on {count} rows in total")
        return Summary(rows, skipped, warned, self.k, labels)

    def _executor(self, *, big: bool):
        """(executor, submit(chunk, first_line) -> Future, chunks in flight):
        forked processes or threads."""
        global _FORKED
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        if (self.processes and big and self.workers and (cores or 1) >= 2
                and threading.active_count() == 1):
            # imported here: one-shot commands that load rotcli.io never pay for them
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            if "fork" in multiprocessing.get_all_start_methods():
                _FORKED = self   # what the forked workers run (they inherit this process)
                pool = ProcessPoolExecutor(max_workers=min(cores, 2),
                                           mp_context=multiprocessing.get_context("fork"),
                                           initializer=_ignore_sigint)
                return pool, lambda chunk, line: pool.submit(_chunk_in_worker, chunk, line), 4
        pool = ThreadPoolExecutor(max_workers=max(self.workers, 1))
        return pool, lambda chunk, line: pool.submit(self._chunk, chunk, line), 3

    def _chunk(self, data: bytes, first_line: int) -> _ChunkOut:
        res = None
        if self.path != "slow":
            res = self._fast(data, first_line)
        if res is None:
            res = self._slow(data, first_line)
        return res

    # ------------------------------------------------------------------ shared
    def _apply(self, values: np.ndarray, lines: np.ndarray):
        """Run the transform; returns (out (n, m), keep mask, events, warn_lines)."""
        n = len(values)
        res = self.transform(values)
        invalid = None
        reason: str | Sequence[str] = "invalid row"
        warnings = ()
        if isinstance(res, RowResult):
            invalid, reason, warnings = res.invalid, res.invalid_reason, res.warnings
            res = res.values
        vals = np.asarray(res, dtype=np.float64)
        if vals.ndim == 1:
            vals = vals[:, None]
        if vals.ndim != 2 or vals.shape[0] != n:
            raise ValueError(f"transform returned shape {vals.shape} for {n} rows")
        m = vals.shape[1]
        if self.edit.mode == "inplace" and m != self.k_edit:
            raise ValueError(f"in-place edit needs {self.k_edit} output columns, transform gave {m}")
        if self.has_header and self.edit.mode != "inplace" and len(self.edit.new_names) != m:
            raise ValueError(f"{len(self.edit.new_names)} new_names for {m} output columns")
        keep = np.ones(n, bool)
        events = []
        if invalid is not None:
            bad = np.flatnonzero(np.asarray(invalid, bool))
            if len(bad):
                def why(i):
                    return reason if isinstance(reason, str) else str(reason[i])
                # raises on the first bad row unless skip_invalid
                events = [self._fail(why(i), int(lines[i])) for i in bad.tolist()]
                keep[bad] = False
        warn_lines = []
        for mask, why_warn in warnings:
            w = np.asarray(mask, bool) & keep
            warn_lines.extend((ln, why_warn) for ln in lines[w].tolist())
        warn_lines.sort(key=lambda item: item[0])
        return vals, keep, events, warn_lines

    def _fail(self, message, line, column=None):
        """A bad row: raise, or with skip_invalid the report line."""
        err = DataError(message, source=self.name, line=line, column=column)
        if not self.opt.skip_invalid:
            raise err
        return (line, f"skipped: {err}")

    # ------------------------------------------------------------------ reference path
    def _parse_slow(self, data: bytes, first_line: int):
        """Split and parse a chunk line by line.

        Returns ``(parts, rows, vals, lines, events)``: ``parts`` are the
        passthrough lines (bytes) and row indices in file order, ``rows`` are
        ``(content, fields, term)`` of the parsed data rows.
        """
        opt = self.opt
        dc = opt.decimal_comma
        parts: list = []
        rows = []   # (content, fields, term)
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
                fields = split_line(content, self.delim)
            except Unterminated:
                events.append(self._fail("unterminated quoted field", line))
                continue
            if len(fields) <= self.need:
                cols = list(zip(self.sel, self.labels)) + self.extra_columns
                missing = next(lab for j, lab in cols if j >= len(fields))
                events.append(self._fail(f"missing (the line has {len(fields)} fields)", line,
                                         missing))
                continue
            row = []
            for c, j in enumerate(self.sel):
                f = fields[j]
                try:
                    row.append(parse_number(content[f[2]:f[3]], dc))
                except OutOfRange:
                    shown = _shown(content[f[0]:f[1]])
                    events.append(self._fail(f"'{shown}' is out of the range of a 64-bit float",
                                             line, self.labels[c]))
                    row = None
                    break
                except ValueError:
                    shown = _shown(content[f[0]:f[1]])
                    msg = f"cannot parse '{shown}' as a number"   # bad bytes shown as \xNN
                    if not dc and _DECIMAL_COMMA_LIKE.fullmatch(content[f[2]:f[3]]):
                        msg += " (a decimal comma? use --decimal-comma)"
                    events.append(self._fail(msg, line, self.labels[c]))
                    row = None
                    break
            if row is None:
                continue
            parts.append(len(rows))
            rows.append((content, fields, term))
            vals.append(row)
            lines.append(line)
        return parts, rows, vals, lines, events

    def _slow(self, data: bytes, first_line: int) -> _ChunkOut:
        opt = self.opt
        dc = opt.decimal_comma
        parts, rows, vals, lines, events = self._parse_slow(data, first_line)
        warn_lines = []
        texts = []
        keep = np.ones(0, bool)
        if rows:
            out_vals, keep, ev2, warn_lines = self._apply(
                np.array(vals, dtype=np.float64).reshape(len(rows), self.k), np.array(lines))
            events += ev2
            for c in range(out_vals.shape[1]):
                col = _format_python(out_vals[:, c].tolist(), opt.precision)
                if dc:
                    col = [t.replace(".", ",") for t in col]
                texts.append([t.encode("ascii") for t in col])
        out = []
        for part in parts:
            if isinstance(part, bytes):
                out.append(part)
            elif keep[part]:
                content, fields, term = rows[part]
                new = [t[part] for t in texts]
                out.append(_edit_line(content, fields, self.sel_edit, new, self.edit.mode,
                                      self.sep) + term)
        return _ChunkOut(b"".join(out), int(keep.sum()), events, warn_lines)

    # ------------------------------------------------------------------ fast path
    def _fast(self, data: bytes, first_line: int) -> _ChunkOut | None:
        parsed = self._fast_parse(data)
        if parsed is None:
            return None
        if parsed == "empty":
            return _ChunkOut(data, 0, fast=True)
        padded, body, nl, dl, lsd, starts, ends, values, regular = parsed
        opt = self.opt
        sel = self.sel_edit   # the rewritten columns (context ones stay as they are)
        n = len(dl)
        L = len(data)
        lines = first_line + dl
        out_vals, keep, events, warn_lines = self._apply(values, lines)
        m = out_vals.shape[1]
        all_kept = bool(keep.all())
        kept = None if all_kept else np.flatnonzero(keep)
        # the source of every piece: chunk bytes, one separator byte, the new texts
        srcs = [body, np.frombuffer(self.sep, np.uint8)]
        sep_pos = L
        base = L + 1
        offs, lens_new, mats = [], [], []
        for c in range(m):
            col = out_vals[:, c] if all_kept else out_vals[kept, c]
            mat, fln = format_matrix(col, opt.precision, opt.decimal_comma)
            mats.append((mat if len(col) else None, fln))
            w = mat.shape[1]
            fsrc = mat.reshape(-1)
            fst = np.arange(len(col)) * w + (w - fln)   # where each text starts in fsrc
            if not all_kept:
                full_s, full_l = np.zeros(n, np.int64), np.zeros(n, np.int64)
                full_s[kept], full_l[kept] = fst, fln
                fst, fln = full_s, full_l
            offs.append(fst + base)
            lens_new.append(fln)
            srcs.append(fsrc)
            base += len(fsrc)
        line_end = nl[dl] + 1
        kp = None if all_kept else keep.astype(np.int64)
        cols_s, cols_l = [], []
        if not regular or not all_kept:
            prev_end = np.empty_like(line_end)
            prev_end[0] = 0
            prev_end[1:] = line_end[:-1]
            cols_s.append(prev_end)   # gap: comments/blank lines before the row
            cols_l.append(lsd - prev_end)

        kinds = ["src"] * len(cols_s)

        def add_src(a, b):
            cols_s.append(a)
            cols_l.append(b - a if kp is None else (b - a) * kp)
            kinds.append("src")

        def add_new(c):
            cols_s.append(offs[c])
            cols_l.append(lens_new[c])
            kinds.append(c)

        def add_sep():
            cols_s.append(np.full(n, sep_pos))
            cols_l.append(np.ones(n, np.int64) if kp is None else kp)
            kinds.append("sep")

        mode = self.edit.mode
        if mode == "inplace":
            order = sorted(range(self.k_edit), key=lambda i: sel[i])
            pos = lsd
            for i in order:
                add_src(pos, starts[sel[i]])
                add_new(i)
                pos = ends[sel[i]]
            add_src(pos, line_end)
        elif mode == "replace":
            ps = sorted(sel)
            add_src(lsd, starts[ps[0]])
            for c in range(m):
                if c:
                    add_sep()
                add_new(c)
            pos = ends[ps[0]]
            for s_ in ps[1:]:
                add_src(pos, ends[s_ - 1])
                pos = ends[s_]
            add_src(pos, line_end)
        else:
            q = max(sel)
            add_src(lsd, ends[q])
            for c in range(m):
                add_sep()
                add_new(c)
            add_src(ends[q], line_end)
        tail = L - int(line_end[-1])
        out = None
        if all_kept:
            out = _assemble_rows(padded, self.sep, mats, kinds, cols_s, cols_l, L)
        if out is None:
            ps_ = np.stack(cols_s, axis=1).ravel()
            pl_ = np.stack(cols_l, axis=1).ravel()
            out = _gather(np.concatenate(srcs), ps_, pl_)
        if tail:   # comment/blank lines after the last row
            out = np.concatenate([out, body[int(line_end[-1]):]])
        return _ChunkOut(out, n if all_kept else len(kept), events, warn_lines, fast=True)

    def _fast_parse(self, data: bytes):
        """Vectorised split and parse of a chunk; None if the reference path must do it.

        Returns ``"empty"`` (no data line) or ``(padded, body, nl, dl, lsd,
        starts, ends, values, regular)``: ``dl`` the chunk-relative line index
        of each data row, ``starts``/``ends`` field spans by field position.
        """
        quoted = b'"' in data
        if not data.endswith(b"\n") or (quoted and self.delim is None):
            return None
        opt = self.opt
        L = len(data)
        # '0' padding on both sides lets the number parser read whole 8-byte words
        padded = np.frombuffer(b"0" * PAD + data + b"0" * PAD, np.uint8)
        body = padded[PAD:PAD + L]
        sel = self.sel
        need = self.need
        is_delim = None
        if self.delim is not None:
            is_delim = body == self.delim[0]
            if quoted:
                outside = _outside_quotes(body, self.delim[0])
                if outside is None:
                    return None
                is_delim &= outside
        split = self._split_regular(body, is_delim) if self.delim is not None else None
        if split is not None:
            nl, dl, lsd, starts, ends = split
            regular = True
        else:
            regular = False
            nl = np.flatnonzero(body == 10)
            ls = np.empty_like(nl)
            ls[0] = 0
            ls[1:] = nl[:-1] + 1
            cr = padded[nl - 1 + PAD] == 13   # nl[0]-1 may be -1: a '0' pad byte, never '\r'
            le = nl - cr
            comment = body[ls] == 35
            if self.delim is None:
                sep = (body == 32) | (body == 9) | (body == 10)
                sep[nl[cr] - 1] = True
                edges = np.flatnonzero(sep[1:] != sep[:-1]) + 1
                if not sep[0]:
                    edges = np.concatenate(([0], edges))
                fs, fe = edges[0::2], edges[1::2]
                c0 = np.searchsorted(fs, ls)
                nf = np.searchsorted(fs, le) - c0
                dl = np.flatnonzero(~comment & (nf > 0))
                c0 = c0[dl]
                if len(dl) and int(nf[dl].min()) <= need:
                    return None
                starts = {j: fs[c0 + j] for j in range(need + 1)}
                ends = {j: fe[c0 + j] for j in range(need + 1)}
            else:
                first = body[ls]
                if np.any(((first == 32) | (first == 9)) & ~comment):
                    return None   # leading spaces: let the reference path strip them
                dpos = np.flatnonzero(is_delim)
                dl = np.flatnonzero(~comment & (le > ls))
                lsd, led = ls[dl], le[dl]
                c0 = np.searchsorted(dpos, lsd)
                nd = np.searchsorted(dpos, led) - c0
                if len(dl) and int(nd.min()) < need:
                    return None
                top = max(len(dpos) - 1, 0)
                starts = {j: (lsd if j == 0 else dpos[c0 + (j - 1)] + 1) for j in range(need + 1)}
                ends = {j: (led if len(dpos) == 0 else
                            np.where(nd > j, dpos[np.minimum(c0 + j, top)], led))
                        for j in range(need + 1)}
            lsd = ls[dl]
        n = len(dl)
        if n == 0:
            return "empty"
        decsep = 44 if opt.decimal_comma else 46
        seps = np.flatnonzero(body == decsep)
        words = unaligned_words(padded)
        values = np.empty((n, self.k))
        for c, j in enumerate(sel):
            v, ok = parse_spans(padded, starts[j], ends[j], seps, words, decsep)
            bad = np.flatnonzero(~ok)
            if len(bad):
                if len(bad) > max(64, n // 8):
                    return None
                for i, a, b in zip(bad.tolist(), starts[j][bad].tolist(), ends[j][bad].tolist()):
                    try:
                        v[i] = parse_number(data[a:b], opt.decimal_comma)
                    except ValueError:
                        return None   # a real error: the reference path reports it
            values[:, c] = v
        return padded, body, nl, dl, lsd, starts, ends, values, regular

    def _split_regular(self, body: np.ndarray, is_delim: np.ndarray):
        """Delimited chunk where every line is a data line with the same field count.

        The delimiters (``is_delim``: not inside quotes) and newlines then form
        an ``(n, F)`` grid; no search needed.  Returns None if the chunk is not
        like that.
        """
        first_nl = int(np.argmax(body == 10))
        nfields = int(np.count_nonzero(is_delim[:first_nl])) + 1
        need = self.need
        if nfields <= need:
            return None
        pos = np.flatnonzero(is_delim | (body == 10))
        if len(pos) % nfields:
            return None
        grid = pos.reshape(-1, nfields)
        nl = grid[:, -1]
        if not (body[nl] == 10).all() or np.count_nonzero(body == 10) != len(nl):
            return None
        lsd = np.empty_like(nl)
        lsd[0] = 0
        lsd[1:] = nl[:-1] + 1
        first = body[lsd]
        # comment, blank, leading-space lines go the general way
        if ((first == 35) | (first == 32) | (first == 9) | (first == 10) | (first == 13)).any():
            return None
        le = nl - (body[nl - 1] == 13)
        starts, ends = {}, {}
        for j in range(need + 1):
            starts[j] = lsd if j == 0 else grid[:, j - 1] + 1
            ends[j] = grid[:, j] if j < nfields - 1 else le
        return nl, np.arange(len(nl)), lsd, starts, ends


def _outside_quotes(body: np.ndarray, delim: int) -> np.ndarray | None:
    """Mask of the bytes outside CSV quotes, or None when a quote is not where the
    CSV rules of :mod:`rotcli.io.lines` put one (then the reference path decides).

    A quoted field opens with ``"`` at the start of a line or after a delimiter
    and closes with ``"`` before a delimiter or the line end; ``""`` inside is
    a literal quote (it closes and reopens, so the parity trick still holds).
    A newline inside quotes is for the reference path too.
    """
    quote = body == 34
    parity = np.cumsum(quote, dtype=np.int64) & 1   # after each byte: inside quotes?
    at = np.flatnonzero(quote)
    opens = at[parity[at] == 1]
    closes = at[parity[at] == 0]
    before = np.where(opens > 0, body[np.maximum(opens - 1, 0)], 10)
    # an opening quote follows a line start, a delimiter, or (doubled "") a closing quote
    if not np.all((before == 10) | (before == delim) | (before == 34)):
        return None
    after = body[np.minimum(closes + 1, len(body) - 1)]
    if not np.all((after == delim) | (after == 10) | (after == 13) | (after == 34)):
        return None
    newline = body == 10
    if np.any(newline & (parity == 1)):
        return None
    # a byte is inside when the quotes before it are odd; quote bytes themselves
    # are never delimiters, so the inclusive count is fine for every other byte
    return parity == 0


@functools.lru_cache(maxsize=64)
def _left_masks(w: int) -> np.ndarray:
    """Row ``l``: the first ``l`` of ``w`` bytes are used."""
    return np.arange(w)[None, :] < np.arange(w + 1)[:, None]


@functools.lru_cache(maxsize=64)
def _right_masks(w: int) -> np.ndarray:
    """Row ``l``: the last ``l`` of ``w`` bytes are used."""
    return np.arange(w)[None, :] >= w - np.arange(w + 1)[:, None]


def _assemble_rows(padded, sep, mats, kinds, cols_s, cols_l, L):
    """Output rows as one byte matrix, then keep the used bytes (row-major).

    Each piece kind becomes a block of columns: the right-aligned number
    matrices as they are, source pieces as fixed-width windows of the chunk,
    the separator as one column.  Returns None when the pieces are too uneven
    for that to be cheap (then the running-index gather is used).
    """
    n = len(cols_s[0])
    widths = []
    for kind, ln in zip(kinds, cols_l):
        if kind == "src":
            widths.append(int(ln.max()))
        elif kind == "sep":
            widths.append(1)
        else:
            widths.append(mats[kind][0].shape[1])
    total_w = sum(widths)
    if total_w * n > 3 * L + 1024:
        return None
    big = np.empty((n, total_w), np.uint8)
    mask = np.empty((n, total_w), bool)
    if max(widths) > PAD:   # windows near the chunk end must not run off the buffer
        padded = np.concatenate([padded, np.zeros(max(widths), np.uint8)])
    at = 0
    for kind, st, ln, w in zip(kinds, cols_s, cols_l, widths):
        if w == 0:
            continue
        blk = slice(at, at + w)
        if kind == "src" and w == 1:   # a delimiter or newline: a plain gather is cheaper
            big[:, at] = padded[st + PAD]
            np.greater(ln, 0, out=mask[:, at])
        elif kind == "src":
            big[:, blk] = np.lib.stride_tricks.sliding_window_view(padded, w)[st + PAD]
            mask[:, blk] = _left_masks(w)[np.minimum(ln, w)]
        elif kind == "sep":
            big[:, at] = sep[0]
            mask[:, at] = True
        else:
            mat = mats[kind][0]
            big[:, blk] = mat
            mask[:, blk] = _right_masks(w)[ln]   # a row gather beats a broadcast compare
        at += w
    return big[mask]


def _gather(src: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Concatenate ``src[s:s+l]`` for all pieces, vectorised.

    The index of every output byte is a running sum: +1 inside a piece, a jump
    at the first byte of each piece (int32: chunks are far below 2 GiB).
    """
    nz = lengths > 0
    s, ln = starts[nz], lengths[nz]
    if len(s) == 0:
        return np.empty(0, np.uint8)
    ends = np.cumsum(ln)
    step = np.ones(int(ends[-1]), np.int32)
    step[0] = s[0]
    step[ends[:-1]] = s[1:] - (s[:-1] + ln[:-1] - 1)
    return src[np.cumsum(step, dtype=np.int32)]


def process_points(
    source,
    output,
    transform: Callable[[np.ndarray], np.ndarray | RowResult],
    *,
    options: PointFileOptions = PointFileOptions(),
    edit: ColumnEdit = ColumnEdit(),
    default_columns: Sequence[Sequence[str]] = DEFAULT_COLUMNS,
    dims: Sequence[int] = (3,),
    report: Callable[[str], None] = lambda msg: None,
    progress: Callable[[int], None] | None = None,
    on_columns: Callable[[int, tuple[str, ...]], None] | None = None,
    _path: Literal["auto", "slow"] = "auto",
    _chunk_size: int = CHUNK_SIZE,
    _stats: dict | None = None,
    _workers: int = 2,
    processes: bool = False,
    numeric_fallback: bool = True,
) -> Summary:
    """Stream a point file through ``transform``, rewriting only the coordinates.

    Parameters
    ----------
    source
        A path, ``"-"`` for standard input, or a binary file object.
    output
        A path (written atomically, never over ``source``), ``"-"`` for
        standard output, or a binary file object.
    transform
        ``f(values (n, k) float64) -> (n, m) array | RowResult``, vectorised and
        pure: it is called once per chunk, possibly from a worker thread.
    options, edit
        See :class:`PointFileOptions` and :class:`ColumnEdit`.
    default_columns
        Candidate header name sets when ``options.columns`` is None.
    dims
        Allowed counts ``k`` of coordinate columns, e.g. ``(2, 3)``.
    report
        Receives skip and warning lines (the CLI prints them on stderr).
    progress
        Receives the number of input bytes consumed so far.
    on_columns
        ``f(k, names)`` once the columns are known, before ``transform`` runs.
    numeric_fallback
        Without ``options.columns`` and with no ``default_columns`` set in the
        header, take the first numeric columns (SPEC §3, for points); False
        makes that an error asking for ``--columns`` (for orientation files,
        whose first numbers are usually the camera position).
    processes
        On inputs over 4 MiB, process chunks in worker processes forked from
        this one (one per core, up to 2) instead of threads, so that both cores
        work despite the GIL.  Only for a single-threaded program (the CLI):
        fork is used, and only when no other Python thread is running.

    Returns
    -------
    Summary

    Raises
    ------
    DataError
        Unparseable number, missing column, unreadable file, writing over the input.

    Examples
    --------
    >>> import io
    >>> src = io.BytesIO(b"id,x,y,z\\nP1,1,2,3\\n# note\\nP2,4.5,5,6\\n")
    >>> dst = io.BytesIO()
    >>> s = process_points(src, dst, lambda v: v * 2, options=PointFileOptions(precision=1))
    >>> print(dst.getvalue().decode(), end="")
    id,x,y,z
    P1,2.0,4.0,6.0
    # note
    P2,9.0,10.0,12.0
    >>> s.rows, s.column_names
    (2, ('x', 'y', 'z'))
    """
    name, fh, must_close = _open_source(source)
    try:
        check_not_input(output, source if isinstance(source, (str, os.PathLike)) else None)
        engine = _Engine(name, transform, options, edit, default_columns, dims, report, progress,
                         on_columns, _path, _chunk_size, _stats, _workers,
                         processes=processes, numeric_fallback=numeric_fallback)
        with open_output(output) as out:
            return engine.run(fh, out)
    finally:
        if must_close:
            fh.close()
