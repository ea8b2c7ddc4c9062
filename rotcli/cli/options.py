"""The click options shared by rotcli's commands, defined once here.

Every command composes these decorators; the values they produce are plain
library objects (a :class:`~rotcli.math.rotation.Similarity`, a
:class:`~rotcli.io.PointFileOptions`), so commands stay thin.

Glossary
--------
orientation
    Exactly one of ``--opk``, ``--quat``, ``--axis-angle``, ``--matrix``,
    ``--angle``, ``--params``; resolved by :func:`orientation_from_options`.
point-file options
    ``FILE``, ``-o``, ``-d``, ``--header/--no-header``, ``-c``,
    ``--decimal-comma``, ``--precision``, ``--skip-invalid``.
"""

from __future__ import annotations

import math

import click
import numpy as np

from rotcli.errors import DataError
from rotcli.math.units import AngleUnit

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
    "parse_columns",
]

#: Option names that choose the rotation (exactly one may be given).
ORIENTATION_OPTIONS = ("opk", "quat", "axis_angle", "matrix", "angle", "params")

_UNITS = click.Choice([u.value for u in AngleUnit], case_sensitive=False)


def _compose(*decorators):
    def apply(func):
        for decorator in reversed(decorators):
            func = decorator(func)
        return func
    return apply


def common_options(func):
    """``--version`` and ``--debug`` on every command (``--debug`` is read from the
    command line by :func:`rotcli.cli.main.main`, before click runs)."""
    from rotcli.cli.version import version_option

    return _compose(
        version_option,
        click.option("--debug", is_flag=True, expose_value=False,
                     help="Show a Python traceback on errors."),
    )(func)


def operation_options(func):
    """``--allow-ballpark`` and ``--show-operation``, for commands that write points moved
    between CRSs (``reproject``, ``enu``); see :mod:`rotcli.cli.crsops`."""
    return _compose(
        click.option("--allow-ballpark", is_flag=True,
                     help="Accept a less accurate operation when the best one PROJ knows for "
                          "the CRS pair is not available (a grid is missing); warns with the "
                          "operation used. Without it that is an error naming the grid."),
        click.option("--show-operation", is_flag=True,
                     help="Print the operation PROJ uses (name and accuracy) on stderr."),
    )(func)


def units_options(func):
    """``--units`` (angles read and written) and ``--out-units`` (written, if different)."""
    return _compose(
        click.option("--units", "units", type=_UNITS, default="deg", show_default=True,
                     help="Angle unit of the angles read (and written): deg, rad, gon "
                          "(400 per turn), arcsec or mgon."),
        click.option("--out-units", "out_units", type=_UNITS, default=None,
                     help="Angle unit of the angles written (default: --units)."),
    )(func)


def repair_options(func):
    """``--scalar-last``, ``--normalize``, ``--orthonormalize``."""
    return _compose(
        click.option("--scalar-last", is_flag=True,
                     help="Quaternions are read and written as (x, y, z, w) instead of "
                          "(q0, q1, q2, q3) with q0 the scalar."),
        click.option("--normalize", is_flag=True,
                     help="Accept a quaternion of any non-zero length and normalise it."),
        click.option("--orthonormalize", is_flag=True,
                     help="Replace a matrix that is not orthonormal by the nearest rotation (SVD)."),
    )(func)


def orientation_options(func):
    """The orientation options of SPEC §2 (exactly one is required where used)."""
    return _compose(
        click.option("--opk", nargs=3, type=float, default=None, metavar="Ω Φ Κ",
                     help="Omega phi kappa: R = R_Ω·R_Φ·R_Κ (angles in --units)."),
        click.option("--quat", nargs=4, type=float, default=None, metavar="Q0 Q1 Q2 Q3",
                     help="Unit quaternion, q0 the scalar (X Y Z W with --scalar-last); R = M(q)."),
        click.option("--axis-angle", "axis_angle", nargs=4, type=float, default=None,
                     metavar="AX AY AZ θ",
                     help="Rotation by θ (in --units) about the axis (AX, AY, AZ), right-handed."),
        click.option("--matrix", nargs=9, type=float, default=None, metavar="R11 … R33",
                     help="Rotation matrix, row-major: R11 R12 R13 R21 R22 R23 R31 R32 R33."),
        click.option("--angle", type=float, default=None, metavar="α",
                     help="Plane rotation R(α) for 2-D points (α in --units)."),
        click.option("--params", type=click.Path(dir_okay=False), default=None, metavar="FILE",
                     help="JSON parameter file (from 'rotcli matrix --format json' or 'rotcli fit')."),
        repair_options,
        units_options,
    )(func)


