"""All-or-nothing output files, and the "do not overwrite the input" check.

Conventions
-----------
- :func:`atomic_output` writes to a temporary file in the target's directory
  (same file system, so the final :func:`os.replace` is atomic) and renames it
  over the target only when the ``with`` block ends without an exception.  On
  any exception, ``KeyboardInterrupt`` and the CLI's SIGTERM/SIGHUP included,
  the temporary file is removed and an existing target is left untouched.
- :func:`atomic_outputs` does the same for several targets at once: every
  file is written and flushed before the first is renamed, so an error (a full
  disk) leaves none of them (``fit -o P --residuals R``: both or neither).
- What ``-o`` names decides how it is written, as ``cp`` would:

  * a regular file or a new name: atomically, as above.  The new file gets
    the permissions of the file it replaces (or ``0o666 & ~umask``) and its
    owner and group when the process may set them (root, or a group it is in);
  * a symlink to a regular file: that file is replaced and the link kept;
  * anything that is not a regular file (``/dev/null``, a FIFO, a terminal, a
    link to ``/proc/self/fd/1``): opened and written into directly -- such a
    node is never replaced, and nothing can be rolled back there.
- Write errors (``No space left on device``) name the target, never the
  temporary file.
- Atomic against errors and interrupts; against power loss only with
  ``fsync=True`` (off by default: it costs a disk flush).
- ``"-"`` means standard output (``sys.stdout.buffer``), written directly.

Glossary
--------
target
    The path the caller asked for (``-o FILE``).
temporary file
    ``.<name>.<random>.tmp`` beside the file the target resolves to.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys
from collections.abc import Iterator
from typing import BinaryIO

from rotcli.errors import DataError
from rotcli.startup import at_signal_exit, signals_deferred

__all__ = ["atomic_output", "atomic_outputs", "check_not_input", "open_output",
           "remove_temporary_files"]

#: Temporary files not yet renamed or removed (for the command's signal exit).
_LIVE: set[str] = set()
#: The letters of a temporary file's random part, and its open flags (tempfile.mkstemp's).
_TMP_LETTERS = "abcdefghijklmnopqrstuvwxyz0123456789_"
_TMP_FLAGS = (os.O_RDWR | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
              | getattr(os, "O_BINARY", 0))


def remove_temporary_files() -> None:
    """Remove every temporary file still pending (called when a signal ends the command)."""
    for tmp in list(_LIVE):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        _LIVE.discard(tmp)


at_signal_exit(remove_temporary_files)


def _create_temporary(directory: str, name: str) -> tuple[int, str]:
    """``(fd, path)`` of a new file ``.<name>.<8 random letters>.tmp`` in ``directory``
    (and in ``_LIVE``), created exclusively with mode 0o600 -- what ``tempfile.mkstemp``
    does, without importing tempfile, which brings shutil, bz2, lzma and random (~4 ms
    of every command run with ``-o``).

    Examples
    --------
    >>> import os, tempfile
    >>> fd, path = _create_temporary(tempfile.mkdtemp(), "out.csv")
    >>> os.close(fd)
    >>> name = os.path.basename(path)
    >>> name[:9], len(name[9:-4]), name[-4:], oct(os.stat(path).st_mode & 0o777)
    ('.out.csv.', 8, '.tmp', '0o600')
    """
    for _ in range(10000):
        letters = "".join(_TMP_LETTERS[b % len(_TMP_LETTERS)] for b in os.urandom(8))
        path = os.path.join(directory, f".{name}.{letters}.tmp")
        _LIVE.add(path)   # before it exists: an interrupt just after os.open still finds it
        try:
            return os.open(path, _TMP_FLAGS, 0o600), path
        except FileExistsError:   # someone else's
            _LIVE.discard(path)
            continue
        except OSError:
            _LIVE.discard(path)
            raise
    raise FileExistsError(errno.EEXIST, "No usable temporary file name found", directory)


def _same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    if os.path.abspath(a) == os.path.abspath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist: they cannot be the same file
        return False


def _is_stdin_file(path: str | os.PathLike) -> bool:
    """Whether standard input is this very regular file (``rotcli … < f -o f``)."""
    try:
        here = os.fstat(0)
        there = os.stat(path)
    except (OSError, ValueError):
        return False
    return stat.S_ISREG(here.st_mode) and os.path.samestat(here, there)


def check_not_input(output, *inputs) -> None:
    """Raise :class:`DataError` if the path ``output`` is one of ``inputs``.

    An input ``"-"`` (or ``None``) is standard input: refused too when it is
    the file ``output`` names.  File objects are ignored.

    Examples
    --------
    >>> check_not_input("out.csv", "in.csv")
    >>> check_not_input("in.csv", "in.csv")
    Traceback (most recent call last):
    ...
    rotcli.errors.DataError: in.csv: refusing to write over the input file
    """
    if not isinstance(output, (str, os.PathLike)) or output == "-":
        return
    for src in inputs:
        if src is None or (isinstance(src, str) and src == "-"):
            if _is_stdin_file(output):
                raise DataError("refusing to write over the input file (it is standard input)",
                                source=os.fspath(output))
        elif isinstance(src, (str, os.PathLike)) and _same_file(output, src):
            raise DataError("refusing to write over the input file", source=os.fspath(output))


class _Named:
    """A binary writer whose write errors name the target (never a temporary file)."""

    def __init__(self, fh: BinaryIO, target: str):
        self._fh = fh
        self.name = target

    def write(self, data) -> int:
        try:
            return self._fh.write(data)
        except OSError as err:
            raise _write_error(err, self.name) from None

    def flush(self) -> None:
        try:
            self._fh.flush()
        except OSError as err:
            raise _write_error(err, self.name) from None

    def __getattr__(self, name):   # seek, tell, seekable, … (laspy seeks in what it writes)
        return getattr(self._fh, name)


def _write_error(err: OSError, target: str) -> DataError:
    return DataError(f"cannot write: {err.strerror or err}", source=target)


def _plan(path: str) -> tuple[str, str]:
    """("atomic", file to replace) or ("direct", node to write into) for ``-o path``."""
    try:
        st = os.stat(path)   # follows links
    except FileNotFoundError:   # a new name, or a link to a file not there yet
        return "atomic", os.path.realpath(path)
    except OSError as err:
        raise _write_error(err, path) from None
    if not stat.S_ISREG(st.st_mode):
        return "direct", path
    real = os.path.realpath(path)
    try:
        if os.path.samestat(os.stat(real), st):
            return "atomic", real
    except OSError:
        pass
    return "direct", path   # a magic link (/proc/self/fd/N) to a regular file


class _Pending:
    """One target being written: the temporary file (or the node itself)."""

    def __init__(self, path: str):
        self.target = path
        self.kind, self.real = _plan(path)
        self.tmp = None
        if self.kind == "direct":
            flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0)
            try:
                fd = os.open(path, flags, 0o666)
            except OSError as err:
                raise _write_error(err, path) from None
        else:
            directory, name = os.path.split(self.real)
            try:
                with signals_deferred():
                    fd, self.tmp = _create_temporary(directory, name)   # (in _LIVE)
            except OSError as err:
                raise _write_error(err, path) from None
        self.raw = os.fdopen(fd, "wb", buffering=1 << 20)
        self.fh = _Named(self.raw, path)

    def finish(self, fsync: bool) -> None:
        """Flush and close; give the temporary file the replaced file's mode and owner."""
        try:
            self.raw.flush()
            if fsync and self.kind == "atomic":
                os.fsync(self.raw.fileno())
            self.raw.close()
            if self.kind == "atomic":
                _copy_metadata(self.real, self.tmp)
        except OSError as err:
            raise _write_error(err, self.target) from None

    def commit(self) -> None:
        if self.kind == "atomic":
            try:
                os.replace(self.tmp, self.real)
            except OSError as err:
                raise _write_error(err, self.target) from None
            _LIVE.discard(self.tmp)
            self.tmp = None

    def discard(self) -> None:
        with contextlib.suppress(OSError):
            self.raw.close()
        if self.tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.tmp)
            _LIVE.discard(self.tmp)
            self.tmp = None


