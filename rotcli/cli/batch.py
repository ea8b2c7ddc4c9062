"""One point command over one file or many: here, in worker processes, or on a Dask cluster.

``transform``, ``reproject``, ``enu`` (:func:`run_points`) and ``poses``
(:func:`run_files`) describe their work as a :class:`~rotcli.cli.jobs.Recipe`
(a small picklable object that builds the vectorised transform where it runs)
and hand it, with the click values, to this module: the only place that knows
how files are fanned out.

Conventions
-----------
- Inputs: ``FILE...``; an argument with ``*``, ``?`` or ``[`` that is not an
  existing file is a glob, expanded here (sorted); a glob that matches nothing
  is an error.  No input (or ``-``) is standard input.
- One input and no ``--out-dir``: as before (``-o``, standard output, progress
  bar, the engine's own workers).
- ``--out-dir DIR`` (needed for several inputs): each input is written to
  ``DIR/<name><suffix><ext>``; two inputs with the same output name, or an
  output that is an input, are an error before anything runs.  ``-j N``
  worker processes (default: the CPU count) each run whole files; each output
  is atomic; a failed or missing file is reported and the others are still
  written (exit 1).  One summary line on stderr per run.
- Workers are started with ``forkserver`` (``spawn`` where there is none):
  never forked from this process, which may hold a PROJ context (pyproj's
  SQLite database must not cross a fork).  A worker that dies fails its file.
- ``--scheduler ADDRESS``: the same per-file jobs on a ``dask.distributed``
  cluster (:mod:`rotcli.cli.cluster`); the workers must see the same paths.
- Format: ``.las``/``.laz`` names (or ``--format las``) are LAS/LAZ
  (:mod:`rotcli.io.las`), others delimited text (:mod:`rotcli.io`).  Options of
  one format are refused when no input has that format.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time

import click

from rotcli.cli.jobs import JobResult, JobSpec, Recipe, is_las, job_in_worker, worker_start
from rotcli.cli.options import point_file_options_from
from rotcli.cli.pointfile import progress_bar, report_to_stderr
from rotcli.errors import DataError

__all__ = ["run_points", "run_files", "output_name", "expand_inputs", "cpu_count"]

_CSV_ONLY = (("delimiter", "-d/--delimiter"), ("header", "--header/--no-header"),
             ("columns", "-c/--columns"), ("decimal_comma", "--decimal-comma"),
             ("precision", "--precision"))
_LAS_ONLY = (("las_scale", "--las-scale"), ("las_offset", "--las-offset"))


def cpu_count() -> int:
    """The CPUs this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return max(len(os.sched_getaffinity(0)), 1)
    return os.cpu_count() or 1


def output_name(source: str, suffix: str) -> str:
    """``tile.csv`` with suffix ``_grid`` -> ``tile_grid.csv``.

    Examples
    --------
    >>> output_name("data/tile.laz", "_grid"), output_name("pts", "_b")
    ('tile_grid.laz', 'pts_b')
    """
    root, ext = os.path.splitext(os.path.basename(source))
    return root + suffix + ext


def expand_inputs(args) -> list[str]:
    """The input paths: globs expanded (sorted), ``["-"]`` when none.

    Examples
    --------
    >>> expand_inputs([])
    ['-']
    """
    out: list[str] = []
    for arg in args or ("-",):
        if arg != "-" and any(c in arg for c in "*?[") and not os.path.exists(arg):
            import glob   # here: most runs name their files

            matches = sorted(glob.glob(arg))
            if not matches:
                raise DataError("no file matches this pattern", source=arg)
            out.extend(matches)
        else:
            out.append(arg)
    return out


def _las_line(result: JobResult, units: str) -> str:
    return f"largest quantisation error {result.max_error:.3g} {units}"


def _skipped_line(count: int, noun=("row", "rows")) -> None:
    if count:
        report_to_stderr(f"skipped {count} invalid {noun[0] if count == 1 else noun[1]}")