def transform_options(func):
    """``--inverse``, ``--translation``, ``--scale`` (SPEC §1 forward/inverse)."""
    return _compose(
        click.option("--inverse", is_flag=True,
                     help="Apply the inverse: x = Rᵀ·(X − T)/s instead of X = T + s·R·x."),
        click.option("--translation", nargs=3, type=float, default=None, metavar="TX TY TZ",
                     help="Translation T (added after rotation and scale)."),
        click.option("--scale", type=float, default=None, metavar="S",
                     help="Scale s (> 0)."),
    )(func)


def format_option(*choices: str):
    """``--format`` with the given choices; the default (None) means: a table
    on a terminal, plain text when piped."""
    return click.option("--format", "fmt", type=click.Choice(list(choices), case_sensitive=False),
                        default=None,
                        help="Output format (default: a table on a terminal, text when piped).")


def parse_columns(text: str | tuple | None) -> tuple[str | int, ...] | None:
    """``-c x,y,z`` or ``-c 2,3,4`` → names and 1-based indices (a tuple passes as is)."""
    if text is None or isinstance(text, tuple):
        return text
    out: list[str | int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            raise click.BadParameter(f"empty column name in {text!r}", param_hint="'-c'")
        if part.isdigit():
            index = int(part)
            if index < 1:
                raise click.BadParameter("column indices are 1-based", param_hint="'-c'")
            out.append(index)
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
    return _compose(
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
    return _compose(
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


def given_orientations(kwargs: dict) -> list[str]:
    """The orientation options present in ``kwargs``."""
    return [name for name in ORIENTATION_OPTIONS if kwargs.get(name) is not None]


def orientation_from_options(kwargs: dict, *, extra=None):
    """Resolve exactly one orientation option into a Similarity (rotation,
    translation, scale; ``similarity.rotation.planar`` for ``--angle``).

    Pops the orientation, repair and transform options from ``kwargs``.
    ``extra`` is ``(option, rotation)`` for a command's own orientation option
    (``matrix --enu``), counted like the shared ones.  Bad usage (none or
    several) raises click.UsageError (exit 2); bad values (a non-unit
    quaternion, a non-rotation matrix, a scale ≤ 0) raise DataError (exit 1).
    """
    from rotcli.math.rotation import Rotation, Similarity

    given = [_flag(name) for name in given_orientations(kwargs)]
    if extra is not None and extra[1] is not None:
        given.append(extra[0])
    values = {_flag(name): kwargs.pop(name, None) for name in ORIENTATION_OPTIONS}
    units = AngleUnit(kwargs.get("units") or "deg")
    scalar_last = kwargs.pop("scalar_last", False)
    normalize = kwargs.pop("normalize", False)
    orthonormalize = kwargs.pop("orthonormalize", False)
    translation = kwargs.pop("translation", None)
    scale = kwargs.pop("scale", None)
    if len(given) > 1:
        raise click.UsageError("give only one of " + ", ".join(given))
    if not given:
        raise click.UsageError("give one orientation: " + ", ".join(
            _flag(n) for n in ORIENTATION_OPTIONS))
    option = given[0]
    value = values.get(option)
    if option != "--params" and value is not None and not all(
            math.isfinite(v) for v in np.atleast_1d(value)):
        # click's float type accepts "nan" and "inf"; no rotation is made of them.
        raise DataError("expected finite numbers, got "
                        + " ".join(repr(float(v)) for v in np.atleast_1d(value)), source=option)
    if option == "--params":
        from rotcli.io.params import read_params

        for flag, given_value, what in (("--translation", translation, "translation"),
                                        ("--scale", scale, "scale")):
            if given_value is not None:
                raise click.UsageError(f"{flag} cannot be combined with --params "
                                       f"(the parameter file carries the {what})")
        return read_params(value).similarity
    if option == "--opk":
        rotation = Rotation.from_opk(value, units)
    elif option == "--quat":
        rotation = Rotation.from_quat(value, scalar_last=scalar_last, normalize=normalize,
                                      source=option)
    elif option == "--axis-angle":
        rotation = Rotation.from_axis_angle(value[:3], value[3], units, source=option)
    elif option == "--matrix":
        rotation = Rotation.from_matrix(np.reshape(value, (3, 3)), orthonormalize=orthonormalize,
                                        source=option)
    elif option == "--angle":
        rotation = Rotation.from_angle(value, units)
    else:
        rotation = extra[1]
    try:
        return Similarity(rotation, np.zeros(3) if translation is None else translation,
                          1.0 if scale is None else scale)
    except DataError as err:   # the scale is the only value Similarity checks
        raise err.located(source="--scale") from None


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def fan_out_options(func):
    """Several inputs (SPEC §8): ``FILE...`` (or a quoted glob), ``-o``, ``--out-dir``,
    ``--suffix``, ``-j``, ``--scheduler``."""
    return _compose(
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
    return _compose(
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
