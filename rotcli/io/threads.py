"""Worker threads for the engine's chunks, without :mod:`concurrent.futures`.

Why not a ``ThreadPoolExecutor``: importing ``concurrent.futures`` (which
imports ``logging``, ``traceback`` and ``string``) took 7-10 ms here, about 4 %
of a ``transform`` of 1 M points, for a pool the engine uses in one simple way:
submit chunks in file order, wait for the oldest, cancel the queued ones on an
error.  Standard library only (``threading`` and ``queue``, which click and
numpy import anyway).

Conventions
-----------
- :meth:`Workers.submit` returns a :class:`Job`; :meth:`Job.result` waits for it
  and returns its value or raises its exception, as a future does.
- :meth:`Job.cancel` stops a job that has not started (True), else does nothing
  (False); a cancelled job's ``result()`` raises :class:`Cancelled`.
- Leaving the ``with`` block lets the running jobs finish, skips the cancelled
  ones, runs the others that are queued, and joins the threads.  A Ctrl-C in the
  calling thread interrupts a ``result()`` wait as it does a future's.

Glossary
--------
job
    One call ``fn(*args)`` to run on a worker thread.
"""

from __future__ import annotations

import threading
from queue import SimpleQueue

__all__ = ["Workers", "Job", "Cancelled"]


class Cancelled(Exception):
    """The job was cancelled before it started."""


class Job:
    """One call on a worker thread: :meth:`result`, :meth:`cancel`."""

    __slots__ = ("_call", "_done", "_lock", "_state", "_value", "_error")

    def __init__(self, fn, args):
        self._call = (fn, args)
        self._done = threading.Event()
        self._lock = threading.Lock()
        self._state = "queued"            # then "running", "done" or "cancelled"
        self._value = self._error = None

    def cancel(self) -> bool:
        """Cancel the job if it has not started; whether it is cancelled."""
        with self._lock:
            if self._state == "queued":
                self._state = "cancelled"
                self._done.set()
            return self._state == "cancelled"

    def result(self):
        """The job's value (waiting for it), or its exception raised here."""
        self._done.wait()
        if self._state == "cancelled":
            raise Cancelled("the job was cancelled")
        if self._error is not None:
            raise self._error
        return self._value

    def _run(self) -> None:
        with self._lock:
            if self._state != "queued":
                return
            self._state = "running"
        fn, args = self._call
        try:
            self._value = fn(*args)
        except BaseException as err:   # handed to result(), as a future does
            self._error = err
        finally:
            self._state = "done"
            self._call = None
            self._done.set()


class Workers:
    """``count`` threads that run submitted jobs in the order given.

    Examples
    --------
    >>> with Workers(2) as workers:
    ...     jobs = [workers.submit(pow, 2, k) for k in range(5)]
    ...     [job.result() for job in jobs]
    [1, 2, 4, 8, 16]
    >>> with Workers(1) as workers:
    ...     workers.submit(int, "x").result()
    Traceback (most recent call last):
    ...
    ValueError: invalid literal for int() with base 10: 'x'
    """

    def __init__(self, count: int):
        self._queue: SimpleQueue = SimpleQueue()
        self._threads = [threading.Thread(target=self._serve, name=f"rotcli-worker-{i}",
                                          daemon=True) for i in range(max(int(count), 1))]
        for thread in self._threads:
            thread.start()

    def _serve(self) -> None:
        while True:
            job = self._queue.get()
            if job is None:
                return
            job._run()

    def submit(self, fn, *args) -> Job:
        """Queue ``fn(*args)``; its :class:`Job`."""
        job = Job(fn, args)
        self._queue.put(job)
        return job

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        for _ in self._threads:
            self._queue.put(None)      # after the queued jobs: each thread ends on one
        for thread in self._threads:
            thread.join()
