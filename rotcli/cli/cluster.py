"""``--scheduler ADDRESS``: the jobs of :mod:`rotcli.cli.batch` on a dask.distributed cluster.

Conventions
-----------
- The client connects with a short timeout (:data:`CONNECT_TIMEOUT` seconds):
  an unreachable scheduler is a one-line error, before anything is written.
- Per file: each (input, output) pair is one task running
  :func:`rotcli.cli.batch.job_in_worker`, the function a local worker process
  runs, so the bytes are those of a local run.  (Each task first restores
  glibc's adaptive malloc thresholds, which dask's nanny turns off: 4-6x
  slower numpy otherwise.)  The workers read the inputs
  and write the outputs themselves: they must see the same paths (a shared
  file system), and have rotcli installed.
- One delimited-text input bigger than :data:`BLOCK_SIZE` is split into blocks
  (:mod:`rotcli.io.blocks`) that the workers transform; this process writes
  them in order into the atomic output.
"""

from __future__ import annotations


import os

from rotcli.errors import DataError
from rotcli.io.blocks import BLOCK_SIZE
from rotcli.io.malloc import tune_malloc

__all__ = ["CONNECT_TIMEOUT", "BLOCK_SIZE", "INSTALL_HINT", "connect", "run_on_cluster",
           "file_job", "block_job"]

CONNECT_TIMEOUT = 5
INSTALL_HINT = "--scheduler needs dask.distributed: pip install 'rotcli[dask]'"


def file_job(recipe, spec, source: str, output: str):
    """One file on a worker: :func:`rotcli.cli.batch.job_in_worker`."""
    from rotcli.cli.jobs import job_in_worker

    tune_malloc()   # dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 (rotcli.io.malloc)
    return job_in_worker(recipe, spec, source, output)


def connect(address: str):
    """A ``distributed.Client`` for ``address``, or a DataError (not installed, unreachable)."""
    try:
        from distributed import Client
    except ImportError:
        raise DataError(INSTALL_HINT) from None
    try:
        return Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        text = " ".join(str(err).split()) or type(err).__name__
        raise DataError(f"cannot reach the scheduler: {text}", source=address) from None


def run_on_cluster(address: str, recipe, spec, pairs):
    """Yield the JobResults of ``pairs`` run on the cluster at ``address``."""
    from rotcli.cli.jobs import JobResult

    client = connect(address)
    try:
        from distributed import as_completed

        if len(pairs) == 1 and _blocked(recipe, spec, pairs[0][0]):
            yield _run_blocks(client, recipe, spec, *pairs[0])
            return

        futures = client.map(file_job, [recipe] * len(pairs), [spec] * len(pairs),
                             [src for src, _ in pairs], [dst for _, dst in pairs], pure=False)
        where = {fut.key: pair for fut, pair in zip(futures, pairs)}
        for fut in as_completed(futures, loop=client.loop):
            if fut.status == "error":
                src, dst = where[fut.key]
                err = fut.exception()
                yield JobResult(src, dst, error=f"{src}: the cluster could not run this job: "
                                + (" ".join(str(err).split()) or type(err).__name__))
            else:
                yield fut.result()
    finally:
        client.close()


def _blocked(recipe, spec, source: str) -> bool:
    from rotcli.cli.jobs import is_las

    return (not is_las(source, spec.file_format) and os.path.isfile(source)
            and os.path.getsize(source) > BLOCK_SIZE)


def block_job(recipe, path: str, start: int, end: int, first_line: int, layout):
    """One block of a big file, on a worker: :func:`rotcli.io.blocks.run_block`."""
    from rotcli.io.blocks import run_block

    tune_malloc()   # dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 (rotcli.io.malloc)
    return run_block(path, start, end, first_line, layout, recipe.make())


def _run_blocks(client, recipe, spec, source: str, output: str):
    """One big delimited-text file, block by block; the output written here, in order."""
    from rotcli.cli.jobs import JobResult
    from rotcli.io import atomic_output, check_not_input, source_name
    from rotcli.io.blocks import count_lines, plan_blocks, write_blocks
    from rotcli.io.records import DEFAULT_COLUMNS

    reports: list[str] = []
    try:
        check_not_input(output, source)
        plan = plan_blocks(source, spec.csv, default_columns=recipe.default_columns
                           or DEFAULT_COLUMNS, dims=recipe.dims,
                           block_size=BLOCK_SIZE)   # read here at run time: tests shrink it
        if plan is None:   # nothing to transform: one ordinary job
            return client.submit(file_job, recipe, spec, source, output, pure=False).result()
        lay = plan.layout
        recipe.check_columns(lay.k, tuple(str(x) for x in lay.labels), source_name(source))
        starts = [a for a, _ in plan.blocks]
        ends = [b for _, b in plan.blocks]
        counts = client.gather(client.map(count_lines, [source] * len(starts), starts, ends,
                                          pure=False))
        firsts, line = [], plan.first_line
        for n in counts:
            firsts.append(line)
            line += n
        window = 2 * max(len(client.scheduler_info().get("workers", {})), 1)
        jobs = list(zip(starts, ends, firsts))

        def outputs():
            pending = []
            for start, end, first in jobs:
                pending.append(client.submit(block_job, recipe, source, start, end, first,
                                             lay, pure=False))
                if len(pending) >= window:
                    yield pending.pop(0).result()
            try:
                while pending:
                    yield pending.pop(0).result()
            finally:
                for fut in pending:
                    fut.cancel()

        with atomic_output(output) as fh:
            rows, skipped = write_blocks(plan, outputs(), fh, report=reports.append)
    except (DataError, OSError, MemoryError) as err:
        from rotcli.cli.main import error_text

        return JobResult(source, output, reports=reports, error=error_text(err))
    return JobResult(source, output, rows=rows, skipped=skipped, reports=reports)
