"""The ``rotcli`` command group and the edge where library errors become exit codes.

Exit codes (SPEC §4): 0 success; 1 bad data (:class:`~rotcli.errors.DataError`,
an unreadable or unwritable file); 2 bad usage (click's own errors).  A
closed pipe (``| head``) ends quietly with 0.  No traceback unless ``--debug``
(or ``ROTCLI_DEBUG=1``).  Warnings go to stderr as ``rotcli: warning: …``.

Sub-commands are imported only when run, so ``rotcli convert`` never pays
for pyproj, rich or the point-file layer it does not use.
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings

import click

from rotcli.cli.version import version_option
from rotcli.cli.streams import EscapingWriter, finish_stdout, prepare_process, printable
from rotcli.errors import DataError, RotcliWarning

__all__ = ["cli", "main", "error_text"]

# name -> (module, attribute, one-line help shown by `rotcli --help`)
COMMANDS = {
    "matrix": ("rotcli.cli.commands.matrix", "matrix", "Print the rotation matrix R."),
    "convert": ("rotcli.cli.commands.convert", "convert",
                "Convert orientations: ΩΦΚ, quaternions, axis–angle, matrices (one or a file)."),
    "transform": ("rotcli.cli.commands.transform", "transform",
                  "Rotate (translate, scale) the points of a file: X = T + s·R·x."),
    "fit": ("rotcli.cli.commands.fit", "fit",
            "Estimate the similarity X ≈ T + s·R·x from pairs of points."),
    "reproject": ("rotcli.cli.commands.reproject", "reproject",
                  "Move points between coordinate reference systems (pyproj)."),
    "enu": ("rotcli.cli.commands.enu", "enu",
            "Geodetic or ECEF points to a local east-north-up frame, and back."),
    "poses": ("rotcli.cli.commands.poses", "poses",
              "Convert camera pose files: COLMAP, OpenSfM, nerfstudio, Metashape, Pix4D, …"),
}


class _ClosedPipe(Exception):
    """stdout was closed by the reader (``| head``): not an error."""


class LazyGroup(click.Group):
    """A group whose commands are imported on first use."""

    def list_commands(self, ctx):
        return [name for name in COMMANDS if _available(name)]

    def get_command(self, ctx, name):
        entry = COMMANDS.get(name)
        if entry is None:
            return None
        module, attr, _ = entry
        try:
            return getattr(importlib.import_module(module), attr)
        except ModuleNotFoundError as err:
            if err.name != module:
                raise
            return None

    def format_commands(self, ctx, formatter):
        rows = [(name, COMMANDS[name][2]) for name in self.list_commands(ctx)]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except BrokenPipeError as err:
            # click would turn EPIPE into exit 1; a closed pipe is a normal end.
            raise _ClosedPipe() from err


def _available(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(COMMANDS[name][0]) is not None


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]},
             epilog="Example:\n\n  rotcli convert --opk 10 20 30 --to quat")
@version_option
@click.option("--debug", is_flag=True, expose_value=False,
              help="Show a Python traceback on errors.")
def cli() -> None:
    """rotcli: the rotations of photogrammetry and surveying.

    R = R_Ω·R_Φ·R_Κ (omega about x, then phi about y, then kappa about z;
    counter-clockwise positive looking from the axis tip to the origin).
    Forward X = T + s·R·x, inverse x = Rᵀ·(X − T)/s.  Quaternions are
    (q0, q1, q2, q3) with q0 the scalar (Hamilton), R = M(q).  Angles in
    degrees unless --units rad|gon.
    """


#: numpy's floating-point warnings ("overflow encountered in multiply", …): never shown;
#: rotcli checks the values itself and says what is wrong with them.
_NUMPY_FLOAT = (r"(invalid value|overflow|divide by zero|underflow) encountered")


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, RotcliWarning):
        click.echo(f"rotcli: warning: {printable(str(message))}", err=True)
    else:   # another library's warning: not dressed up as one of rotcli's
        click.echo(printable(warnings.formatwarning(message, category, filename, lineno,
                                                    line).rstrip(), keep="\t\n"), err=True)


def _one_too_many(err: click.ClickException, args) -> click.ClickException:
    """``--quat 1 0 0 0 -0.5``: click's "no such option '-0'" (or "unexpected extra
    argument") becomes "--quat takes 4 numbers"."""
    from rotcli.cli.orientation import one_too_many

    message = one_too_many(args)
    return click.UsageError(message, ctx=getattr(err, "ctx", None)) if message else err


def _quiet_stdout() -> None:
    # After EPIPE, Python would complain again while flushing stdout at exit.
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def error_text(err: BaseException) -> str:
    """The one line after ``rotcli: error:`` for the errors that mean bad data (exit 1)."""
    if isinstance(err, OSError):
        where = f"{err.filename}: " if getattr(err, "filename", None) else ""
        return printable(f"{where}{err.strerror or err}")
    if isinstance(err, MemoryError):
        return "out of memory"
    return printable(str(err))


def main(argv: list[str] | None = None) -> int:
    """Run rotcli; returns (and, from the console script, exits with) the exit code.

    Called in-process (tests, programs), Ctrl-C unwinds (the temporary ``-o``
    file is removed) and gives 130; the command's own signal handling is
    :mod:`rotcli.startup`.
    """
    args = sys.argv[1:] if argv is None else list(argv)
    debug = os.environ.get("ROTCLI_DEBUG") == "1" or "--debug" in args
    with warnings.catch_warnings():   # restores the warning hooks on the way out
        warnings.simplefilter("always")
        warnings.filterwarnings("ignore", _NUMPY_FLOAT, RuntimeWarning)
        warnings.showwarning = _show_warning
        try:
            result = cli.main(args=args, prog_name="rotcli", standalone_mode=False)
            return result if isinstance(result, int) else 0
        except click.exceptions.Exit as err:
            return err.exit_code
        except click.ClickException as err:
            if isinstance(err, (click.NoSuchOption, click.UsageError)) and not isinstance(
                    err, click.BadParameter):
                err = _one_too_many(err, args)
            err.show(file=EscapingWriter(sys.stderr))
            return err.exit_code
        except (click.Abort, KeyboardInterrupt):
            click.echo("rotcli: interrupted", err=True)
            return 130
        except _ClosedPipe:
            _quiet_stdout()
            return 0
        except (DataError, OSError, MemoryError) as err:
            if debug:
                raise
            click.echo(f"rotcli: error: {error_text(err)}", err=True)
            return 1


def run() -> None:
    """Console-script entry point: the standard streams made safe first."""
    prepare_process()
    sys.exit(finish_stdout(main()))
