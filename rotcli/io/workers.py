"""Forked worker processes that start for sure or not at all, and die with rotcli.

Conventions
-----------
- :func:`fork_pool` starts every worker at once and waits for each to answer;
  a worker that cannot be started (``ulimit -n``, ``ulimit -u``: no file
  descriptors or processes left) is a :class:`~rotcli.errors.DataError`
  naming the cause, and the workers already started are killed -- never a
  hang at exit waiting for them.
- A worker dies with the process that forked it, however that one ends
  (``kill -9``, the OOM killer, a closed ssh session): on Linux through
  ``prctl(PR_SET_PDEATHSIG, SIGKILL)``, elsewhere through a watchdog thread
  that sees the parent change.  A worker never holds the output open after
  rotcli is gone, so a downstream reader gets its end of file.
- Workers ignore SIGINT (Ctrl-C reaches the whole process group; it is the
  parent's to handle) and take SIGTERM/SIGHUP with the default action.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

from rotcli.errors import DataError

__all__ = ["fork_pool", "start_worker"]

_PR_SET_PDEATHSIG = 1


def _die_with_parent_linux() -> bool:
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.2)
    os._exit(1)


def start_worker(parent: int) -> None:
    """Initializer of a forked worker (see the module docstring).

    ``parent`` is the pid of the process that forks: if it is already gone by
    the time the worker runs this, the worker ends at once.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    if not (sys.platform.startswith("linux") and _die_with_parent_linux()):
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    if os.getppid() != parent:   # the parent died before prctl took effect
        os._exit(1)


def _ping() -> int:
    return os.getpid()


def fork_pool(workers: int, source: str):
    """A started ProcessPoolExecutor of ``workers`` forked processes.

    Raises
    ------
    DataError
        When a worker cannot be started; none is left running.
    """
    import multiprocessing
    from concurrent.futures import BrokenExecutor, ProcessPoolExecutor

    before = set(multiprocessing.active_children())
    pool = None
    try:
        pool = ProcessPoolExecutor(max_workers=workers,
                                   mp_context=multiprocessing.get_context("fork"),
                                   initializer=start_worker, initargs=(os.getpid(),))
        # Every fork worker is spawned by the first submit; one round trip each
        # proves that they run.
        for fut in [pool.submit(_ping) for _ in range(workers)]:
            fut.result(timeout=60)
        return pool
    except (OSError, BrokenExecutor, TimeoutError) as err:
        for child in set(multiprocessing.active_children()) - before:
            child.kill()
            child.join(5)
        if pool is not None:
            pool.shutdown(wait=False, cancel_futures=True)
        why = getattr(err, "strerror", None) or str(err) or type(err).__name__
        raise DataError(f"cannot start a worker process: {why}", source=source) from None
