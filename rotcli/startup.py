"""The first thing ``import rotcli`` runs: how the ``rotcli`` command ends on a signal
(and, as the command, its garbage-collection threshold: :data:`GC_YOUNG_THRESHOLD`).

When rotcli runs as the command (the console script or ``python -m rotcli``),
SIGINT (Ctrl-C), SIGTERM and SIGHUP end it at once, from the first line of
rotcli's own code on: the temporary ``-o`` files are removed (the callbacks
given to :func:`at_signal_exit`), worker processes are stopped, Ctrl-C prints
``rotcli: interrupted``, and the exit status is 128 + N (130, 143, 129), as a
shell reports a process killed by that signal.  No traceback, and no
unwinding through library code that may swallow or garble an interrupt.

A signal the command inherited as ignored (``nohup`` ignores SIGHUP, a
shell's background job SIGINT) stays ignored.  A program that merely imports
rotcli as a library is left alone: there Ctrl-C raises KeyboardInterrupt as
usual, and the ``with`` blocks of :mod:`rotcli.io.atomic` clean up.
"""

from __future__ import annotations

import contextlib
import gc
import os
import signal
import sys
from typing import Callable

__all__ = ["guard_cli_startup", "running_as_command", "at_signal_exit", "signals_deferred",
           "signals_raise", "SIGNALS", "GC_YOUNG_THRESHOLD"]

#: The signals that end the command like Ctrl-C.
SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                if hasattr(signal, name))
_CLEANUPS: list[Callable[[], None]] = []
_held = 0                    # depth of signals_deferred() blocks
_pending: list[int] = []     # a signal that arrived inside one


def running_as_command() -> bool:
    """Whether this interpreter runs the ``rotcli`` console script or ``python -m rotcli``.

    Examples
    --------
    >>> running_as_command()   # under a test runner or in a program
    False
    """
    argv0 = sys.argv[0] if sys.argv else ""
    # ``python -m rotcli`` imports the package while argv[0] is still "-m"
    return argv0 == "-m" or os.path.basename(argv0) in ("rotcli", "rotcli.exe")


def at_signal_exit(cleanup: Callable[[], None]) -> None:
    """Run ``cleanup()`` (it must be quick and may raise only OSError) when a signal
    ends the command."""
    _CLEANUPS.append(cleanup)


@contextlib.contextmanager
def signals_deferred():
    """Within the block, a signal that ends the command waits until the block is left
    (so that a temporary file is never created or renamed behind the clean-up's back).

    Python runs signal handlers in the main thread only, so this works for code that
    runs there, whichever thread the kernel picked (numpy's BLAS threads, say).
    """
    global _held
    _held += 1
    try:
        yield
    finally:
        _held -= 1
        if not _held and _pending:
            _exit_now(_pending[0], None)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


@contextlib.contextmanager
def signals_raise():
    """Within the block, the signals raise KeyboardInterrupt instead of ending the command
    at once: for code that must wind down cooperatively (the ``-j`` job pool waits for
    its workers to remove their files).  A no-op outside the main thread."""
    saved = {}
    try:
        for signum in SIGNALS:
            if signal.getsignal(signum) is _exit_now:
                saved[signum] = signal.signal(signum, _raise_interrupt)
    except ValueError:   # not the main thread
        pass
    try:
        yield
    finally:
        for signum, handler in saved.items():
            signal.signal(signum, handler)


def _stop_workers() -> None:
    """SIGTERM to the worker processes: forked chunk workers die at once, job workers
    (``-j``) remove their own temporary files first (they inherit this handler)."""
    mp = sys.modules.get("multiprocessing")
    if mp is not None:
        for child in mp.active_children():
            child.terminate()


def _exit_now(signum, frame):
    if _held:
        _pending.append(signum)
        return
    for other in SIGNALS:   # a second Ctrl-C must not cut the clean-up short
        signal.signal(other, signal.SIG_IGN)
    for cleanup in [*_CLEANUPS, _stop_workers]:
        try:
            cleanup()
        except OSError:
            pass
    if signum == signal.SIGINT:
        try:
            os.write(2, b"rotcli: interrupted\n")
        except OSError:
            pass
    os._exit(128 + signum)


#: The command's first GC generation threshold (Python's default is 700): a one-shot
#: command allocates some 35 000 objects while it imports numpy, click and its own
#: modules, which cost it ~50 young and ~5 older collections, none of which frees much
#: (2.3 % of ``rotcli convert --opk 1 2 3 --to quat``'s instructions, by callgrind).
#: The older generations keep their defaults, so cyclic garbage is still collected.
GC_YOUNG_THRESHOLD = 50_000


def guard_cli_startup() -> None:
    """Install the signal handlers when running as the command (see the module docstring),
    and collect young garbage less often (:data:`GC_YOUNG_THRESHOLD`)."""
    if not running_as_command():
        return
    _, older, oldest = gc.get_threshold()
    gc.set_threshold(GC_YOUNG_THRESHOLD, older, oldest)
    for signum in SIGNALS:
        try:
            if signal.getsignal(signum) is not signal.SIG_IGN:   # nohup, a background job
                signal.signal(signum, _exit_now)
        except (ValueError, OSError):
            pass
