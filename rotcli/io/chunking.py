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

from rotcli.io.compiled import CompiledPath, engine_name
from rotcli.io.layout import MAX_LINE, Layout, Reader, line_too_long
from rotcli.io.reference import ReferencePath
from rotcli.io.vectorized import NumpyPath

__all__ = ["CHUNK_SIZE", "chunks", "engine_paths"]

CHUNK_SIZE = 1 << 20  # 1 MiB: measured fastest with two workers (bench_engine.py)


def chunks(reader: Reader, buf: bytes, size: int = CHUNK_SIZE, *, first_line: int = 1,
           source: str | None = None, max_line: int | None = None):
    """Cut ``buf`` plus the rest of ``reader`` into chunks of whole lines.

    A last line without a newline is a chunk of its own; a line longer than
    ``size`` makes a longer chunk, read in geometrically growing steps (linear
    time); a line longer than ``max_line`` (default :data:`MAX_LINE`, 64 MiB)
    is a DataError naming it (``first_line`` is the number of ``buf``'s first line).

    Examples
    --------
    >>> import io
    >>> list(chunks(Reader(io.BytesIO(b"c\\nd")), b"a\\nb\\n", 4))
    [b'a\\nb\\n', b'c\\n', b'd']
    """
    limit = MAX_LINE if max_line is None else max_line
    line = first_line
    want = size
    while True:
        if len(buf) < want and not reader.eof:
            parts, have = [buf], len(buf)
            while have < want and not reader.eof:
                data = reader.read(want - have)
                parts.append(data)
                have += len(data)
            buf = b"".join(parts)   # one copy per growth step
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
            if len(buf) > limit:
                raise line_too_long(source, line, limit)
            if reader.eof:
                yield buf
                return
            want = min(max(2 * len(buf), len(buf) + size), limit + 1)
            continue
        want = size
        chunk = buf[:cut]
        line += chunk.count(b"\n")
        yield chunk
        buf = buf[cut:]


def engine_paths(layout: Layout, path: str = "auto") -> list:
    """The paths tried on each chunk, fastest first; the reference path is last.

    ``path``: ``"auto"`` (the compiled path when :func:`engine_name` is
    ``"compiled"``), ``"numpy"`` (no compiled path) or ``"slow"`` (reference only).
    """
    paths = []
    if path == "auto" and engine_name() == "compiled":
        paths.append(CompiledPath(layout))
    if path != "slow":
        paths.append(NumpyPath(layout))
    return paths + [ReferencePath(layout)]
