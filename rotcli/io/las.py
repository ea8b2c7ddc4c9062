"""LAS/LAZ point clouds through a vectorised transform, streamed (laspy, extra ``rotcli[las]``).

Conventions
-----------
- Points are read with laspy's chunk iterator and written with its chunked
  :class:`laspy.LasWriter` (:data:`CHUNK_POINTS` per chunk), so memory does not
  grow with the file.  The output appears only complete (:func:`atomic_output`).
- Coordinates are computed in float64 from the scaled integers
  (``x = X·scale + offset``), transformed, and re-quantised:
  ``X' = round((x' − offset') / scale')``.  ``scale'`` is the header's scale
  unless :attr:`LasOptions.scale` is given.  ``offset'`` is, in this order of
  preference: :attr:`LasOptions.offset`; the header's offset when every output
  point fits the signed 32-bit integers with it; else an offset chosen from the
  output bounds (their centre, rounded to a multiple of ``10⁶·scale``).
- Output bounds: first estimated from the transformed corners of the input
  header's bounding box (exact for an affine transform, ``transform``, if the
  header's bounds are right).  If a point then does not fit, the attempt is
  discarded and, unless the offset was given, the exact bounds are measured by
  a first pass over the file and the file is written again.  Only when no offset
  fits (the output spans more than 2³²·scale) is it an error naming the point;
  an integer never wraps around.
- Everything else is kept: every other dimension (raw bytes), the point
  format, extra bytes, VLRs and EVLRs, the LAS version.  The header's bounds,
  point counts and (for LAS 1.5) GPS-time range are recomputed by laspy.
  ``header_edit(header)`` may change the records of the output header (the
  geodesy layer updates or drops the CRS records there).
- The largest quantisation error, ``max |X'·scale' + offset' − x'|`` over all
  axes and points, is measured and returned.

Glossary
--------
chunk
    Up to :data:`CHUNK_POINTS` consecutive points (laspy ScaleAwarePointRecord).
point number
    1-based position of a point in the file, used in error messages.
"""

from __future__ import annotations

import copy
import os
import struct
from collections.abc import Callable

import numpy as np

from rotcli.errors import DataError
from rotcli.io.atomic import atomic_output, check_not_input
from rotcli.io.lasoptions import CHUNK_POINTS, LAS_SUFFIXES, LasOptions, is_las_path
from rotcli.io.quantize import I32, choose_offset, estimated_offsets
from rotcli.record import record

__all__ = ["LAS_SUFFIXES", "CHUNK_POINTS", "INSTALL_HINT", "LasOptions", "LasSummary",
           "is_las_path", "require_laspy", "read_header", "process_las"]

INSTALL_HINT = "LAS/LAZ files need laspy with the lazrs backend: pip install 'rotcli[las]'"


@record
class LasSummary:
    """What :func:`process_las` did.

    Examples
    --------
    >>> LasSummary(points=3, skipped=0, max_error=0.0005, scales=(0.001,) * 3,
    ...            offsets=(0.0,) * 3, offset_changed=False).points
    3
    """

    points: int
    skipped: int
    max_error: float
    scales: tuple[float, float, float]
    offsets: tuple[float, float, float]
    offset_changed: bool


class _Overflow(Exception):
    """A point does not fit the 32-bit integers with the offset tried."""

    def __init__(self, number: int, axis: int, value: float):
        super().__init__(number, axis, value)
        self.number, self.axis, self.value = number, axis, value


def require_laspy():
    """Import laspy (and check that a LAZ backend is there), or raise DataError saying what
    to install.

    Examples
    --------
    >>> require_laspy().__name__
    'laspy'
    """
    try:
        import laspy
    except ImportError:
        raise DataError(INSTALL_HINT) from None
    if not laspy.LazBackend.detect_available():
        raise DataError(INSTALL_HINT)
    return laspy


