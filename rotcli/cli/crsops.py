"""The CLI side of PROJ operations: ``--allow-ballpark``, ``--show-operation``, area-of-use notices.

The geodesy layer judges each CRS pair (:mod:`rotcli.geodesy.operations`) and
raises neutral errors; here they get the option names, and the reports go to
the job's ``report`` (stderr, or collected in a worker process) once per
operation (chunks are moved in worker threads, so the reporter is thread-safe).
"""

from __future__ import annotations

import threading

from rotcli.errors import DataError

__all__ = ["OperationReporter", "with_ballpark_hint", "area_notices"]


class OperationReporter:
    """Called with every Operation used; reports each distinct one once.

    ``show`` (``--show-operation``): ``operation: 'A' -> 'B': 'NAME' (accuracy 1 m)``.
    An operation that is not the best (accepted by ``--allow-ballpark``) always
    draws ``warning: 'A' -> 'B': using ... instead of the best ...``.  ``report``
    receives the lines (the CLI prefixes ``rotcli: ``); None drops them.
    """

    def __init__(self, *, show: bool, report=None):
        self.show = show
        self.report = report
        self._seen: set = set()
        self._lock = threading.Lock()

    def __call__(self, op) -> None:
        key = (op.source, op.target, op.name, op.best)
        with self._lock:
            if key in self._seen or self.report is None:
                return
            self._seen.add(key)
        if self.show:
            self.report(f"operation: {op.source!r} -> {op.target!r}: {op.describe()}")
        if not op.best:
            grids = ", ".join(op.missing_grids) or "an unavailable resource"
            self.report(f"warning: {op.source!r} -> {op.target!r}: using {op.describe()} "
                        f"instead of the best operation {op.describe_best()}, which needs "
                        f"{grids} (--allow-ballpark)")


def with_ballpark_hint(move):
    """``move`` whose neutral "best operation not available" error names --allow-ballpark."""
    from rotcli.geodesy import OperationNotBestError

    def run(values):
        try:
            return move(values)
        except OperationNotBestError as err:
            raise DataError(f"{err.message}; or accept the fallback with --allow-ballpark",
                            source=err.source, line=err.line) from None
    return run


def area_notices(crs_roles):
    """A function ``lonlat -> RowResult.notices`` for positions outside areas of use.

    ``crs_roles``: ``(pyproj.CRS, "--from-crs")`` pairs; the bounds are looked up
    once here.  No notice for a CRS without an area of use, nor for ``lonlat``
    None (a CRS without a geodetic datum).
    """
    from rotcli.geodesy import area_bounds, bounds_text, outside_area

    checks = []
    for crs, role in crs_roles:
        bounds = area_bounds(crs)
        if bounds is not None:
            checks.append((bounds, f"outside the area of use of {role} {crs.name!r} "
                                   f"({bounds_text(bounds)}): coordinates of another CRS, "
                                   "or x and y swapped?"))

    def notices(lonlat) -> list:
        if lonlat is None:
            return []
        return [(outside_area(lonlat, bounds), reason) for bounds, reason in checks]
    return notices
