"""Exceptions and warnings shared by every layer of rotcli.

The library raises these; only the CLI turns them into exit codes and
``rotcli: error: ...`` lines (see :mod:`rotcli.cli.main`).

Glossary
--------
source
    Where a bad value came from: a file name, ``<stdin>``, or an option
    name such as ``--quat``.
line
    1-based physical line number in ``source`` (``None`` when not a file).
column
    Column name (from the header) or 1-based index of the offending field.
value
    The offending text, exactly as read.
"""

from __future__ import annotations

from rotcli.record import record

__all__ = [
    "RotcliError",
    "DataError",
    "Problem",
    "RotcliWarning",
    "GimbalLockWarning",
    "RenormalizedWarning",
]


class RotcliError(Exception):
    """Base class of every error rotcli raises on purpose."""


class DataError(RotcliError, ValueError):
    """Bad data: unparseable number, missing column, bad quaternion or matrix,
    unreadable file.  The CLI exits with code 1.

    ``str(err)`` gives the one-line message of SPEC §4 without the
    ``rotcli: error:`` prefix, e.g.
    ``pts.csv:17: column 'z': cannot parse 'abc' as a number``.

    Examples
    --------
    >>> str(DataError("cannot parse 'abc' as a number", source="pts.csv",
    ...               line=17, column="z"))
    "pts.csv:17: column 'z': cannot parse 'abc' as a number"
    >>> str(DataError("quaternion norm is 0", source="--quat"))
    '--quat: quaternion norm is 0'
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        line: int | None = None,
        column: str | int | None = None,
        value: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.source = source
        self.line = line
        self.column = column
        self.value = value

    def __reduce__(self):
        # Keyword-only fields: rebuild from the message, then restore them
        # (a DataError raised in a worker process must arrive whole).
        return (self.__class__, (self.message,), self.__dict__)

    def located(self, **where) -> "DataError":
        """Return a copy with location fields filled in where still empty."""
        fields = dict(source=self.source, line=self.line, column=self.column, value=self.value)
        for key, val in where.items():
            if fields.get(key) is None:
                fields[key] = val
        return DataError(self.message, **fields)

    def __str__(self) -> str:
        prefix = ""
        if self.source is not None:
            prefix = self.source
            if self.line is not None:
                prefix += f":{self.line}"
            prefix += ": "
        if self.column is not None:
            prefix += f"column {self.column!r}: "
        return prefix + self.message


@record(frozen=True)
class Problem:
    """Why a value is not accepted, in words neutral to the caller.

    ``repair`` names the keyword that would accept the value (``normalize``);
    ``message`` holds ``{repair}`` where its spelling goes: ``normalize=True``
    in the library, ``--normalize`` from the command line.

    Examples
    --------
    >>> p = Problem("norm 2; use {repair} to accept it", "normalize")
    >>> p.text(), p.text(cli=True)
    ('norm 2; use normalize=True to accept it', 'norm 2; use --normalize to accept it')
    """

    message: str
    repair: str | None = None

    def text(self, *, cli: bool = False) -> str:
        """The message with the repair spelled for the library or (``cli``) the CLI."""
        if self.repair is None:
            return self.message
        spelled = "--" + self.repair.replace("_", "-") if cli else f"{self.repair}=True"
        return self.message.format(repair=spelled)


class RotcliWarning(UserWarning):
    """Base class of rotcli's warnings (always printed on stderr, never in data)."""


class GimbalLockWarning(RotcliWarning):
    """|Φ| = 90°: Ω and Κ are not unique; Ω was set to 0."""


class RenormalizedWarning(RotcliWarning):
    """A quaternion or matrix read in was slightly off and has been repaired."""