def _spec(kwargs: dict, inputs: list[str], file_format) -> JobSpec:
    """Check the format-specific options against the inputs, build the JobSpec."""
    from rotcli.io.lasoptions import LasOptions   # not rotcli.io.las: a CSV run never loads it

    kinds = {is_las(p, file_format) for p in inputs}
    if True not in kinds:
        for key, flag in _LAS_ONLY:
            if kwargs.get(key) is not None:
                raise click.UsageError(f"{flag} applies to LAS/LAZ files only")
    if False not in kinds:
        for key, flag in _CSV_ONLY:
            if kwargs.get(key) not in (None, False):
                raise click.UsageError(f"{flag} does not apply to LAS/LAZ files")
    scale = kwargs.pop("las_scale", None)
    offset = kwargs.pop("las_offset", None)
    if scale is not None and not all(s > 0 and s != float("inf") for s in scale):
        raise click.BadParameter("the scales must be positive numbers", param_hint="'--las-scale'")
    skip = kwargs.get("skip_invalid", False)
    csv = point_file_options_from(kwargs)
    return JobSpec(csv, LasOptions(scale=scale, offset=offset, skip_invalid=skip), file_format)


def _plan(inputs: list[str], out_dir: str, suffix: str) -> list[tuple[str, str]]:
    """(input, output) pairs; the same output twice, or over an input, is an error."""
    if "-" in inputs:
        raise click.UsageError("standard input cannot be written to --out-dir; give file names")
    pairs = [(src, os.path.join(out_dir, output_name(src, suffix))) for src in inputs]
    seen: dict[str, str] = {}
    for src, dst in pairs:
        key = os.path.normcase(os.path.abspath(dst))
        if key in seen:
            raise click.UsageError(f"{seen[key]} and {src} would both be written to {dst} "
                                   "(inputs with the same name; use separate runs or --suffix)")
        seen[key] = src
    # an output over an input: by path, or the same file through a link (one stat each)
    same = {os.path.normcase(os.path.abspath(src)) for src in inputs}
    nodes = set()
    for src in inputs:
        try:
            st = os.stat(src)
            nodes.add((st.st_dev, st.st_ino))
        except OSError:
            pass
    for _, dst in pairs:
        try:
            st = os.stat(dst)
            node = (st.st_dev, st.st_ino)
        except OSError:
            node = None
        if os.path.normcase(os.path.abspath(dst)) in same or node in nodes:
            raise DataError("refusing to write over the input file", source=dst)
    return pairs


def run_points(kwargs: dict, recipe: Recipe) -> None:
    """Run a point command with the values of :func:`~rotcli.cli.options.many_files_options`.

    Pops those values from ``kwargs``; exits with 1 when a file of several failed.
    """
    file_format = kwargs.pop("file_format")
    file_format = file_format.lower() if file_format else None
    run_files(kwargs, recipe, lambda inputs: _spec(kwargs, inputs, file_format))


def run_files(kwargs: dict, recipe: Recipe, make_spec=lambda inputs: None) -> None:
    """Run ``recipe`` on the inputs of :func:`~rotcli.cli.options.fan_out_options`.

    Pops those values from ``kwargs``; ``make_spec(inputs)`` gives the JobSpec
    (after the inputs are known).  Exits with 1 when a file of several failed.
    """
    inputs = expand_inputs(kwargs.pop("files"))
    output = kwargs.pop("output")
    out_dir = kwargs.pop("out_dir")
    suffix = kwargs.pop("suffix")
    jobs = kwargs.pop("jobs")
    scheduler = kwargs.pop("scheduler")
    if out_dir is None:
        if len(inputs) > 1:
            raise click.UsageError("several inputs need --out-dir DIR")
        for flag, value in (("--suffix", suffix), ("-j/--jobs", jobs)):
            if value:
                raise click.UsageError(f"{flag} goes with --out-dir")
    elif output is not None:
        raise click.UsageError("-o is for one input without --out-dir; give one or the other")
    spec = make_spec(inputs)
    if out_dir is None and scheduler is None:
        _run_one(recipe, spec, inputs[0], output)
        return
    if out_dir is None:
        pairs = [(inputs[0], output)]
        if inputs[0] == "-" or output in (None, "-"):
            raise click.UsageError("--scheduler needs file names: FILE and -o FILE or --out-dir")
    else:
        pairs = _plan(inputs, out_dir, suffix)
        os.makedirs(out_dir, exist_ok=True)
    start = time.perf_counter()
    if scheduler is not None:
        from rotcli.cli.cluster import run_on_cluster

        results = run_on_cluster(scheduler, recipe, spec, pairs)
    else:
        results = _run_local(recipe, spec, pairs, min(jobs or cpu_count(), len(pairs)))
    _summarise(results, recipe, len(pairs), start)


