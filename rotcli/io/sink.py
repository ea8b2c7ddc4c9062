"""Sinks: what the engine does with the rows of each chunk (public interface).

The engine (:func:`rotcli.io.engine.run_points`) reads a file, decides its
:class:`~rotcli.io.layout.Layout`, cuts it into chunks of whole lines and has
one of its paths (compiled, numpy, reference) parse each chunk into a
:class:`ChunkRows`.  A :class:`PointSink` turns those rows into a
:class:`ChunkOut`; the engine writes ``ChunkOut.data`` to the output and
reports its events, in file order.

Conventions
-----------
- :meth:`PointSink.chunk` may run in a worker thread (or a forked worker
  process), several chunks at once: it must not touch shared state.  Whatever
  must be gathered in order goes in ``ChunkOut.payload`` and is handed to
  :meth:`PointSink.emit`, which runs in the calling thread in file order.
- A sink never sees a chunk that failed to parse (unless ``skip_invalid``:
  then the bad rows are left out of ``rows`` and are in ``rows.events``).
- :class:`TransformSink` is what :func:`rotcli.io.process_points` uses: a
  vectorised ``transform`` per chunk, rows rewritten by the edit plan.

Examples
--------
A sink that counts rows and writes nothing:

>>> import io
>>> from rotcli.io.engine import run_points
>>> class Count(PointSink):
...     def __init__(self):
...         self.n = 0
...     def chunk(self, rows):
...         return ChunkOut(b"", len(rows.values), rows.events, payload=len(rows.values))
...     def emit(self, out):
...         self.n += out.payload
>>> sink = Count()
>>> _ = run_points(io.BytesIO(b"x,y,z\\n1,2,3\\n4,5,6\\n"), io.BytesIO(), sink)
>>> sink.n
2
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from rotcli.io.layout import Layout
from rotcli.io.records import RowResult
from rotcli.math.steps import AffineSteps, PointMap
from rotcli.record import field, record

__all__ = ["ChunkRows", "ChunkOut", "PointSink", "TransformSink"]


class ChunkRows:
    """The parsed data rows of one chunk, as a path gives them to a sink.

    Attributes
    ----------
    values : (n, k) float64
        The coordinate fields of each row (``float()`` of the text).
    lines : (n,) int64
        Physical 1-based line number of each row.
    events : list of (line, message)
        Rows skipped while parsing (``skip_invalid``), in file order.
    path : str
        ``"compiled"``, ``"numpy"`` or ``"reference"``.
    """

    values: np.ndarray
    lines: np.ndarray
    events: list
    path: str = "reference"

    def field_texts(self, j: int) -> list[bytes]:
        """The raw bytes of field ``j`` (0-based, quotes included) of each row.

        ``j`` must be a coordinate or extra column of the layout.
        """
        raise NotImplementedError

    def rewrite(self, new: np.ndarray, keep: np.ndarray | None = None):
        """The chunk's output bytes (anything with the buffer protocol).

        Passthrough lines as they are, and each kept row (``keep``, default
        all) with ``new[i]`` written by the layout's edit plan in its
        precision (``repr`` or ``'%.Nf'``; never a negative zero).
        """
        raise NotImplementedError


@record
class ChunkOut:
    """What a sink makes of one chunk.

    ``data`` (buffer protocol) is written to the output; ``rows`` counts the
    rows written; ``events`` are ``(line, message)`` reports; ``warn_lines``
    ``(line, reason)`` warned rows (the engine limits and counts them);
    ``notices`` ``(reason, first line, count)`` (the engine reports each reason
    once per file); ``payload`` goes to :meth:`PointSink.emit`.
    """

    data: object
    rows: int
    events: list = field(default_factory=list)
    warn_lines: list = field(default_factory=list)
    path: str = "reference"
    payload: object = None
    notices: list = field(default_factory=list)

    @property
    def skipped(self) -> int:
        return len(self.events)   # one report per skipped row


class PointSink:
    """Base of the sinks given to :func:`rotcli.io.engine.run_points`."""

    def extra_columns(self, header_names: tuple[str, ...] | None) -> Sequence[tuple[int, object]]:
        """``(position, label)`` of other fields the data lines must have (default none)."""
        return ()

    def start(self, layout: Layout) -> None:
        """Called once the layout is known, before any chunk."""

    def affine_steps(self) -> AffineSteps | None:
        """After :meth:`start`: the steps when :meth:`chunk` is nothing but every row
        mapped by them and rewritten by the edit plan (then the engine may do it in
        one pass, :class:`~rotcli.io.compiled.AffinePath`); default None."""
        return None

    def chunk(self, rows: ChunkRows) -> ChunkOut:
        """Turn one chunk's rows into output (may run in a worker)."""
        raise NotImplementedError

    def emit(self, out: ChunkOut) -> None:
        """Called in the calling thread, in file order, for each chunk's output."""