def _read_errors():
    """The exceptions laspy and lazrs raise on a corrupt or truncated file."""
    laspy = require_laspy()
    errors = [laspy.errors.LaspyException, ValueError, EOFError, struct.error, OSError]
    try:
        import lazrs
        errors.append(lazrs.LazrsError)
    except ImportError:
        pass
    return tuple(errors)


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


class _Job:
    """One run of :func:`process_las` (kept in one object so that a retry reuses it)."""

    def __init__(self, name, transform, options, header_edit, report, progress):
        self.name = self.path = name
        self.transform = transform
        self.opt = options
        self.header_edit = header_edit
        self.report = report
        self.progress = progress
        self.errors = _read_errors()
        self.laspy = require_laspy()
        # reported after the pass that writes (not the measuring one, nor a failed attempt)
        self.notices: dict[str, list[int]] = {}   # reason -> [first point, count]
        self.skips: list[str] = []

    def fail(self, message: str, number: int | None = None) -> DataError:
        where = f"point {number}: " if number is not None else ""
        return DataError(where + message, source=self.name)

    # -------------------------------------------------------------- reading
    def chunks(self):
        """Yield (first point number, points, float64 (n, 3) coordinates) of every chunk."""
        try:
            with open(self.path, "rb") as fh, self.laspy.LasReader(fh, closefd=False) as reader:
                header = reader.header
                expected = header.point_count
                scales, offsets = np.asarray(header.scales), np.asarray(header.offsets)
                done = 0
                for points in reader.chunk_iterator(self.opt.chunk_points):
                    raw = np.stack([points.X, points.Y, points.Z], axis=1).astype(np.float64)
                    yield done + 1, points, raw * scales + offsets
                    done += len(points)
                    if self.progress is not None:
                        self.progress(done, expected)
        except DataError:
            raise
        except self.errors as err:
            raise self.fail(f"not a readable LAS/LAZ file: {_one_line(err)}") from None
        if done != expected:
            raise self.fail(f"truncated: the header announces {expected} points, "
                            f"the file holds {done}")

    def header(self):
        try:
            with open(self.path, "rb") as fh, self.laspy.LasReader(fh, closefd=False) as reader:
                return reader.header
        except self.errors as err:
            raise self.fail(f"not a readable LAS/LAZ file: {_one_line(err)}") from None

    def apply(self, first: int, xyz: np.ndarray):
        """(values, keep mask or None, skipped count) for one chunk."""
        from rotcli.io.records import RowResult   # the result type of CSV transforms too

        res = self.transform(xyz)
        invalid = None
        reason = "invalid point"
        if isinstance(res, RowResult):
            invalid, reason = res.invalid, res.invalid_reason
            for mask, why in list(res.warnings) + list(res.notices):   # once per file
                hits = np.flatnonzero(np.asarray(mask, bool))
                if len(hits):
                    seen = self.notices.setdefault(why, [first + int(hits[0]), 0])
                    seen[1] += len(hits)
            res = res.values
        out = np.asarray(res, dtype=np.float64)
        if out.shape != xyz.shape:
            raise ValueError(f"transform returned shape {out.shape} for {xyz.shape}")
        bad = ~np.all(np.isfinite(out), axis=1)
        if invalid is not None:
            bad |= np.asarray(invalid, bool)
        if not bad.any():
            return out, None, 0
        idx = np.flatnonzero(bad)
        why = reason if isinstance(reason, str) else str(reason[idx[0]])
        if not self.opt.skip_invalid:
            raise self.fail(why, first + int(idx[0]))
        for i in idx.tolist():
            r = reason if isinstance(reason, str) else str(reason[i])
            self.skips.append(f"skipped: {self.name}: point {first + i}: {r}")
        return out, ~bad, len(idx)

    # -------------------------------------------------------------- passes
    def bounds(self):
        """Exact output bounds and the numbers of the points at them: a first pass."""
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        at_lo, at_hi = [0, 0, 0], [0, 0, 0]
        for first, _points, xyz in self.chunks():
            out, keep, _ = self.apply(first, xyz)
            numbers = np.arange(first, first + len(out))
            if keep is not None:
                out, numbers = out[keep], numbers[keep]
            if not len(out):
                continue
            imin, imax = out.argmin(axis=0), out.argmax(axis=0)
            for ax in range(3):
                if out[imin[ax], ax] < lo[ax]:
                    lo[ax], at_lo[ax] = out[imin[ax], ax], int(numbers[imin[ax]])
                if out[imax[ax], ax] > hi[ax]:
                    hi[ax], at_hi[ax] = out[imax[ax], ax], int(numbers[imax[ax]])
        return lo, hi, at_lo, at_hi

    def write(self, output, header, scales, offsets, compress: bool) -> LasSummary:
        """One attempt: raises _Overflow on the first point that does not fit."""
        out_header = copy.deepcopy(header)
        out_header.scales = scales
        out_header.offsets = offsets
        if self.header_edit is not None:
            self.header_edit(out_header)
        evlrs = out_header.evlrs
        points = skipped = 0
        max_error = 0.0
        with atomic_output(output) as fh:
            try:
                writer = self.laspy.LasWriter(fh, out_header, do_compress=compress, closefd=False)
            except self.laspy.errors.LaspyException as err:
                raise self.fail(f"cannot write LAS: {_one_line(err)}") from None
            for first, record, xyz in self.chunks():
                out, keep, nskip = self.apply(first, xyz)
                if keep is not None:
                    record, out = record[keep], out[keep]
                    skipped += nskip
                q = np.round((out - offsets) / scales)
                over = (q < I32[0]) | (q > I32[1])
                if over.any():
                    row, axis = np.argwhere(over)[0]
                    numbers = np.arange(first, first + len(xyz))
                    if keep is not None:
                        numbers = numbers[keep]
                    raise _Overflow(int(numbers[row]), int(axis), float(out[row, axis]))
                if len(q):
                    max_error = max(max_error, float(np.max(np.abs(q * scales + offsets - out))))
                ints = q.astype(np.int32)
                record.X, record.Y, record.Z = ints[:, 0], ints[:, 1], ints[:, 2]
                record.scales, record.offsets = scales, offsets
                writer.write_points(record)
                points += len(record)
            _keep_extra_bytes_records(header, writer.header)
            if evlrs and out_header.version.minor >= 4:
                from laspy.vlrs.vlrlist import VLRList

                writer.write_evlrs(evlrs if isinstance(evlrs, VLRList) else VLRList(evlrs))
            writer.close()
        return LasSummary(points, skipped, max_error, tuple(map(float, scales)),
                          tuple(map(float, offsets)), False)


