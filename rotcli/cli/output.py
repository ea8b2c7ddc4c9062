"""Writing results: plain full-precision text when piped, rich tables on a terminal.

Conventions
-----------
- Plain numbers are the shortest text that reads back to the same float
  (Python's ``repr``); ``--precision N`` gives N decimals; never a negative
  zero (:mod:`rotcli.numformat`, the rule of every writer).
- rich is imported only when a table is drawn (stdout is a terminal), so
  pipelines never pay for it; data never carries colour codes.
"""

from __future__ import annotations

import sys
from typing import Iterable, Sequence

import click

from rotcli.numformat import format_float

__all__ = ["format_number", "format_row", "stdout_is_terminal", "echo_rows", "print_table"]


def format_number(value: float, precision: int | None = None) -> str:
    """Shortest round-trip text (or N decimals) of one float; no negative zero
    (the one rule, :func:`rotcli.numformat.format_float`)."""
    return format_float(value, precision)


def format_row(values: Iterable[float], precision: int | None = None, sep: str = " ") -> str:
    return sep.join(format_number(v, precision) for v in values)


def stdout_is_terminal() -> bool:
    try:
        return sys.stdout.isatty()
    except (AttributeError, ValueError):
        return False


def echo_rows(rows: Iterable[Sequence[float]], precision: int | None = None, sep: str = " ") -> None:
    for row in rows:
        click.echo(format_row(row, precision, sep))


def print_table(title: str, header: Sequence[str] | None, rows: Sequence[Sequence[str]],
                caption: str | None = None) -> None:
    """A rich table on stdout (a terminal)."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, caption=caption, show_header=header is not None)
    for name in header or [""] * (len(rows[0]) if rows else 0):
        table.add_column(name, justify="right")
    for row in rows:
        table.add_row(*row)
    Console().print(table)