def _copy_metadata(real: str, tmp: str) -> None:
    try:
        st = os.stat(real)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        return
    if hasattr(os, "chown"):
        mine = os.stat(tmp)
        if (mine.st_uid, mine.st_gid) != (st.st_uid, st.st_gid):
            try:
                os.chown(tmp, st.st_uid, st.st_gid)
            except PermissionError:   # not root: try the group alone (one we are in)
                with contextlib.suppress(PermissionError):
                    os.chown(tmp, -1, st.st_gid)
    os.chmod(tmp, st.st_mode & 0o7777)   # after chown, which may clear set-id bits


@contextlib.contextmanager
def atomic_outputs(*paths: str | os.PathLike, fsync: bool = False) -> Iterator[list[BinaryIO]]:
    """Open several targets so that they appear together, complete, or not at all.

    Every file is written, flushed and closed before the first rename, so a
    write error (a full disk) leaves none of the new files.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> a, b = os.path.join(d, "a.txt"), os.path.join(d, "b.txt")
    >>> with atomic_outputs(a, b) as (fa, fb):
    ...     _ = fa.write(b"A"), fb.write(b"B")
    >>> sorted(os.listdir(d))
    ['a.txt', 'b.txt']
    """
    pending: list[_Pending] = []
    done = False
    try:
        for path in paths:
            pending.append(_Pending(os.fspath(path)))
        yield [p.fh for p in pending]
        for p in pending:
            p.finish(fsync)
        with signals_deferred():   # all renamed, or (on a signal) none
            for p in pending:
                p.commit()
            done = True
    finally:   # any failure, Ctrl-C and SIGTERM included: never leave a partial file
        if not done:
            for p in pending:
                p.discard()


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, *, fsync: bool = False) -> Iterator[BinaryIO]:
    """Open ``path`` for binary writing so that it appears only complete.

    Parameters
    ----------
    path
        The target file (see the module docstring for devices and links).
    fsync
        Flush the data to disk before the rename.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> target = os.path.join(d, "out.txt")
    >>> with atomic_output(target) as fh:
    ...     _ = fh.write(b"done\\n")
    >>> open(target, "rb").read(), os.listdir(d)
    (b'done\\n', ['out.txt'])
    """
    with atomic_outputs(path, fsync=fsync) as (fh,):
        yield fh