def read_header(path):
    """The laspy header of a LAS/LAZ file (DataError if it cannot be read).

    Examples
    --------
    >>> import laspy, os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "t.las")
    >>> laspy.create(point_format=6, file_version="1.4").write(p)
    >>> read_header(p).point_format.id
    6
    """
    return _Job(os.fspath(path), None, LasOptions(), None, None, None).header()


def _keep_extra_bytes_records(source_header, writer_header) -> None:
    """The extra-bytes descriptions (and their min/max) as in the input: those dimensions
    are not changed, and laspy's per-chunk statistics depend on the chunking."""
    try:
        src = source_header.vlrs.get("ExtraBytesVlr")
        dst = writer_header.vlrs.get("ExtraBytesVlr")
    except (AttributeError, KeyError):
        return
    if src and dst:
        dst[0].extra_bytes_structs = copy.deepcopy(src[0].extra_bytes_structs)


def process_las(source, output, transform: Callable, *, options: LasOptions = LasOptions(),
                header_edit: Callable | None = None, report: Callable[[str], None] = lambda m: None,
                progress: Callable[[int, int], None] | None = None) -> LasSummary:
    """Stream the points of a LAS/LAZ file through ``transform`` into another LAS/LAZ file.

    Parameters
    ----------
    source, output
        Paths; ``output`` is compressed (LAZ) when its name ends in ``.laz``.
    transform
        ``f(xyz (n, 3) float64) -> (n, 3) array | RowResult``, vectorised and
        pure; a non-finite result is an invalid point.  It is also called once
        on the 8 corners of the header's bounding box (to estimate the output
        bounds).
    options
        :class:`LasOptions`.
    header_edit
        ``f(header)`` applied to the output header before it is written.
    report
        Receives the ``skipped: …`` lines of ``options.skip_invalid``, and once per
        reason the warnings and notices of a RowResult (``warning: tile.laz:
        point 17: <reason> (N points, this the first)``).
    progress
        ``f(points done, points in the file)``.

    Raises
    ------
    DataError
        Unreadable, corrupt, truncated or empty file; an invalid point; a point
        that fits the 32-bit integers with no offset (or not with the one given).

    Examples
    --------
    >>> import laspy, numpy as np, os, tempfile
    >>> d = tempfile.mkdtemp(); src = os.path.join(d, "in.las"); dst = os.path.join(d, "out.laz")
    >>> las = laspy.create(point_format=3, file_version="1.2")
    >>> las.header.scales = [0.001] * 3
    >>> las.x, las.y, las.z = [1.0, 2.0], [3.0, 4.0], [5.0, 6.0]
    >>> las.write(src)
    >>> s = process_las(src, dst, lambda xyz: xyz + 0.0004)
    >>> s.points, round(s.max_error, 6)
    (2, 0.0004)
    >>> np.asarray(laspy.read(dst).x).tolist()
    [1.0, 2.0]
    """
    name = os.fspath(source)
    check_not_input(output, source)
    job = _Job(name, transform, options, header_edit, report, progress)
    header = job.header()
    if header.point_count == 0:
        raise job.fail("no points in the file")
    scales = np.asarray(options.scale if options.scale is not None else header.scales, float)
    if np.any(~np.isfinite(scales)) or np.any(scales <= 0):
        raise job.fail(f"the scale must be positive, got {' '.join(map(repr, scales.tolist()))}")
    compress = os.fspath(output).lower().endswith(".laz")
    fixed = options.offset is not None
    offsets = np.asarray(options.offset if fixed else estimated_offsets(header, transform,
                                                                        scales), float)
    changed = not np.array_equal(offsets, np.asarray(header.offsets, float))
    for attempt in range(2):
        try:
            job.notices.clear()
            job.skips.clear()
            summary = job.write(output, header, scales, offsets, compress)
            summary.offset_changed = changed
            for line in job.skips:
                report(line)
            for why, (number, count) in job.notices.items():
                report(f"warning: {name}: point {number}: {why} "
                       f"({count} point{'s' if count != 1 else ''}, this the first)")
            return summary
        except _Overflow as over:
            axis = "xyz"[over.axis]
            if fixed or attempt:
                raise job.fail(f"{axis} = {over.value!r} does not fit the 32-bit integers of "
                               f"LAS with scale {float(scales[over.axis])!r} and offset "
                               f"{float(offsets[over.axis])!r}", over.number) from None
            lo, hi, at_lo, at_hi = job.bounds()
            chosen = choose_offset(lo, hi, scales)
            if chosen is None:
                span = hi - lo
                ax = int(np.argmax(span / scales))
                raise job.fail(f"{'xyz'[ax]} = {float(hi[ax])!r}: the points span "
                               f"{float(span[ax])!r} (from point {at_lo[ax]} at "
                               f"{float(lo[ax])!r}), more than the 32-bit integers of LAS hold "
                               f"with scale {float(scales[ax])!r}",
                               at_hi[ax]) from None
            offsets, changed = chosen, True
    raise AssertionError("unreachable")
