"""rotcli.io.threads: the engine's worker threads (results in order, errors handed on,
cancelled jobs never run, every thread joined)."""

import threading
import time

import pytest

from rotcli.io.threads import Cancelled, Workers


def test_results_come_back_in_the_order_submitted_whatever_finishes_first():
    def slow_first(k):
        time.sleep(0.02 if k == 0 else 0.0)
        return k * k

    with Workers(2) as workers:
        jobs = [workers.submit(slow_first, k) for k in range(20)]
        assert [job.result() for job in jobs] == [k * k for k in range(20)]


def test_an_exception_is_raised_by_result_and_the_other_jobs_still_run():
    def boom(k):
        if k == 3:
            raise MemoryError("chunk 3")
        return k

    with Workers(2) as workers:
        jobs = [workers.submit(boom, k) for k in range(6)]
        with pytest.raises(MemoryError, match="chunk 3"):
            jobs[3].result()
        assert [jobs[k].result() for k in (0, 1, 2, 4, 5)] == [0, 1, 2, 4, 5]


def test_a_queued_job_cancelled_never_runs_a_running_one_finishes():
    gate, started, ran = threading.Event(), threading.Event(), []

    def hold(k):
        started.set()
        gate.wait(5)
        ran.append(k)
        return k

    workers = Workers(1)
    with workers:
        first = workers.submit(hold, 0)
        assert started.wait(5)             # the one thread has taken it
        queued = [workers.submit(hold, k) for k in (1, 2, 3)]
        assert first.cancel() is False                 # running: not cancelled
        assert [job.cancel() for job in queued[:2]] == [True, True]
        gate.set()
    assert ran == [0, 3]          # leaving the block ran what was queued and not cancelled
    assert first.result() == 0 and queued[2].result() == 3
    with pytest.raises(Cancelled):
        queued[0].result()
    assert not any(t.is_alive() for t in workers._threads)


def test_leaving_the_block_joins_every_thread():
    before = threading.active_count()
    with Workers(3) as workers:
        assert threading.active_count() == before + 3
        workers.submit(time.sleep, 0.01)
    assert threading.active_count() == before
