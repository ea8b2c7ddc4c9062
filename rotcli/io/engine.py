"""The streaming point-file engine: read, parse, transform, write -- exact and fast.

Conventions
-----------
- The file is read in chunks of whole lines (1 MiB), so memory does not
  grow with the file.  The prologue (:mod:`rotcli.io.layout`) decides the
  layout once; then each chunk is parsed by the first *path* that takes it
  and handed to the *sink* (:mod:`rotcli.io.sink`), whose output is written in
  file order.  Two worker threads process consecutive chunks (at most three in
  flight); reading, writing, ``report`` and ``PointSink.emit`` stay in the
  calling thread.  An input of one chunk is processed in the calling thread
  (no threads started: start-up); the threads are :mod:`rotcli.io.threads`
  (not ``concurrent.futures``, whose import is ~4 % of a 1 M-point run).  With
  ``processes=True`` (the CLI) on the numpy engine and more than 4 MiB of
  input, the workers are instead processes forked from this one, because
  ``repr`` and much of numpy's line work hold the GIL.
- Paths, tried in order, all giving identical bytes: the compiled path
  (:mod:`rotcli.io.compiled`, the C kernel, when built and not disabled by
  ``ROTCLI_ENGINE=numpy``), the numpy path
  (:mod:`rotcli.io.vectorized`) for the common chunk, and the per-line
  reference path (:mod:`rotcli.io.reference`), which takes every chunk and
  produces the precise error messages.  ``_path="slow"`` forces the reference
  path, ``"numpy"`` skips any faster one.
- Every byte the tool does not rewrite passes through unchanged: comment and
  blank lines, the header (unless columns are replaced or added), untouched
  columns, delimiters, quotes, each line's own terminator (LF or CRLF), a
  missing final newline, a UTF-8 BOM, bytes that are not UTF-8.
- A chunk is fully checked (parsing, and ``RowResult.invalid``) before any of
  it is written, so on standard output an error leaves only whole earlier chunks
  (the BOM, leading comments and header are held back until the first chunk passed).
- Warnings: the first :data:`WARN_LIMIT` rows are reported one by one, then one
  summary line per reason, ``warning: <source>: <reason> on N rows in total``.
  Report lines name their kind first, like the CLI's errors:
  ``warning: pts.csv:17: <reason>``, ``skipped: pts.csv:17: <message>``.
  A notice (``RowResult.notices``) is reported once per file and reason, after
  the last chunk: ``warning: pts.csv:17: <reason> (N rows, this the first)``.

Glossary
--------
data line / row
    A line that is not a comment or blank and not the header.
coordinate fields
    The ``k`` fields given to ``transform`` (``columns``, or the defaults).
path
    An object with ``name`` and ``parse(chunk, first_line) -> ChunkRows | None``
    (or a finished ``ChunkOut``, when the path did the sink's work itself).
"""

from __future__ import annotations

import itertools
import os
import signal
import threading
from collections import deque
from collections.abc import Callable, Sequence
from typing import Literal

import numpy as np

from rotcli.errors import DataError
from rotcli.io.chunking import CHUNK_SIZE, chunks, engine_paths, run_chunk
from rotcli.io.compiled import AffinePath, CompiledPath
from rotcli.io.atomic import check_not_input, open_output
from rotcli.io.layout import Reader, read_prologue
from rotcli.io.lines import is_blank, is_comment
from rotcli.io.malloc import tune_malloc
from rotcli.io.records import (DEFAULT_COLUMNS, GEOGRAPHIC_COLUMNS, WARN_LIMIT, ColumnEdit,
                               PointFileOptions, RowResult, Summary, check_delimiter, open_source,
                               source_name)
from rotcli.io.sink import ChunkOut, PointSink, TransformSink
from rotcli.io.tally import ReportTally

__all__ = ["PointFileOptions", "ColumnEdit", "RowResult", "Summary", "process_points",
           "run_points", "chunks", "source_name", "check_delimiter", "DEFAULT_COLUMNS",
           "GEOGRAPHIC_COLUMNS", "WARN_LIMIT", "CHUNK_SIZE"]

_PROCESSES_AFTER = 4   # chunks read ahead; more than that and processes may be forked
_FORKED = None         # the run a forked chunk worker executes


