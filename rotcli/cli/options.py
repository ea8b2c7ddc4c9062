"""The click options shared by rotcli's commands, defined once here.

Every command composes these decorators; the values they produce are plain
library objects (a :class:`~rotcli.math.rotation.Similarity`, a
:class:`~rotcli.io.PointFileOptions`), so commands stay thin.

Glossary
--------
orientation
    Exactly one of the orientation options (one per rotation form of
    :mod:`rotcli.math.forms`, and ``--params``); defined and resolved in
    :mod:`rotcli.cli.orientation`, re-exported here.
point-file options
    ``FILE``, ``-o``, ``-d``, ``--header/--no-header``, ``-c``,
    ``--decimal-comma``, ``--precision``, ``--skip-invalid``.
"""

from __future__ import annotations

import click

from rotcli.cli.orientation import (
    ORIENTATION_OPTIONS,
    compose_options,
    given_orientations,
    orientation_from_options,
    orientation_options,
    repair_options,
    units_options,
)
from rotcli.errors import DataError

__all__ = [
    "ORIENTATION_OPTIONS",
    "common_options",
    "operation_options",
    "orientation_options",
    "repair_options",
    "units_options",
    "transform_options",
    "format_option",
    "point_file_options",
    "many_files_options",
    "fan_out_options",
    "point_format_options",
    "precision_option",
    "point_file_options_from",
    "orientation_from_options",
    "given_orientations",
    "parse_columns",
    "POINT_FORMAT_OPTIONS",
]

#: The point-file reading options (click destinations) of :func:`point_format_options`.
POINT_FORMAT_OPTIONS = ("delimiter", "header", "columns", "decimal_comma", "skip_invalid")


def common_options(func):
    """``--version`` and ``--debug`` on every command (``--debug`` is read from the
    command line by :func:`rotcli.cli.main.main`, before click runs)."""
    from rotcli.cli.version import version_option

    return compose_options(
        version_option,
        click.option("--debug", is_flag=True, expose_value=False,
                     help="Show a Python traceback on errors."),
    )(func)


def operation_options(func):
    """``--allow-ballpark`` and ``--show-operation``, for commands that write points moved
    between CRSs (``reproject``, ``enu``); see :mod:`rotcli.cli.crsops`."""
    return compose_options(
        click.option("--allow-ballpark", is_flag=True,
                     help="Accept a less accurate operation when the best one PROJ knows for "
                          "the CRS pair is not available (a grid is missing); warns with the "
                          "operation used. Without it that is an error naming the grid."),
        click.option("--show-operation", is_flag=True,
                     help="Print the operation PROJ uses (name and accuracy) on stderr."),
    )(func)