class _Stdout:
    """Standard output whose errors name it; a closed pipe stays a BrokenPipeError."""

    def __init__(self, fh: BinaryIO):
        self._fh = fh

    def write(self, data) -> int:
        try:
            return self._fh.write(data)
        except BrokenPipeError:
            raise
        except OSError as err:
            raise _write_error(err, "<stdout>") from None

    def flush(self) -> None:
        try:
            self._fh.flush()
        except BrokenPipeError:
            raise
        except OSError as err:
            raise _write_error(err, "<stdout>") from None

    def __getattr__(self, name):
        return getattr(self._fh, name)


@contextlib.contextmanager
def open_output(output) -> Iterator[BinaryIO]:
    """Binary sink for ``output``: ``"-"`` (stdout), a path (atomic), or a file object.

    Examples
    --------
    >>> import io
    >>> buf = io.BytesIO()
    >>> with open_output(buf) as fh:
    ...     _ = fh.write(b"x")
    >>> buf.getvalue()
    b'x'
    """
    if output is None or (isinstance(output, str) and output == "-"):
        if sys.stdout is None:
            raise DataError("cannot write: standard output is closed", source="<stdout>")
        out = _Stdout(sys.stdout.buffer)
        yield out
        out.flush()
    elif isinstance(output, (str, os.PathLike)):
        with atomic_output(output) as fh:
            yield fh
    else:
        yield output

