"""``--scheduler ADDRESS``: the jobs of :mod:`rotcli.cli.batch` on a dask.distributed cluster.

Conventions
-----------
- The client connects with a short timeout (:data:`CONNECT_TIMEOUT` seconds):
  an unreachable scheduler is a one-line error, before anything is written.
- Per file: each (input, output) pair is one task running
  :func:`rotcli.cli.batch.job_in_worker`, the function a local worker process
  runs, so the bytes are those of a local run.  The workers read the inputs
  and write the outputs themselves: they must see the same paths (a shared
  file system), and have rotcli installed.
- One delimited-text input bigger than :data:`BLOCK_SIZE` is split into blocks
  (:mod:`rotcli.io.blocks`) that the workers transform; this process writes
  them in order into the atomic output.
"""

from __future__ import annotations


from rotcli.errors import DataError

__all__ = ["CONNECT_TIMEOUT", "BLOCK_SIZE", "INSTALL_HINT", "connect", "run_on_cluster"]

CONNECT_TIMEOUT = 5
BLOCK_SIZE = 64 << 20
INSTALL_HINT = "--scheduler needs dask.distributed: pip install 'rotcli[dask]'"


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
    from rotcli.cli.batch import JobResult, job_in_worker

    client = connect(address)
    try:
        from distributed import as_completed

        futures = client.map(job_in_worker, [recipe] * len(pairs), [spec] * len(pairs),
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
