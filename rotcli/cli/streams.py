"""The process around the CLI: standard streams, signals and the text of messages.

Conventions
-----------
- Standard streams closed at start (``<&-``, ``>&-``, ``2>&-``): their file
  descriptors are parked on ``/dev/null`` so that no file rotcli opens takes
  their number.  Reading a closed standard input, or writing data to a closed
  standard output, is then an error (exit 1) -- never an exit 0 with nothing
  written; a closed standard error just drops the messages.
- Standard error that fails while rotcli runs (``2>&1 | head -1``, a full
  disk, a hung-up terminal): the messages are dropped and the job finishes,
  with the exit status it would have had.  Only a closed *data* stream
  (standard output, ``| head``) ends the job quietly.
- Text that cannot be encoded in the streams' encoding
  (``PYTHONIOENCODING=latin-1``) is written with backslash escapes
  (``\\u03a9``), never a traceback.
- Signals (Ctrl-C, SIGTERM, SIGHUP): see :mod:`rotcli.startup`.
- Messages never carry raw control characters from the data (an escape
  sequence in a field could forge or hide messages): :func:`printable`.
"""

from __future__ import annotations

import io
import os
import sys

__all__ = ["prepare_process", "finish_stdout", "printable", "EscapingWriter"]

class _ClosedRaw(io.RawIOBase):
    """A standard stream that was closed when rotcli started: any use is an error."""

    def __init__(self, what: str, fd: int):
        super().__init__()
        self.what, self.fd, self.told = what, fd, False

    def readable(self) -> bool:
        return self.what == "input"

    def writable(self) -> bool:
        return self.what == "output"

    def fileno(self) -> int:
        return self.fd

    def _fail(self, size: int) -> int:
        if self.told:   # the error is on its way out: let the interpreter's final flush pass
            return size
        self.told = True
        raise OSError(9, f"standard {self.what} is closed")

    def readinto(self, buffer) -> int:
        return self._fail(0)

    def write(self, data) -> int:
        return self._fail(len(data))


class _TolerantRaw(io.RawIOBase):
    """Standard error that drops what it cannot write instead of failing."""

    def __init__(self, fd: int):
        super().__init__()
        self.fd = fd

    def writable(self) -> bool:
        return True

    def fileno(self) -> int:
        return self.fd

    def isatty(self) -> bool:
        try:
            return os.isatty(self.fd)
        except OSError:
            return False

    def write(self, data) -> int:
        try:
            return os.write(self.fd, data)
        except OSError:   # EPIPE, EIO, ENOSPC, …: the messages are lost, the job is not
            _park(self.fd)
            return len(data)


class _StdoutRaw(io.FileIO):
    """File descriptor 1 whose write errors name ``<stdout>`` (a full disk, say)."""

    def write(self, data) -> int:
        try:
            return super().write(data)
        except BrokenPipeError:   # the reader left (``| head``): a quiet end, as before
            raise
        except OSError as err:
            raise OSError(err.errno, err.strerror, "<stdout>") from None


def _park(fd: int) -> None:
    """Put /dev/null on ``fd`` (so the number is not reused and writes succeed)."""
    try:
        null = os.open(os.devnull, os.O_RDWR)
    except OSError:
        return
    if null != fd:
        try:
            os.dup2(null, fd)
        except OSError:
            pass
        os.close(null)


def _is_open(fd: int) -> bool:
    try:
        os.fstat(fd)
        return True
    except OSError:
        return False


def prepare_process() -> None:
    """Make the standard streams safe for the console script (see the module docstring).

    Called once by :func:`rotcli.cli.main.run`, never by :func:`~rotcli.cli.main.main`
    (which tests call with their own streams).
    """
    closed = [fd for fd in (0, 1, 2) if not _is_open(fd)]
    for fd in closed:
        _park(fd)
    encoding = getattr(sys.stderr, "encoding", None) or "utf-8"
    if 0 in closed:
        sys.stdin = io.TextIOWrapper(io.BufferedReader(_ClosedRaw("input", 0)))
    if 1 in closed:
        sys.stdout = io.TextIOWrapper(io.BufferedWriter(_ClosedRaw("output", 1)),
                                      encoding="utf-8")
    else:
        encoding_out = getattr(sys.stdout, "encoding", None) or "utf-8"
        sys.stdout = io.TextIOWrapper(io.BufferedWriter(_StdoutRaw(1, "wb", closefd=False),
                                                        buffer_size=1 << 16),
                                      encoding=encoding_out, errors="backslashreplace",
                                      line_buffering=os.isatty(1))
    sys.stderr = io.TextIOWrapper(io.BufferedWriter(_TolerantRaw(2)), encoding=encoding,
                                  errors="backslashreplace", line_buffering=True,
                                  write_through=True)


def finish_stdout(code: int) -> int:
    """Flush standard output at the end; a failure there is an error (exit 1) if
    nothing else was, and a closed pipe stays a quiet end.  Returns the exit code."""
    try:
        if sys.stdout is not None:
            sys.stdout.flush()
    except BrokenPipeError:
        _park(1)
    except OSError as err:
        _park(1)   # the interpreter's own last flush must not fail again
        if code == 0:
            sys.stderr.write(printable(f"rotcli: error: <stdout>: {err.strerror}") + "\n")
            code = 1
    return code


def _escape(ch: str) -> str:
    if ch in "\n\r\t":
        return {"\n": "\\n", "\r": "\\r", "\t": "\\t"}[ch]
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def _unsafe(ch: str, keep: str) -> bool:
    if ch in keep:
        return False
    import unicodedata   # here: only text that is not printable gets this far

    # Cc: C0, DEL and C1 controls (ESC, CR, BEL, CSI, …); Cf bidi controls reorder text
    category = unicodedata.category(ch)
    return category == "Cc" or (category == "Cf" and ("\u202a" <= ch <= "\u202e"
                                                       or "\u2066" <= ch <= "\u2069"))


def printable(text: str, keep: str = "\t") -> str:
    """``text`` with control characters shown as escapes (``\\x1b``), for messages.

    Examples
    --------
    >>> printable("cannot parse '\\x1b[2J1.5' as a number")
    "cannot parse '\\\\x1b[2J1.5' as a number"
    >>> printable("line one\\nline two")
    'line one\\\\nline two'
    >>> printable("Ω Φ Κ, tabs\\tstay")
    'Ω Φ Κ, tabs\\tstay'
    """
    if text.isprintable():
        return text
    return "".join(_escape(ch) if _unsafe(ch, keep) else ch for ch in text)


class EscapingWriter:
    """A text stream that shows control characters escaped (newlines and tabs pass):
    for click's usage errors, which quote what the user typed."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> int:
        return self.stream.write(printable(text, keep="\t\n"))

    def flush(self) -> None:
        self.stream.flush()

    def __getattr__(self, name):
        return getattr(self.stream, name)
