"""``rotcli --version``: rotcli's version and those of what it runs on, in one place.

Printed (stdout, exit 0) by the group and by every command::

    rotcli 0.1.0
    engine compiled (the C kernel, rotcli.io._kernel)
    Python 3.11.7
    numpy 2.4.6
    pyproj 3.7.2
    PROJ 9.5.1 (data /…/share/proj; network off)

The pyproj and PROJ lines come from :func:`rotcli.geodesy.proj_versions`
(pyproj is imported only here, on demand, never at start-up); when pyproj is
missing or broken that line says so instead.  Other layers add their lines in
:func:`version_lines`, the one function that builds the text.
"""

from __future__ import annotations

import platform

import click

__all__ = ["version_lines", "version_option", "engine_line"]


def version_lines() -> list[str]:
    """The lines ``rotcli --version`` prints.

    Examples
    --------
    >>> lines = version_lines()
    >>> lines[0].startswith("rotcli "), lines[1].startswith("engine "), lines[2].startswith("Python ")
    (True, True, True)
    """
    import numpy

    from rotcli import __version__

    lines = [f"rotcli {__version__}", engine_line(), f"Python {platform.python_version()}",
             f"numpy {numpy.__version__}"]
    try:
        from rotcli.geodesy import proj_versions
    except ImportError as err:   # pyproj missing: everything but the geodesy still works
        lines.append(f"pyproj not available ({err})")
    else:
        lines += [f"{name} {text}" for name, text in proj_versions()]
    return lines


def engine_line() -> str:
    """Which point-file engine is in use (:func:`rotcli.io.compiled.engine_name`) and why.

    Examples
    --------
    >>> engine_line().split()[1] in ("compiled", "numpy")
    True
    """
    from rotcli.io.compiled import engine_name, kernel_available

    engine = engine_name()
    why = ("the C kernel, rotcli.io._kernel" if engine == "compiled" else
           "forced by ROTCLI_ENGINE=numpy" if kernel_available() else "the C kernel is not built")
    return f"engine {engine} ({why})"


def _print_version(ctx: click.Context, param, value) -> None:
    if not value or ctx.resilient_parsing:
        return
    click.echo("\n".join(version_lines()))
    ctx.exit()


def version_option(func):
    """``--version`` (eager: printed before anything else is checked)."""
    return click.option("--version", is_flag=True, expose_value=False, is_eager=True,
                        callback=_print_version,
                        help="Show the versions of rotcli, Python, numpy, pyproj and PROJ, "
                             "the point-file engine in use, and exit.")(func)