class TransformSink(PointSink):
    """Rows through a vectorised ``transform``, rewritten in place (process_points).

    ``transform(values (n, k)) -> (n, m) array | RowResult``; rows a RowResult
    marks invalid are an error (or skipped with ``skip_invalid``), its warnings
    are reported.
    """

    def __init__(self, transform: Callable):
        self.transform = transform
        self.layout: Layout | None = None
        self._steps: AffineSteps | None = None

    def start(self, layout: Layout) -> None:
        self.layout = layout
        if isinstance(self.transform, PointMap):
            self._steps = self.transform.affine_steps(layout.k)

    def affine_steps(self) -> AffineSteps | None:
        return self._steps

    def chunk(self, rows: ChunkRows) -> ChunkOut:
        if len(rows.values) == 0:   # only passthrough lines: no transform call
            return ChunkOut(rows.rewrite(np.empty((0, 0))), 0, rows.events, [], rows.path)
        vals, keep, events, warn_lines, notices = self.apply(rows.values, rows.lines)
        data = rows.rewrite(vals, None if keep.all() else keep)
        return ChunkOut(data, int(keep.sum()), rows.events + events, warn_lines,
                        rows.path, notices=notices)

    def apply(self, values: np.ndarray, lines: np.ndarray):
        """Run the transform: ``(out (n, m), keep mask, events, warn_lines, notices)``."""
        lay = self.layout
        n = len(values)
        res = self.transform(values)
        invalid, reason, warnings, notes = None, "invalid row", (), ()
        if isinstance(res, RowResult):
            invalid, reason, warnings = res.invalid, res.invalid_reason, res.warnings
            notes = res.notices
            res = res.values
        vals = np.asarray(res, dtype=np.float64)
        if vals.ndim == 1:
            vals = vals[:, None]
        if vals.ndim != 2 or vals.shape[0] != n:
            raise ValueError(f"transform returned shape {vals.shape} for {n} rows")
        m = vals.shape[1]
        lay.pieces(m)   # the checks of m every path makes
        keep = np.ones(n, bool)
        events = []
        if invalid is not None:
            bad = np.flatnonzero(np.asarray(invalid, bool))
            if len(bad):
                def why(i):
                    return reason if isinstance(reason, str) else str(reason[i])
                # raises on the first bad row unless skip_invalid
                events = [lay.fail(why(i), int(lines[i])) for i in bad.tolist()]
                keep[bad] = False
        warn_lines = []
        for mask, why_warn in warnings:
            w = np.asarray(mask, bool) & keep
            warn_lines.extend((ln, why_warn) for ln in lines[w].tolist())
        warn_lines.sort(key=lambda item: item[0])
        notices = []
        for mask, why_note in notes:
            w = np.flatnonzero(np.asarray(mask, bool) & keep)
            if len(w):
                notices.append((why_note, int(lines[w[0]]), len(w)))
        return vals, keep, events, warn_lines, notices
