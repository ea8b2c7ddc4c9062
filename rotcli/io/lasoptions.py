"""What routes a file to LAS/LAZ and configures it, without the LAS machinery itself.

The CLI needs these for every point file it runs (is it LAS?, the
:class:`LasOptions` of the job), while :mod:`rotcli.io.las` (the streamed
reader and writer, laspy) is only imported for a LAS/LAZ file: a CSV run stays
as cheap to start as it can.  :mod:`rotcli.io.las` re-exports every name here.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from rotcli.record import record

__all__ = ["LAS_SUFFIXES", "CHUNK_POINTS", "LasOptions", "is_las_path"]

LAS_SUFFIXES = (".las", ".laz")
#: Points per chunk: ~9 MB of point records (format 3), ~6 MB per float64 (n, 3) array.
CHUNK_POINTS = 1 << 18


@record(frozen=True)
class LasOptions:
    """How a LAS/LAZ file is re-quantised.

    Examples
    --------
    >>> LasOptions(scale=(0.01, 0.01, 0.01)).scale
    (0.01, 0.01, 0.01)
    """

    scale: Sequence[float] | None = None    # None: the input header's scales
    offset: Sequence[float] | None = None   # None: the header's, or re-chosen (see rotcli.io.las)
    skip_invalid: bool = False               # drop points the transform flags invalid
    chunk_points: int = CHUNK_POINTS


def is_las_path(path) -> bool:
    """True for a path ending in ``.las`` or ``.laz`` (any case).

    Examples
    --------
    >>> is_las_path("tile.LAZ"), is_las_path("pts.csv"), is_las_path("-")
    (True, False, False)
    """
    return isinstance(path, (str, os.PathLike)) and os.fspath(path).lower().endswith(LAS_SUFFIXES)
