"""``rotcli matrix``: print R for one orientation."""

from __future__ import annotations

import click
import numpy as np

from rotcli.cli.options import (
    common_options,
    format_option,
    orientation_options,
    precision_option,
)
from rotcli.cli.datum import (
    as_similarity,
    datum_given,
    datum_options,
    linear_matrix,
    proj_text,
    resolve_transformation,
)
from rotcli.cli.orientation import modifiers_used, orientation_form, refuse_unused
from rotcli.cli.output import echo_rows, format_number, print_table, stdout_is_terminal
from rotcli.math.forms import MODIFIERS

__all__ = ["matrix"]

EXAMPLES = """
Examples:

\b
  rotcli matrix --opk 10 20 30
  rotcli matrix --quat 0.5 0.5 0.5 0.5 --format csv
  rotcli matrix --angle 30
  rotcli matrix --opk 1.2 -0.7 35.5 --translation -500000 -4250000 0 --format json > p.json
  rotcli matrix --enu 9.19 45.46
  rotcli matrix --helmert 0 0 4.5 0 0 0.554 0.219 --convention position-vector --format proj
  rotcli matrix --opk 1.2 -0.7 35.5 --translation -500000 -4250000 0 --format proj
"""


@click.command(epilog=EXAMPLES)
@orientation_options
@click.option("--enu", nargs=2, type=float, default=None, metavar="LON LAT",
              help="The ECEF → local east-north-up rotation at LON LAT (degrees).")
@click.option("--translation", nargs=3, type=float, default=None, metavar="TX TY TZ",
              help="Translation T to put in the JSON parameter file.")
@click.option("--scale", type=float, default=None, metavar="S",
              help="Scale s to put in the JSON parameter file.")
@datum_options
@format_option("text", "csv", "json", "proj")
@precision_option
@common_options
def matrix(fmt, precision, enu, **kwargs):
    """Print the rotation matrix R of one orientation.

    R = R_Ω·R_Φ·R_Κ for --opk; M(q) for --quat (q0 the scalar); Rodrigues for
    --axis-angle; R(α) = [[cos α, −sin α], [sin α, cos α]] for --angle.
    On a terminal: a table with det(R) and max|RᵀR − I|.  Piped: three lines
    of three numbers (two of two for --angle).  --format json writes the
    parameter file with every form of the rotation.
    """
    flag, form, _ = orientation_form(kwargs)
    flag = flag or datum_given(kwargs)
    json = fmt == "json"
    # the JSON parameter file writes angles (ΩΦΚ, axis–angle) and carries T and s
    used = modifiers_used(form) | ({"units", "out_units", "translation", "scale"} if json
                                   else {"precision"})
    if fmt == "proj":
        used |= {"translation", "scale"}
    if kwargs.get("helmert") is not None:
        used.add("units")
    refuse_unused(used, (*MODIFIERS, "translation", "scale", "precision"),
                  f"'matrix {flag or ''}{' --format json' if json else ''}' does not use it",
                  {"translation": "the parameter file (--format json)",
                   "scale": "the parameter file (--format json)",
                   "precision": "numbers printed as text (not --format json)"})
    out_units = kwargs.pop("out_units") or kwargs["units"] or "deg"
    enu_rotation = None
    if enu is not None:
        from rotcli.geodesy import enu_matrix
        from rotcli.math.rotation import Rotation

        enu_rotation = Rotation.from_matrix(enu_matrix(enu[0], enu[1]))
    resolved = resolve_transformation(kwargs, extra=("--enu", enu_rotation))
    if fmt == "proj":
        click.echo(proj_text(resolved))
        return
    if fmt == "json":
        from rotcli.io.params import Params, params_to_json

        click.echo(params_to_json(Params(as_similarity(resolved)), out_units), nl=False)
        return
    m = linear_matrix(resolved)
    planar = m.shape == (2, 2)
    if fmt is None and stdout_is_terminal():
        det = float(np.linalg.det(m))
        err = float(np.max(np.abs(m.T @ m - np.eye(m.shape[0]))))
        rows = [[format_number(v, precision) for v in row] for row in m]
        print_table("R (ΩΦΚ: R = R_Ω·R_Φ·R_Κ)" if not planar else "R(α)", None, rows,
                    caption=f"det(R) = {det!r}   max|RᵀR − I| = {err:.3g}")
        return
    echo_rows(m, precision, sep="," if fmt == "csv" else " ")
