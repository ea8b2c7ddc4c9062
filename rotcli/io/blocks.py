"""One big point file as independent blocks of whole lines (for a cluster), same bytes.

Conventions
-----------
- :func:`plan_blocks` reads the prologue once (BOM, comments, header: the
  :class:`~rotcli.io.layout.Layout`, exactly as the engine decides it) and
  cuts the rest of the file at the first line end after every
  :data:`BLOCK_SIZE` bytes (64 MiB).  No data is read apart from the prologue
  and the few bytes up to each cut.
- :func:`count_lines` gives each block's line count, so that each block knows
  the number of its first line (error messages name the same lines as a
  local run).
- :func:`run_block` transforms one block with the engine's own paths and
  :class:`~rotcli.io.sink.TransformSink`, in chunks of the engine's size; the
  bytes are those the engine writes for those lines (its paths give the same
  bytes whatever the chunking).
- :func:`write_blocks` writes the head and the blocks in order and reports
  as the engine does: the first :data:`~rotcli.io.WARN_LIMIT` warned rows
  one by one then a count per reason, each notice once with its first line
  and count, skipped rows as they come.

Glossary
--------
block
    ``(start, end)`` byte offsets of whole lines of the file.
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable, Iterable, Sequence

from rotcli.errors import DataError
from rotcli.io.chunking import CHUNK_SIZE, chunks, engine_paths, run_chunk
from rotcli.io.layout import Layout, Reader, read_prologue
from rotcli.io.records import (DEFAULT_COLUMNS, ColumnEdit, PointFileOptions,
                               open_source)
from rotcli.io.sink import TransformSink
from rotcli.io.tally import ReportTally
from rotcli.record import field, record

__all__ = ["BLOCK_SIZE", "BlockPlan", "BlockOut", "plan_blocks", "count_lines", "run_block",
           "write_blocks"]

BLOCK_SIZE = 64 << 20
_PIECE = 1 << 16


@record(frozen=True)
class BlockPlan:
    """The layout, the head bytes and the blocks of one file."""

    source: str
    layout: Layout
    head: bytes
    first_line: int                           #: line number of the first block's first line
    blocks: tuple[tuple[int, int], ...]


@record
class BlockOut:
    """What :func:`run_block` made of one block."""

    data: bytes
    rows: int
    events: list = field(default_factory=list)       #: (line, message): skipped rows
    warn_lines: list = field(default_factory=list)   #: (line, reason)
    notices: list = field(default_factory=list)      #: (reason, first line, count)

    @property
    def skipped(self) -> int:
        return len(self.events)


def plan_blocks(path, options: PointFileOptions = PointFileOptions(), *,
                edit: ColumnEdit = ColumnEdit(),
                default_columns: Sequence[Sequence[str]] = DEFAULT_COLUMNS,
                dims: Sequence[int] = (3,), block_size: int = BLOCK_SIZE) -> BlockPlan | None:
    """Sniff the layout once and cut the file into blocks; None when the file has no
    data line to transform (the caller then runs it as one job).

    Examples
    --------
    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "p.csv")
    >>> _ = open(p, "wb").write(b"x,y,z\\n1,2,3\\n4,5,6\\n7,8,9\\n")
    >>> plan = plan_blocks(p, block_size=7)
    >>> plan.head, plan.first_line, plan.blocks
    (b'x,y,z\\n', 2, ((6, 18), (18, 24)))
    """
    name, fh, _ = open_source(os.fspath(path))
    with fh:
        pro = read_prologue(Reader(fh), name, options, edit, default_columns=default_columns,
                            dims=dims)
        if pro.layout is None:
            return None
        size = os.fstat(fh.fileno()).st_size
        blocks, pos = [], pro.consumed
        while pos < size:
            end = min(pos + max(int(block_size), 1), size)
            fh.seek(end)
            while end < size:   # to the end of the line the cut falls in
                piece = fh.read(_PIECE)
                if not piece:
                    break
                nl = piece.find(b"\n")
                if nl >= 0:
                    end += nl + 1
                    break
                end += len(piece)
            end = min(end, size)
            blocks.append((pos, end))
            pos = end
    return BlockPlan(name, pro.layout, pro.head, pro.lineno, tuple(blocks))


def _read(path: str, start: int, end: int) -> bytes:
    with open(path, "rb") as fh:
        fh.seek(start)
        data = fh.read(end - start)
    if len(data) != end - start:
        raise DataError("the file changed while it was being read", source=path)
    return data


def count_lines(path: str, start: int, end: int) -> int:
    """Number of line ends in ``[start, end)`` of the file.

    Examples
    --------
    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "p.csv")
    >>> _ = open(p, "wb").write(b"a\\nb\\nc")
    >>> count_lines(p, 0, 5)
    2
    """
    return _read(path, start, end).count(b"\n")


def run_block(path: str, start: int, end: int, first_line: int, layout: Layout,
              transform: Callable) -> BlockOut:
    """Transform the lines of one block (``first_line`` is the number of its first line).

    Raises DataError on the first bad row, as the engine does (unless
    ``skip_invalid``).
    """
    data = _read(path, start, end)
    sink = TransformSink(transform)
    sink.start(layout)
    paths = engine_paths(layout, steps=sink.affine_steps())
    out = BlockOut(b"", 0)
    pieces = []
    for chunk, line in chunks(Reader(io.BytesIO(data)), b"", CHUNK_SIZE, first_line=first_line,
                              numbered=True):
        res = run_chunk(paths, sink, chunk, line)
        pieces.append(bytes(res.data))
        out.rows += res.rows
        out.events.extend(res.events)
        out.warn_lines.extend(res.warn_lines)
        out.notices.extend(res.notices)
    out.data = b"".join(pieces)
    return out


def write_blocks(plan: BlockPlan, outs: Iterable[BlockOut], fh,
                 report: Callable[[str], None] = lambda msg: None) -> tuple[int, int]:
    """Write ``plan.head`` and each block's output (in order) to ``fh``; returns (rows, skipped)."""
    rows = skipped = 0
    tally = ReportTally(plan.source)
    fh.write(plan.head)
    for out in outs:
        messages = tally.chunk_messages(out.events, out.warn_lines, out.notices)
        fh.write(out.data)
        for msg in messages:
            report(msg)
        rows += out.rows
        skipped += out.skipped
    for msg in tally.final_messages():
        report(msg)
    return rows, skipped
