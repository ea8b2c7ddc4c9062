"""Running a point-file command: the one place that wires the io engine to the terminal.

Commands that stream a point file (``transform``, ``convert FILE``,
``reproject``, ``enu``) build a vectorised function on (n, k) arrays and call
:func:`run_point_file`; this module supplies the stderr reporter, the rich
progress bar (only when stderr is a terminal and the input is a file) and the
closing count of skipped rows.
"""

from __future__ import annotations

import contextlib
import os
import sys
from typing import Callable, Iterator

import click

from rotcli.cli.options import point_file_options_from
from rotcli.cli.streams import printable

__all__ = ["run_point_file", "report_to_stderr", "progress_bar"]


def report_to_stderr(message: str) -> None:
    """Warnings and skipped rows: one line each on stderr, prefixed ``rotcli:``."""
    click.echo(f"rotcli: {printable(message)}", err=True)


@contextlib.contextmanager
def progress_bar(source: str) -> Iterator[Callable[[int], None] | None]:
    """A rich bar over the bytes of ``source`` on stderr; yields ``update(done)`` or None
    (standard input, or stderr not a terminal)."""
    if source == "-" or not _stderr_is_terminal():
        yield None
        return
    try:
        total = os.path.getsize(source)
    except OSError:
        yield None
        return
    from rich.progress import BarColumn, DownloadColumn, Progress, TimeRemainingColumn
    from rich.console import Console

    # No refresh thread (auto_refresh=False): the engine may fork its workers,
    # which is safe only while no other thread runs; the bar is redrawn per chunk.
    with Progress("[progress.description]{task.description}", BarColumn(), DownloadColumn(),
                  TimeRemainingColumn(), console=Console(file=sys.stderr), transient=True,
                  auto_refresh=False) as bar:
        task = bar.add_task(os.path.basename(source), total=total)

        def update(done: int) -> None:
            bar.update(task, completed=done)
            bar.refresh()
        yield update


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def run_point_file(kwargs: dict, transform, *, edit=None, default_columns=None, dims=(3,),
                   on_columns=None, processes=True, numeric_fallback=True):
    """Stream FILE through ``transform`` into ``-o`` with the shared point-file options.

    Pops the point-file options from ``kwargs``; returns the engine's Summary.
    ``processes=False`` keeps the work in threads: for transforms that use
    pyproj, whose PROJ context (an open SQLite database) must not cross a fork.
    """
    from rotcli.io import ColumnEdit, process_points

    source = kwargs.pop("file")
    output = kwargs.pop("output")
    options = point_file_options_from(kwargs)
    extra = {}
    if default_columns is not None:
        extra["default_columns"] = default_columns
    with progress_bar(source) as progress:
        summary = process_points(source, output, transform, options=options,
                                 edit=edit or ColumnEdit(), dims=dims, report=report_to_stderr,
                                 progress=progress, on_columns=on_columns, processes=processes,
                                 numeric_fallback=numeric_fallback,
                                 **extra)
    if summary.skipped:
        noun = "row" if summary.skipped == 1 else "rows"
        report_to_stderr(f"skipped {summary.skipped} invalid {noun}")
    return summary
