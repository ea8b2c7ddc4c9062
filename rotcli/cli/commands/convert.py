"""``rotcli convert``: one orientation given as options, or a file of them (one per row).

Every form comes from the registry (:mod:`rotcli.math.forms`); a single value
and a file row go through the same validator and converters.
"""

from __future__ import annotations

import click

from rotcli.cli.options import (
    POINT_FORMAT_OPTIONS,
    common_options,
    format_option,
    given_orientations,
    orientation_options,
    point_file_options,
)
from rotcli.cli.orientation import (
    FormType,
    check_stray_value,
    form_options_from,
    modifiers_used,
    orientation_form,
    refuse_unused,
)
from rotcli.cli.datum import (
    as_similarity,
    datum_given,
    datum_options,
    proj_text,
    refuse_datum_modifiers,
    resolve_transformation,
)
from rotcli.cli.output import format_row
from rotcli.cli.rows import target_forms, target_names
from rotcli.math import forms

__all__ = ["convert", "ATTITUDES"]

#: Camera attitudes (yaw/pitch/roll, DJI gimbal) that convert reads and writes besides
#: the rotation forms; to or from a rotation form they need a CRS and positions.
ATTITUDES = ("ypr", "gimbal")
_SPECIFIC = ("keep", "crs", "position_columns", "position_crs")
_PURPOSES = {
    **{name: "files (convert FILE --from ...)" for name in (*POINT_FORMAT_OPTIONS, "keep")},
    **{name: "--from/--to ypr or gimbal" for name in ("crs", "position_columns", "position_crs")},
    "precision": "numbers written as text (not --format json)",
}

EXAMPLES = """
Examples:

\b
  rotcli convert --opk 10 20 30 --to quat
  rotcli convert --quat 0.5 0.5 0.5 0.5 --to opk --out-units gon
  rotcli convert --matrix 0 -1 0 1 0 0 0 0 1 --to all
  rotcli convert --euler ZYX 30 10 5 --to euler:zxz
  rotcli convert --opk 10 20 30 --to rotvec
  rotcli convert poses.csv --from opk --to quat -c omega,phi,kappa -o poses_q.csv
"""


@click.command(epilog=EXAMPLES)
@orientation_options
@click.option("--from", "from_", type=FormType(ATTITUDES), default=None,
              help="Batch mode: the form of the orientation columns of FILE.")
@click.option("--to", "to", type=FormType(("all", *ATTITUDES)), default=None,
              help="Form to write: " + ", ".join(forms.form_names()) + ", all (the first four) "
                   "or ypr/gimbal (single value: default all).")
@format_option("text", "csv", "json", "proj")
@datum_options
@click.option("--keep", is_flag=True, help="Batch: keep the input columns; new ones follow them.")
@click.option("--crs", default=None, help="ypr/gimbal: the projected world CRS of ΩΦΚ.")
@click.option("--position-columns", default=None, metavar="X,Y",
              help="ypr/gimbal: columns of each camera's position (in --crs, or in --position-crs).")
@click.option("--position-crs", default=None,
              help="ypr/gimbal: CRS of the position columns (e.g. EPSG:4326 for lon,lat).")
@point_file_options
@common_options
def convert(from_, to, fmt, keep, crs, position_columns, position_crs, **kwargs):
    """Convert orientations between ΩΦΚ, quaternions, axis–angle, matrices,
    rotation vectors and Euler angles of any axis sequence.

    Single value: give one orientation option and --to; the result is printed
    as plain numbers (q0 q1 q2 q3 for quat; Ω Φ Κ; AX AY AZ θ; three rows of
    R).  Batch: give FILE (or '-') and --from; each row's orientation columns
    are replaced, at the same place, by the new ones (--keep keeps them).
    Quaternions are written with q0 ≥ 0; axis–angle with θ in [0°, 180°].
    """
    if from_ is None:
        check_stray_value(kwargs)
        if kwargs["file"] != "-":
            raise click.UsageError("a FILE needs --from (the form of its orientation columns)")
        _single(to or "all", fmt, kwargs)
        return
    if given_orientations(kwargs) or datum_given(kwargs):
        raise click.UsageError("give either an orientation option or --from with a FILE, not both")
    refuse_datum_modifiers(kwargs)
    if to is None:
        raise click.UsageError("--from needs --to")
    if fmt is not None:
        raise click.UsageError("--format applies to single values; a file keeps its own layout")
    attitude = from_ in ATTITUDES or to in ATTITUDES
    read = None if from_ in ATTITUDES else from_
    written = [] if to in ATTITUDES else list(target_forms(to))
    used = modifiers_used(read, written)
    if attitude:
        used |= {"units", "out_units"}
    refuse_unused(used | ({"crs", "position_columns", "position_crs"} if attitude else set()),
                  (*forms.MODIFIERS, "crs", "position_columns", "position_crs"),
                  f"'convert --from {from_} --to {to}' does not use it", _PURPOSES)
    if attitude:
        from rotcli.cli.attitude import convert_attitude_file

        convert_attitude_file(from_, to, keep=keep, crs=crs, position_columns=position_columns,
                              position_crs=position_crs, kwargs=kwargs)
        return
    from rotcli.cli.rows import convert_file

    convert_file(from_, to, keep=keep, kwargs=kwargs)


def _single(to: str, fmt: str | None, kwargs: dict) -> None:
    if to in ATTITUDES:
        raise click.UsageError(f"--to {to} works on files of camera positions: "
                               "give FILE, --from opk and --crs")
    flag, form, _ = orientation_form(kwargs)
    flag = flag or datum_given(kwargs)
    written = () if fmt == "proj" else ("opk", "axis-angle") if fmt == "json" \
        else target_forms(to)
    candidates = (*forms.MODIFIERS, *POINT_FORMAT_OPTIONS, *_SPECIFIC, "precision")
    used = modifiers_used(form, written) | ({"units"} if fmt == "json" else set())
    if kwargs.get("helmert") is not None:
        used.add("units")
    if fmt not in ("json", "proj"):
        used.add("precision")
    refuse_unused(used, candidates, f"'convert {flag or ''}' on one value does not use it",
                  _PURPOSES)
    options = form_options_from(kwargs)
    precision = kwargs.get("precision")
    output = kwargs.get("output")
    resolved = resolve_transformation(kwargs)
    if fmt == "proj":
        _emit(proj_text(resolved) + "\n", output)
        return
    similarity = as_similarity(resolved)
    if fmt == "json":
        from rotcli.io.params import Params, params_to_json

        units = options.out_units or options.units or "deg"
        _emit(params_to_json(Params(similarity), units), output)
        return
    matrices = similarity.rotation.as_matrix().reshape(1, 3, 3)
    values = {t: forms.from_matrices(t, matrices, options)[0][0] for t in target_forms(to)}
    lines: list[str] = []
    if fmt == "csv":
        lines.append(",".join(target_names(to, options.scalar_last)))
        lines.append(",".join(format_row(v, precision, ",") for v in values.values()))
    else:
        for name, row in values.items():
            if name == "matrix" and to != "all":
                lines.extend(format_row(r, precision) for r in row.reshape(3, 3))
            else:
                lines.append((f"{name} " if to == "all" else "") + format_row(row, precision))
    _emit("".join(line + "\n" for line in lines), output)


def _emit(text: str, output: str | None) -> None:
    """Write the single-value result to stdout, or atomically to ``-o FILE``."""
    if output is None or output == "-":
        click.echo(text, nl=False)
        return
    from rotcli.io.atomic import atomic_output

    with atomic_output(output) as fh:
        fh.write(text.encode("utf-8"))