class _TwoOrThree(click.Option):
    """An option of 2 or 3 numbers (``--translation TX TY [TZ]``): click options have
    a fixed count, so the parser takes the first and then up to two more numbers."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("type", click.UNPROCESSED)
        super().__init__(*args, **kwargs)

    def add_to_parser(self, parser, ctx):
        super().add_to_parser(parser, ctx)
        for name in self.opts:
            opt = parser._long_opt.get(name) or parser._short_opt.get(name)
            if opt is None:
                continue
            previous = opt.process

            def process(value, state, _previous=previous):
                values = [value]
                while state.rargs and len(values) < 3 and _is_float(state.rargs[0]):
                    values.append(state.rargs.pop(0))
                _previous(tuple(values), state)
            opt.process = process


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _numbers_2_or_3(ctx, param, value):
    if value is None:
        return None
    values = value if isinstance(value, tuple) else (value,)
    try:
        numbers = tuple(float(v) for v in values)
    except ValueError:
        raise click.BadParameter(f"expected numbers, got {' '.join(map(str, values))}") from None
    if len(numbers) < 2:
        raise click.BadParameter("give TX TY (2-D points) or TX TY TZ")
    return numbers


def transform_options(func):
    """``--inverse``, ``--translation``, ``--scale`` (SPEC §1 forward/inverse).

    ``--translation`` takes TX TY TZ, or TX TY for 2-D points (``--angle``)."""
    return compose_options(
        click.option("--inverse", is_flag=True,
                     help="Apply the inverse: x = Rᵀ·(X − T)/s instead of X = T + s·R·x."),
        click.option("--translation", cls=_TwoOrThree, callback=_numbers_2_or_3, default=None,
                     metavar="TX TY [TZ]",
                     help="Translation T (added after rotation and scale); TX TY for 2-D "
                          "points."),
        click.option("--scale", type=float, default=None, metavar="S",
                     help="Scale s (> 0)."),
    )(func)


def format_option(*choices: str):
    """``--format`` with the given choices; the default (None) means: a table
    on a terminal, plain text when piped."""
    return click.option("--format", "fmt", type=click.Choice(list(choices), case_sensitive=False),
                        default=None,
                        help="Output format (default: a table on a terminal, text when piped).")


def parse_columns(text: str | tuple | None, option: str = "-c") -> tuple[str | int, ...] | None:
    """``-c x,y,z`` or ``-c 2,3,4`` → names and 1-based indices (a tuple passes as is)."""
    if text is None or isinstance(text, tuple):
        return text
    from rotcli.io.lines import column_number, is_column_index   # the one column rule

    out: list[str | int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            raise click.BadParameter(f"empty column name in {text!r}", param_hint="'-c'")
        if is_column_index(part):
            try:
                out.append(column_number(part, option))
            except DataError as err:
                raise click.BadParameter(err.message, param_hint=f"'{option}'") from None
        else:
            out.append(part)
    return tuple(out)


def _delimiter(_ctx, _param, value: str | None) -> str | None:
    if value is None:
        return None
    from rotcli.io import check_delimiter   # the rule lives with the reader

    mapping = {"tab": "\t", "space": " ", "whitespace": " "}
    value = mapping.get(value.lower() if len(value) > 1 else value, value)
    try:
        return check_delimiter(value)
    except DataError:
        raise click.BadParameter(f"{value!r} is not a usable delimiter "
                                 "(use ',', ';', '\\t', 'space' or another single character)"
                                 ) from None


def point_format_options(func):
    """How point files are read: ``-d``, ``--header/--no-header``, ``-c``,
    ``--decimal-comma``, ``--skip-invalid`` (SPEC §3)."""
    return compose_options(
        click.option("-d", "--delimiter", callback=_delimiter, default=None,
                     help="Field delimiter (default: sniffed; '\\t' for tab, 'space' for runs "
                          "of spaces)."),
        click.option("--header/--no-header", "header", default=None,
                     help="Force whether the first non-comment line is a header (default: sniffed)."),
        click.option("-c", "--columns", "columns", default=None, metavar="COLS",
                     help="Columns to read, by name (case-insensitive) or 1-based index, "
                          "comma-separated."),
        click.option("--decimal-comma", is_flag=True,
                     help="Numbers use a decimal comma (e.g. 123,45); written the same way."),
        click.option("--skip-invalid", is_flag=True,
                     help="Drop rows that cannot be read or transformed (each reported on "
                          "stderr), instead of stopping."),
    )(func)


def precision_option(func):
    """``--precision N``: N decimals instead of the shortest exact text."""
    return click.option("--precision", type=click.IntRange(0, 17), default=None, metavar="N",
                        help="Write N decimals (default: the shortest text that reads back "
                             "exactly).")(func)


def point_file_options(func):
    """``FILE`` (or ``-``), ``-o``, ``--precision`` and :func:`point_format_options`."""
    return compose_options(
        # A directory or unreadable FILE is bad data (exit 1), reported by the io layer.
        click.argument("file", required=False, default="-", type=click.Path(allow_dash=True)),
        click.option("-o", "--output", default="-", show_default=True, type=click.Path(
            allow_dash=True, dir_okay=False), help="Output file ('-' for standard output). "
            "Written to a temporary file and renamed at the end."),
        precision_option,
        point_format_options,
    )(func)


def point_file_options_from(kwargs: dict):
    """Build the io layer's PointFileOptions from the click values (and pop them)."""
    from rotcli.io import PointFileOptions  # lazily: the io layer is not needed by every command

    return PointFileOptions(
        delimiter=kwargs.pop("delimiter"),
        header=kwargs.pop("header"),
        columns=parse_columns(kwargs.pop("columns")),
        decimal_comma=kwargs.pop("decimal_comma"),
        precision=kwargs.pop("precision", None),
        skip_invalid=kwargs.pop("skip_invalid"),
    )


def fan_out_options(func):
    """Several inputs (SPEC §8): ``FILE...`` (or a quoted glob), ``-o``, ``--out-dir``,
    ``--suffix``, ``-j``, ``--scheduler``."""
    return compose_options(
        click.argument("files", nargs=-1, type=click.Path(allow_dash=True)),
        click.option("-o", "--output", default=None, type=click.Path(allow_dash=True,
                     dir_okay=False), help="Output file for one input ('-' for standard output, "
                     "the default). Written to a temporary file and renamed at the end."),
        click.option("--out-dir", default=None, type=click.Path(file_okay=False),
                     metavar="DIR", help="Write each output into DIR under its input's name "
                     "(created if missing); needed for several inputs."),
        click.option("--suffix", default="", metavar="TEXT",
                     help="With --out-dir: insert TEXT before the extension (tile.csv -> "
                          "tile_grid.csv with --suffix _grid)."),
        click.option("-j", "--jobs", type=click.IntRange(min=1), default=None, metavar="N",
                     help="Worker processes for several inputs (default: the CPU count)."),
        click.option("--scheduler", default=None, metavar="ADDRESS",
                     help="Run the per-file jobs on this dask.distributed scheduler "
                          "(e.g. tcp://host:8786; needs rotcli[dask] and shared files)."),
    )(func)


def many_files_options(func):
    """Point-file options for several inputs: :func:`fan_out_options`, ``--format``,
    ``--las-scale``, ``--las-offset``, ``--precision`` and :func:`point_format_options`."""
    return compose_options(
        fan_out_options,
        click.option("--format", "file_format", type=click.Choice(["csv", "las"],
                     case_sensitive=False), default=None,
                     help="Point-file format (default: .las/.laz names are LAS/LAZ, others "
                          "delimited text)."),
        click.option("--las-scale", nargs=3, type=float, default=None, metavar="SX SY SZ",
                     help="LAS/LAZ output: scale of the integer coordinates (default: the "
                          "input header's)."),
        click.option("--las-offset", nargs=3, type=float, default=None, metavar="OX OY OZ",
                     help="LAS/LAZ output: offset (default: the header's if every point fits, "
                          "else chosen from the output bounds)."),
        precision_option,
        point_format_options,
    )(func)