def _run_one(recipe: Recipe, spec: JobSpec, source: str, output) -> None:
    with progress_bar(source) as progress:
        result = recipe.run(spec, source, output, report=report_to_stderr, progress=progress,
                            processes=recipe.processes)
    if result.max_error is not None:
        if result.note:
            report_to_stderr(f"{source}: {result.note}")
        report_to_stderr(f"{source}: {result.rows} points, {_las_line(result, recipe.units)}")
    _skipped_line(result.skipped, recipe.noun)


def _run_local(recipe, spec, pairs, workers):
    """Yield the JobResults, in this process (one worker) or in a process pool."""
    if workers <= 1:
        for src, dst in pairs:
            yield job_in_worker(recipe, spec, src, dst)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    context = multiprocessing.get_context(method)
    if method == "forkserver":
        # imported once in the server (which ignores Ctrl-C), not in every worker: quick
        # workers, and no Ctrl-C traceback from a worker caught importing
        context.set_forkserver_preload(["rotcli.cli.batch", "rotcli.io"])
    from rotcli.startup import signals_raise

    # Ctrl-C / SIGTERM raise here: the pool waits for its workers to remove their files
    with signals_raise(), ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                              initializer=worker_start) as pool:
        futures = {pool.submit(job_in_worker, recipe, spec, src, dst): (src, dst)
                   for src, dst in pairs}
        try:
            for fut in as_completed(futures):
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    src, dst = futures[fut]
                    yield JobResult(src, dst, error=f"{src}: the worker process stopped "
                                    "unexpectedly (out of memory?)")
        except KeyboardInterrupt:   # (`kill -INT` of this process alone): tell the workers
            for child in multiprocessing.active_children():
                with contextlib.suppress(OSError):
                    os.kill(child.pid, signal.SIGINT)
            raise
        finally:
            for fut in futures:
                fut.cancel()


def _summarise(results, recipe: Recipe, total: int, start: float) -> None:
    written = failed = rows = skipped = 0
    max_error = None
    for res in results:
        for line in res.reports:
            report_to_stderr(line)
        if res.error is not None:
            failed += 1
            click.echo(f"rotcli: error: {res.error}", err=True)
            continue
        written += 1
        rows += res.rows
        skipped += res.skipped
        if res.note:
            report_to_stderr(f"{res.source}: {res.note}")
        if res.max_error is not None:
            max_error = res.max_error if max_error is None else max(max_error, res.max_error)
    _skipped_line(skipped, recipe.noun)
    counted = "points" if recipe.noun[0] == "row" else recipe.noun[1]
    line = (f"{total} {'file' if total == 1 else 'files'}: {written} written, {failed} failed, "
            f"{rows} {counted}, {time.perf_counter() - start:.1f} s")
    if max_error is not None:
        line += f", LAS/LAZ {_las_line(JobResult('', '', max_error=max_error), recipe.units)}"
    report_to_stderr(line)
    if failed:
        raise click.exceptions.Exit(1)
