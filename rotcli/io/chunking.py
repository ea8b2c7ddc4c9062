"""Chunks of whole lines and the paths that parse them: the two pieces of the
engine that a runner of its own (:mod:`rotcli.io.blocks`, the cluster's 64 MiB
blocks) needs besides the layout and the sink.

Glossary
--------
chunk
    ``bytes`` of whole lines (the last line of a file may lack its newline).
path
    An object with ``name`` and ``parse(chunk, first_line) -> ChunkRows | None``;
    :func:`engine_paths` lists them fastest first, the reference path last.
"""

from __future__ import annotations

from rotcli.io.compiled import AffinePath, CompiledPath, engine_name, kernel_module
from rotcli.io.layout import MAX_LINE, Layout, Reader, line_too_long
from rotcli.io.reference import ReferencePath
from rotcli.io.sink import ChunkOut, PointSink
from rotcli.io.vectorized import NumpyPath
from rotcli.math.steps import AffineSteps

__all__ = ["CHUNK_SIZE", "chunks", "count_lines", "engine_paths", "run_chunk"]

_kernel = kernel_module()
CHUNK_SIZE = 1 << 20  # 1 MiB: measured fastest with two workers (bench_engine.py)


def count_lines(data) -> int:
    """The newlines in ``data`` (the kernel's word-at-a-time count when it is built;
    ``bytes.count`` is a byte loop).

    Examples
    --------
    >>> count_lines(b"a\\nb\\n\\nc")
    3
    """
    if _kernel is not None:
        return _kernel.count_lines(data)
    return data.count(b"\n")


def chunks(reader: Reader, buf: bytes, size: int = CHUNK_SIZE, *, first_line: int = 1,
           source: str | None = None, max_line: int | None = None, numbered: bool = False):
    """Cut ``buf`` plus the rest of ``reader`` into chunks of whole lines.

    A last line without a newline is a chunk of its own; a line longer than
    ``size`` makes a longer chunk, read in geometrically growing steps (linear
    time); a line longer than ``max_line`` (default :data:`MAX_LINE`, 64 MiB)
    is a DataError naming it (``first_line`` is the number of ``buf``'s first line).
    ``numbered``: yield ``(chunk, number of its first line)`` pairs (each chunk's
    lines are counted once, here).

    Examples
    --------
    >>> import io
    >>> list(chunks(Reader(io.BytesIO(b"c\\nd")), b"a\\nb\\n", 4))
    [b'a\\nb\\n', b'c\\n', b'd']
    >>> list(chunks(Reader(io.BytesIO(b"c\\nd")), b"a\\nb\\n", 4, numbered=True))
    [(b'a\\nb\\n', 1), (b'c\\n', 3), (b'd', 4)]
    """
    limit = MAX_LINE if max_line is None else max_line
    line = first_line

    def item(chunk):
        nonlocal line
        first = line
        line += count_lines(chunk)
        return (chunk, first) if numbered else chunk

    want = size
    while True:
        if len(buf) < want and not reader.eof:
            parts, have = [buf], len(buf)
            while have < want and not reader.eof:
                data = reader.read(want - have)
                parts.append(data)
                have += len(data)
            last = parts[-1]
            end = last.rfind(b"\n") + 1
            if want == size and end and not reader.eof:
                # the common case, the chunk ends in the last read: its bytes copied
                # once (not joined and then sliced); the partial line is kept
                parts[-1] = memoryview(last)[:end]
                chunk = b"".join(parts)
                buf = last[end:]
                yield item(chunk)
                continue
            buf = b"".join(parts)   # one copy per growth step
        if not buf:
            return
        cut = buf.rfind(b"\n", 0, max(want, size)) + 1
        if cut == 0:
            cut = buf.rfind(b"\n") + 1
        if reader.eof and len(buf) <= size:
            if cut:
                yield item(buf[:cut] if cut < len(buf) else buf)
            if cut < len(buf):
                yield item(buf[cut:])   # last line without a newline: its own (reference-path) chunk
            return
        if cut == 0:   # a line longer than the chunk
            if len(buf) > limit:
                raise line_too_long(source, line, limit)
            if reader.eof:
                yield item(buf)
                return
            want = min(max(2 * len(buf), len(buf) + size), limit + 1)
            continue
        want = size
        yield item(buf[:cut])
        buf = buf[cut:]


def engine_paths(layout: Layout, path: str = "auto", steps: AffineSteps | None = None) -> list:
    """The paths tried on each chunk, fastest first; the reference path is last.

    ``path``: ``"auto"`` (the compiled paths when :func:`engine_name` is
    ``"compiled"``), ``"numpy"`` (no compiled path) or ``"slow"`` (reference only).
    With the sink's ``steps`` (:meth:`~rotcli.io.sink.PointSink.affine_steps`) the
    kernel's one-pass :class:`~rotcli.io.compiled.AffinePath` comes first: it
    returns a finished ``ChunkOut`` instead of rows for the sink.
    """
    paths = []
    if path == "auto" and engine_name() == "compiled":
        if steps is not None:
            paths.append(AffinePath(layout, steps))
        paths.append(CompiledPath(layout))
    if path != "slow":
        paths.append(NumpyPath(layout))
    return paths + [ReferencePath(layout)]


def run_chunk(paths, sink: PointSink, data, first_line: int) -> ChunkOut:
    """One chunk through the first of ``paths`` that takes it, then ``sink``
    (unless that path did the sink's work itself and gave a ``ChunkOut``)."""
    for path in paths:
        rows = path.parse(data, first_line)
        if isinstance(rows, ChunkOut):   # AffinePath: already the sink's output
            return rows
        if rows is not None:
            return sink.chunk(rows)
    raise AssertionError("the reference path takes every chunk")
