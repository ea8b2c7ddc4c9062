"""The compiled path: chunks split, parsed and rebuilt by the C kernel (``rotcli.io._kernel``).

Conventions
-----------
- The kernel is built by ``pip install`` when a C compiler is present; without
  it the numpy engine serves.  :func:`engine_name` says which engine is in
  use: ``"compiled"`` or ``"numpy"``.  The environment variable
  ``ROTCLI_ENGINE=numpy`` forces the numpy engine (``compiled`` or ``auto``,
  the default, use the kernel when it is there).
- The kernel releases the GIL while it works, so chunks run on threads in
  parallel; no worker processes are needed.
- It takes a chunk without quotes whose data lines all have the needed fields
  and whose coordinate fields are number text (spaces around a number are
  fine, and kept); anything else it declines and the numpy or reference path
  takes the chunk.  Results are identical on every path: numbers read equal
  ``float()``, texts written equal ``repr`` / ``'%.Nf'`` (never a negative
  zero), edits follow the layout's :class:`~rotcli.io.plan.EditPlan`.
"""

from __future__ import annotations

import os

import numpy as np

from rotcli.io.layout import Layout
from rotcli.io.plan import LINE_END, LINE_START, SRC, cut
from rotcli.io.sink import ChunkOut, ChunkRows
from rotcli.math.steps import AffineSteps

try:
    from rotcli.io import _kernel
except ImportError:   # not built (no C compiler at install time)
    _kernel = None

__all__ = ["AffinePath", "CompiledPath", "CompiledRows", "engine_name", "kernel_available",
           "kernel_module"]


def kernel_available() -> bool:
    """True when the C kernel was built and imports.

    Examples
    --------
    >>> isinstance(kernel_available(), bool)
    True
    """
    return _kernel is not None


def engine_name() -> str:
    """The engine in use: ``"compiled"`` (the C kernel) or ``"numpy"``.

    Examples
    --------
    >>> engine_name() in ("compiled", "numpy")
    True
    """
    wanted = os.environ.get("ROTCLI_ENGINE", "auto").strip().lower()
    if wanted == "numpy" or _kernel is None:
        return "numpy"
    return "compiled"


def kernel_module():
    """The kernel module when :func:`engine_name` is ``"compiled"``, else None.

    Examples
    --------
    >>> (kernel_module() is None) == (engine_name() == "numpy")
    True
    """
    return _kernel if engine_name() == "compiled" else None


class CompiledRows(ChunkRows):
    """Rows of a chunk read by the kernel: ``bounds`` (n, 2 + len(cuts)) int64 holds
    each row's start, its end after the terminator, then the requested cuts."""

    path = "compiled"

    def __init__(self, compiled: CompiledPath, data: bytes, values, lines, bounds):
        self.compiled, self.data = compiled, data
        self.values, self.lines, self.bounds = values, lines, bounds
        self.events = []

    def field_texts(self, j: int) -> list[bytes]:
        idx = self.compiled.index
        a = self.bounds[:, idx[cut(j, 0)]].tolist()
        b = self.bounds[:, idx[cut(j, 1)]].tolist()
        d = self.data
        return [d[s:e] for s, e in zip(a, b)]

    def rewrite(self, new, keep=None):
        if len(self.values) == 0:
            return self.data
        c = self.compiled
        lay = c.layout
        new = np.ascontiguousarray(new, dtype=np.float64)
        m = new.shape[1]
        keep_b = b"" if keep is None else np.ascontiguousarray(keep, dtype=np.uint8).tobytes()
        prec = lay.options.precision
        return _kernel.assemble(self.data, self.bounds, self.bounds.shape[1], new, m, keep_b,
                                c.pieces(m), -1 if prec is None else int(prec),
                                int(lay.options.decimal_comma), lay.sep[0])


class CompiledPath:
    """The kernel's split and parse of a chunk; declines (None) what it cannot take."""

    name = "compiled"

    def __init__(self, layout: Layout):
        self.layout = layout
        plan = layout.plan
        wanted = set(plan.cuts(len(layout.edited) if layout.edit.mode == "inplace" else 1))
        for j in list(layout.columns) + [j for j, _ in layout.extra]:
            wanted |= {cut(j, 0), cut(j, 1)}
        self.cuts = sorted(wanted)
        self.index = {LINE_START: 0, LINE_END: 1}
        self.index.update({c: 2 + i for i, c in enumerate(self.cuts)})
        self._cuts = np.array(self.cuts, np.int32)
        self._columns = np.array(layout.columns, np.int32)
        self._pieces: dict[int, np.ndarray] = {}

    def pieces(self, m: int) -> np.ndarray:
        """The plan's pieces for ``m`` values as the kernel's int32 (kind, a, b) triples."""
        got = self._pieces.get(m)
        if got is None:
            idx = self.index
            got = np.array([(p.kind, idx[p.a], idx[p.b]) if p.kind == SRC else (p.kind, p.a, 0)
                            for p in self.layout.plan.pieces(m)], np.int32)
            self._pieces[m] = got
        return got

    def parse(self, data: bytes, first_line: int) -> CompiledRows | None:
        lay = self.layout
        nmax = data.count(b"\n")
        values = np.empty((nmax, lay.k))
        lines = np.empty(nmax, np.int64)
        bounds = np.empty((nmax, 2 + len(self.cuts)), np.int64)
        delim = -1 if lay.delimiter is None else lay.delimiter[0]
        most = lay.max_fields
        n = _kernel.parse(data, delim, int(lay.options.decimal_comma), self._columns, lay.need,
                          -1 if most is None else int(most), self._cuts, values, lines, bounds)
        if n < 0:
            return None
        return CompiledRows(self, data, values[:n], lines[:n] + first_line, bounds[:n])


class AffinePath:
    """The kernel's one pass for an affine map (:class:`~rotcli.math.steps.AffineSteps`):
    split, parse, map and rebuild a chunk without numpy arrays in between.

    ``parse`` returns the finished :class:`~rotcli.io.sink.ChunkOut` (the sink's
    work done here, in the steps' arithmetic order), or None when the kernel
    declines the chunk (then the two-step paths take it).
    """

    name = "affine"

    def __init__(self, layout: Layout, steps: AffineSteps):
        if steps.k != layout.k:
            raise ValueError(f"steps for {steps.k} coordinates, layout has {layout.k}")
        self.layout, self.steps = layout, steps
        pieces = layout.pieces(steps.m)
        self._pieces = np.array([(p.kind, p.a, p.b) for p in pieces], np.int32)
        fields = [c >> 2 for p in pieces if p.kind == SRC for c in (p.a, p.b) if c >= 0]
        self._need = max([layout.need] + fields)
        self._columns = np.array(layout.columns, np.int32)
        self._matrix = np.ascontiguousarray(steps.matrix, np.float64)
        self._pre = b"" if steps.pre is None else np.ascontiguousarray(steps.pre).tobytes()
        self._post = b"" if steps.post is None else np.ascontiguousarray(steps.post).tobytes()

    def parse(self, data: bytes, first_line: int) -> ChunkOut | None:
        lay, st = self.layout, self.steps
        delim = -1 if lay.delimiter is None else lay.delimiter[0]
        most = lay.max_fields
        prec = lay.options.precision
        got = _kernel.affine(data, delim, int(lay.options.decimal_comma), self._columns,
                             self._need, -1 if most is None else int(most), self._pieces,
                             self._matrix, st.m, self._pre, st.scale, int(st.divide), self._post,
                             -1 if prec is None else int(prec), lay.sep[0])
        if got is None:
            return None
        out, rows = got
        return ChunkOut(out, rows, [], [], self.name)