def _chunk_in_worker(data: bytes, first_line: int):
    return _FORKED.chunk(data, first_line)


class _Run:
    """One file through paths and a sink."""

    def __init__(self, name, sink: PointSink, paths, report, progress, stats, workers,
                 chunk_size, processes):
        self.name, self.sink, self.paths = name, sink, paths
        self.report, self.progress = report, progress
        self.stats, self.workers, self.chunk_size = stats, int(workers), int(chunk_size)
        self.processes = processes

    def chunk(self, data: bytes, first_line: int) -> ChunkOut:
        return run_chunk(self.paths, self.sink, data, first_line)

    def stream(self, reader, rest, lineno, out, head: bytes, consumed: int) -> tuple[int, int, int]:
        """Write every chunk; returns (rows, skipped, warned)."""
        rows = skipped = 0
        tally = ReportTally(self.name)

        def emit(res: ChunkOut, nbytes: int):
            nonlocal rows, skipped, consumed, head
            messages = tally.chunk_messages(res.events, res.warn_lines, res.notices)
            if head is not None:
                out.write(head)
                head = None
            out.write(res.data)
            self.sink.emit(res)
            for msg in messages:
                self.report(msg)
            rows += res.rows
            skipped += res.skipped
            key = f"{res.path}_chunks"
            self.stats[key] = self.stats.get(key, 0) + 1
            self.stats["fast_chunks" if res.path != "reference" else "slow_chunks"] += 1
            consumed += nbytes
            if self.progress is not None:
                self.progress(consumed)

        todo = chunks(reader, rest, self.chunk_size, first_line=lineno, source=self.name,
                      numbered=True)
        # Read ahead before choosing threads or forked processes: a fork must
        # come before any thread starts, and is worth it only for big inputs.
        ahead = list(itertools.islice(todo, _PROCESSES_AFTER))
        big = len(ahead) == _PROCESSES_AFTER
        if big:   # chunk buffers reused, not faulted in afresh (rotcli.io.malloc)
            tune_malloc()
        if not self.workers or len(ahead) <= 1:
            # one chunk (or no workers: profiling, debugging): no threads started
            for chunk, first in itertools.chain(ahead, todo):
                emit(self.chunk(chunk, first), len(chunk))
        else:
            self._pooled(itertools.chain(ahead, todo), big, emit)
        if head is not None:   # no data lines at all
            out.write(head)
        for msg in tally.final_messages():
            self.report(msg)
        return rows, skipped, tally.warned

    def _pooled(self, todo, big: bool, emit) -> None:
        """Chunks through worker threads (or forked processes), emitted in order."""
        pending: deque = deque()
        pool, submit, depth, broken = self._executor(big=big)
        with pool:
            try:
                for chunk, first in todo:
                    pending.append((submit(chunk, first), len(chunk)))
                    if len(pending) >= depth:
                        fut, nbytes = pending.popleft()
                        emit(fut.result(), nbytes)
                while pending:
                    fut, nbytes = pending.popleft()
                    emit(fut.result(), nbytes)
            except broken:   # a forked worker died (the kernel's OOM killer, say)
                raise DataError("a worker process stopped unexpectedly (out of memory?)",
                                source=self.name) from None
            finally:   # on an error: do not start the chunks still queued
                for fut, _ in pending:
                    fut.cancel()

    def _executor(self, *, big: bool):
        """(pool, submit(chunk, first_line) -> a future, chunks in flight, the errors of
        a broken pool): forked processes or threads (:mod:`rotcli.io.threads`)."""
        global _FORKED
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        if (self.processes and big and self.workers and (cores or 1) >= 2
                and threading.active_count() == 1):
            # imported here: one-shot commands that load rotcli.io never pay for them
            import multiprocessing

            if "fork" in multiprocessing.get_all_start_methods():
                from rotcli.io.workers import fork_pool

                _FORKED = self   # what the forked workers run (they inherit this process)
                # A Ctrl-C arriving during a fork lands in an at-fork callback, where
                # Python ignores it (the run went on, exit 0): hold it until the workers
                # are forked (they ignore SIGINT anyway).
                held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
                try:
                    pool = fork_pool(min(cores, 2), self.name)   # started, or a DataError
                finally:
                    signal.pthread_sigmask(signal.SIG_SETMASK, held)
                from concurrent.futures import BrokenExecutor

                return (pool, lambda chunk, line: pool.submit(_chunk_in_worker, chunk, line), 4,
                        BrokenExecutor)
        from rotcli.io.threads import Workers

        pool = Workers(self.workers)
        return pool, lambda chunk, line: pool.submit(self.chunk, chunk, line), 3, ()


