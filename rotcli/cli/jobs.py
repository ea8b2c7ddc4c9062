"""One job of a point command on one file: what runs in this process, in a worker
process or on a Dask worker (:mod:`rotcli.cli.batch` fans the jobs out).

Conventions
-----------
- A command describes its work as a :class:`Recipe`, a small picklable object
  that builds its vectorised transform where it runs (:meth:`Recipe.bind`).
- :func:`run_job` runs a recipe on one point file, LAS/LAZ
  (:mod:`rotcli.io.las`) or delimited text (:mod:`rotcli.io`); errors propagate.
  :func:`job_in_worker` is the same in a worker: messages are collected and a
  bad file becomes :attr:`JobResult.error`.
- In a pool worker (:func:`worker_start`) Ctrl-C between jobs is noted and no
  further job starts; during a job the first one raises, so the atomic output
  removes its temporary file, and later ones (the parent forwards Ctrl-C too)
  cannot interrupt that clean-up.
"""

from __future__ import annotations

import os
import signal

from rotcli.cli.main import error_text
from rotcli.errors import DataError
from rotcli.record import field, record

__all__ = ["Recipe", "JobSpec", "JobResult", "is_las", "run_job", "job_in_worker",
           "worker_start"]

_INTERRUPTED = False   # in a worker process: a Ctrl-C arrived


class Recipe:
    """What a command does to the points of one file; picklable, built where it runs.

    Subclasses set the class attributes and implement :meth:`make`.
    """

    dims: tuple[int, ...] = (3,)
    default_columns = None          # None: the io layer's defaults
    edit = None                     # None: the coordinates rewritten in place (ColumnEdit())
    processes = True                # one big CSV: the engine may fork workers (not with pyproj)
    units = "m"                     # unit of the output coordinates, for LAS messages
    noun = ("row", "rows")          # what is skipped and counted, for the messages

    def run(self, spec: "JobSpec", source: str, output, *, report, progress=None,
            processes: bool = False) -> "JobResult":
        """The whole job on one file (default: a point file, :func:`run_job`)."""
        return run_job(self, spec, source, output, report=report, progress=progress,
                       processes=processes)

    def make(self):
        """The vectorised transform ``f((n, k) float64) -> (n, k) | RowResult``."""
        raise NotImplementedError

    def bind(self, report):
        """:meth:`make` for one job whose messages (not about a row) go to ``report``."""
        return self.make()

    def bind_las(self, report, header, source: str):
        """:meth:`bind` for a LAS/LAZ file, whose header (its CRS, say) may matter."""
        return self.bind(report)

    def check_columns(self, k: int, names, source: str) -> None:
        """Raise DataError when the selected columns do not suit the transform."""

    def edit_las_header(self, header) -> None:
        """Change the output LAS header's records (the CRS, say)."""


@record(frozen=True)
class JobSpec:
    """The file options shared by every job of a run."""

    csv: object                 # rotcli.io.PointFileOptions
    las: object                 # rotcli.io.lasoptions.LasOptions (rotcli.io.las.LasOptions)
    file_format: str | None = None


@record
class JobResult:
    """What one job did (sent back from a worker process)."""

    source: str
    output: str | None
    rows: int = 0
    skipped: int = 0
    max_error: float | None = None
    note: str | None = None
    reports: list = field(default_factory=list)
    error: str | None = None


def is_las(path, file_format) -> bool:
    """Whether ``path`` is read as LAS/LAZ (``--format``, else its extension)."""
    from rotcli.io.lasoptions import is_las_path   # (rotcli.io.las only for a LAS/LAZ file)

    return file_format == "las" if file_format else is_las_path(path)


def run_job(recipe: Recipe, spec: JobSpec, source: str, output, *, report, progress=None,
            processes: bool = False) -> JobResult:
    """Run ``recipe`` on one file; errors propagate (DataError, OSError)."""
    result = JobResult(source, output)
    if is_las(source, spec.file_format):
        from rotcli.io.las import process_las, read_header

        if source == "-":
            raise DataError("LAS/LAZ input must be a file, not standard input")
        if output in (None, "-"):
            raise DataError("LAS/LAZ output needs a file name (-o FILE.laz or --out-dir)",
                            source=source)
        transform = recipe.bind_las(report, read_header(source), source)
        las_progress = None
        if progress is not None:
            size = os.path.getsize(source)
            las_progress = lambda done, total: progress(size * done // max(total, 1))  # noqa: E731
        recipe.check_columns(3, ("x", "y", "z"), source)
        summary = process_las(source, output, transform, options=spec.las,
                              header_edit=recipe.edit_las_header, report=report,
                              progress=las_progress)
        result.rows, result.skipped, result.max_error = summary.points, summary.skipped, \
            summary.max_error
        if summary.offset_changed:
            result.note = ("offset re-chosen: " + " ".join(f"{v:.15g}" for v in summary.offsets)
                           + " (the header's does not hold every output point)")
        return result
    from rotcli.io import process_points, source_name

    transform = recipe.bind(report)
    name = source_name(source)
    extra = {} if recipe.default_columns is None else {"default_columns": recipe.default_columns}
    if recipe.edit is not None:
        extra["edit"] = recipe.edit
    summary = process_points(source, "-" if output is None else output, transform,
                             options=spec.csv, dims=recipe.dims, report=report,
                             progress=progress, processes=processes,
                             on_columns=lambda k, names: recipe.check_columns(k, names, name),
                             **extra)
    result.rows, result.skipped = summary.rows, summary.skipped
    return result


def job_in_worker(recipe: Recipe, spec: JobSpec, source: str, output: str) -> JobResult:
    """:meth:`Recipe.run` in a worker: messages collected, a bad file becomes ``error``."""
    global _INTERRUPTED
    if _INTERRUPTED:   # Ctrl-C reached this worker: start nothing more
        return JobResult(source, output, error=f"{source}: not started (interrupted)")
    reports: list[str] = []
    in_pool = signal.getsignal(signal.SIGINT) is _note_interrupt
    if in_pool:   # during a job Ctrl-C raises, so that the temporary output is removed
        signal.signal(signal.SIGINT, _interrupt_once)
    try:
        result = recipe.run(spec, source, output, report=reports.append)
    except (DataError, OSError, MemoryError) as err:
        result = JobResult(source, output, error=error_text(err))
    except KeyboardInterrupt:
        _INTERRUPTED = True
        # the atomic output removed its temporary file while this unwound; one the
        # interrupt caught just after its creation is still listed there
        from rotcli.io.atomic import remove_temporary_files

        remove_temporary_files()
        raise
    finally:
        if in_pool:
            signal.signal(signal.SIGINT, _note_interrupt)
    result.reports = reports
    return result


def _note_interrupt(signum, frame) -> None:
    global _INTERRUPTED
    _INTERRUPTED = True


def _interrupt_once(signum, frame) -> None:
    """During a job the first Ctrl-C raises KeyboardInterrupt; later ones are only
    noted.  A terminal's Ctrl-C reaches the worker and the parent forwards it too: the
    second must not cut short the removal of the temporary output (seen: a .tmp left)."""
    global _INTERRUPTED
    if not _INTERRUPTED:
        _INTERRUPTED = True
        raise KeyboardInterrupt


def worker_start() -> None:
    """A worker notes Ctrl-C between jobs (and then starts none), raises it during one;
    it ends with its parent (Linux's PR_SET_PDEATHSIG)."""
    import sys

    signal.signal(signal.SIGINT, _note_interrupt)

    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))   # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