def _pass_through(name, reader, rest, out, size) -> None:
    """A header and no data line in the first 64 KiB: nothing to transform."""
    for chunk in chunks(reader, rest, size):
        for c in chunk.split(b"\n"):
            c = c.rstrip(b"\r")
            if not (is_comment(c) or is_blank(c)):
                raise DataError("no data line in the first 64 KiB after the header; "
                                "choose the columns with --columns", source=name)
        out.write(chunk)


def run_points(
    source,
    output,
    sink: PointSink,
    *,
    options: PointFileOptions = PointFileOptions(),
    edit: ColumnEdit = ColumnEdit(),
    default_columns: Sequence[Sequence[str]] = DEFAULT_COLUMNS,
    dims: Sequence[int] = (3,),
    report: Callable[[str], None] = lambda msg: None,
    progress: Callable[[int], None] | None = None,
    on_columns: Callable[[int, tuple[str, ...]], None] | None = None,
    numeric_fallback: bool = True,
    processes: bool = False,
    _path: Literal["auto", "numpy", "slow"] = "auto",
    _chunk_size: int = CHUNK_SIZE,
    _stats: dict | None = None,
    _workers: int = 2,
) -> Summary:
    """Stream a point file through a :class:`~rotcli.io.sink.PointSink`.

    The parameters are those of :func:`process_points`, with ``sink`` in
    place of ``transform``.  ``output`` receives the head (BOM, leading
    comments, header) and each chunk's ``ChunkOut.data``.

    Examples
    --------
    >>> import io
    >>> from rotcli.io.sink import TransformSink
    >>> out = io.BytesIO()
    >>> run_points(io.BytesIO(b"1 2 3\\n"), out, TransformSink(lambda v: -v)).rows
    1
    >>> out.getvalue()
    b'-1.0 -2.0 -3.0\\n'
    """
    if options.precision is not None and int(options.precision) < 0:
        raise ValueError("precision must be >= 0")
    if edit.mode not in ("inplace", "replace", "keep"):
        raise ValueError(f"unknown edit mode {edit.mode!r}")
    stats = _stats if _stats is not None else {}
    stats.setdefault("fast_chunks", 0)
    stats.setdefault("slow_chunks", 0)
    name, fh, must_close = open_source(source)
    try:
        check_not_input(output, source if isinstance(source, (str, os.PathLike)) else None)
        reader = Reader(fh)
        pro = read_prologue(reader, name, options, edit, default_columns=default_columns,
                            dims=dims, numeric_fallback=numeric_fallback,
                            extra_columns=sink.extra_columns)
        with open_output(output) as out:
            lay = pro.layout
            if lay is None:   # only comments/blank lines, or a header without data
                out.write(pro.head)
                _pass_through(name, reader, pro.rest, out, _chunk_size)
                return Summary(0, 0, 0, 0, ())
            labels = tuple(str(lab) for lab in lay.labels)
            sink.start(lay)
            if on_columns is not None:
                on_columns(lay.k, labels)
            if progress is not None:
                progress(pro.consumed)
            paths = engine_paths(lay, _path, sink.affine_steps())
            # the kernel works without the GIL: threads suffice, no fork
            fork = processes and not isinstance(paths[0], (AffinePath, CompiledPath))
            run = _Run(name, sink, paths, report, progress, stats, _workers, _chunk_size, fork)
            rows, skipped, warned = run.stream(reader, pro.rest, pro.lineno, out, pro.head,
                                               pro.consumed)
            return Summary(rows, skipped, warned, lay.k, labels)
    finally:
        if must_close:
            fh.close()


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
    _path: Literal["auto", "numpy", "slow"] = "auto",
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
    return run_points(source, output, TransformSink(transform), options=options, edit=edit,
                      default_columns=default_columns, dims=dims, report=report,
                      progress=progress, on_columns=on_columns, numeric_fallback=numeric_fallback,
                      processes=processes, _path=_path, _chunk_size=_chunk_size, _stats=_stats,
                      _workers=_workers)
