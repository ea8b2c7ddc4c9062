"""``rotcli fit``: estimate X ≈ T + s·R·x from the same points in two systems."""

from __future__ import annotations

import click
import numpy as np

from rotcli.cli.options import (
    common_options,
    format_option,
    parse_columns,
    point_format_options,
    precision_option,
)
from rotcli.cli.output import format_number, format_row, print_table, stdout_is_terminal
from rotcli.errors import DataError
from rotcli.math.units import AngleUnit

__all__ = ["fit", "pair_points"]

EXAMPLES = """
Examples:

\b
  rotcli fit examples/source.csv examples/target.csv
  rotcli fit local.csv utm.csv --id id -o params.json --residuals res.csv
  rotcli transform local.csv --params params.json      # reproduces the fitted target
  rotcli fit plan_local.csv plan_grid.csv -c e,n --precision 3       # 2-D: a, b, θ, s
  rotcli fit local.csv utm.csv --format proj           # the PROJ +proj=helmert step
"""

_UNITS = click.Choice([u.value for u in AngleUnit], case_sensitive=False)


@click.command(epilog=EXAMPLES)
@click.argument("source", type=click.Path(allow_dash=True))
@click.argument("target", type=click.Path(allow_dash=True))
@click.option("--id", "id_column", default=None, metavar="NAME",
              help="Pair points by this column (name or 1-based index, in both files) "
                   "instead of by row order.")
@click.option("--by-order", is_flag=True,
              help="Pair points by row order, even when both files share an id column.")
@click.option("--no-scale", is_flag=True, help="Fix s = 1 (a rigid motion).")
@click.option("--weights", "weights_column", default=None, metavar="COL",
              help="Column of SOURCE with a weight (≥ 0) for each pair.")
@click.option("--target-columns", default=None, metavar="COLS",
              help="Coordinate columns of TARGET (default: as -c, or the defaults).")
@click.option("--units", type=_UNITS, default="deg", show_default=True,
              help="Angle unit of the ΩΦΚ written.")
@click.option("-o", "--output", "params_out", default=None, type=click.Path(dir_okay=False),
              help="Write the parameter file (JSON) here.")
@click.option("--residuals", "residuals_out", default=None,
              type=click.Path(allow_dash=True, dir_okay=False),
              help="Write a point file of id, dx, dy, dz, |d| here.")
@click.option("--2d", "planar", is_flag=True,
              help="Fit the 2-D similarity (a, b, θ, s) on the first two coordinates "
                   "(the default when two columns are read).")
@click.option("--outlier-k", type=click.FloatRange(min=0, min_open=True), default=3.0,
              show_default=True, metavar="K",
              help="Flag a pair when a residual component exceeds K·σ₀.")
@format_option("text", "json", "proj")
@precision_option
@point_format_options
@common_options
def fit(source, target, id_column, by_order, no_scale, weights_column, target_columns, units,
        params_out, residuals_out, planar, outlier_k, fmt, precision, **kwargs):
    """Fit the similarity X ≈ T + s·R·x mapping SOURCE points onto TARGET points.

    Closed-form least squares (Umeyama's SVD method, equivalent to Horn's
    unit quaternions); det R = +1 always, never a reflection.  Points pair by
    --id; without it, by a column both files share (same name, not a
    coordinate, unique values in both; said on stderr); else, or with
    --by-order, by row order.  Prints R (as ΩΦΚ in --units and as a quaternion),
    T, s, σ₀ with its redundancy (3n − 7), the standard deviation of every
    parameter, the RMSE (horizontal and vertical too), the largest residual
    and each point's residual, flagged when a component exceeds K·σ₀.  Two
    columns (or --2d): the 2-D similarity, redundancy 2n − 4.
    """
    from rotcli.record import replace

    from rotcli.cli.options import point_file_options_from
    from rotcli.io import read_points, source_name
    if source == "-" and target == "-":
        raise click.UsageError("SOURCE and TARGET cannot both be standard input")
    _check_outputs(source, target, params_out, residuals_out)
    if by_order and id_column is not None:
        raise click.UsageError("--by-order and --id choose the pairing two ways: give one")
    id_spec = _one_column(id_column, "--id")
    auto_pair = id_spec is None and not by_order
    # A file may be read twice (coordinates, then weights or a shared id column):
    # standard input can be read only once, so keep it in memory.
    source = _rereadable(source, weights_column is not None or auto_pair)
    target = _rereadable(target, auto_pair)
    options = point_file_options_from(kwargs)
    from rotcli.cli.pointfile import report_to_stderr

    tgt_options = options
    if target_columns is not None:
        tgt_options = replace(options, columns=parse_columns(target_columns))

    def read_both(ident, report=report_to_stderr):
        tables = []
        for path, opts in ((source, options), (target, tgt_options)):
            if not isinstance(path, str):
                path.seek(0)
            tables.append(read_points(path, options=opts, dims=(2, 3), id_column=ident,
                                      report=report))
        return tables

    src, tgt = read_both(id_spec)
    if auto_pair:
        shared = _shared_id(src, tgt, exclude=(weights_column,), read_both=read_both)
        if shared is not None:
            id_spec, src, tgt = shared
            report_to_stderr(f"pairing points by the column {id_spec!r} that both files share "
                             "(--by-order pairs by row order)")
    weights = None
    if weights_column is not None:
        wcol = _one_column(weights_column, "--weights")
        if not isinstance(source, str):
            source.seek(0)
        wtab = read_points(source, options=replace(options, columns=(wcol,)), dims=(1,))
        weights = _align_by_line(wtab, src, "--weights")
    try:
        ids, x, X, w = pair_points(src, tgt, by_id=id_spec is not None, weights=weights)
    except DataError as err:
        if id_column is not None or id_spec is None:
            raise
        raise DataError(f"{err.message} (paired by the shared column {id_spec!r}; --by-order "
                        "pairs by row order)", source=err.source, line=err.line,
                        column=err.column) from None
    if x.shape[1] != X.shape[1]:
        raise DataError(f"SOURCE has {x.shape[1]} coordinate columns and TARGET has "
                        f"{X.shape[1]}: give both the same (-c, --target-columns), or --2d",
                        source=f"{source_name(source)}, {source_name(target)}")
    planar = planar or x.shape[1] == 2
    try:
        report = _fit(x, X, w, ids, planar=planar, with_scale=not no_scale,
                      outlier_k=outlier_k, units=AngleUnit(units), precision=precision)
    except DataError as err:
        # degenerate geometry is about the pair of files: name both
        raise err.located(source=f"{source_name(source)}, {source_name(target)}") from None
    from rotcli.cli.fitreport import write_fit_outputs

    write_fit_outputs(report, fmt, params_out, residuals_out)


def _fit(x, X, w, ids, *, planar, with_scale, outlier_k, units, precision):
    """Fit in 3-D or 2-D, with the statistics; the FitReport that prints it."""
    from rotcli.cli.fitreport import FitReport
    from rotcli.math.fit import fit_similarity
    from rotcli.math.fit2d import fit_plane_similarity
    from rotcli.math.fitstats import plane_statistics, similarity_statistics
    from rotcli.math.rotation import Rotation, Similarity

    if planar:
        x, X = x[:, :2], X[:, :2]
        result = fit_plane_similarity(x, X, weights=w, with_scale=with_scale)
        stats = plane_statistics(x, result.residuals, result.angle, result.scale, weights=w,
                                 with_scale=with_scale, outlier_k=outlier_k)
        similarity = Similarity(Rotation.from_angle(result.angle, "rad"),
                                [*result.translation, 0.0], result.scale)
    else:
        result = fit_similarity(x, X, weights=w, with_scale=with_scale)
        stats = similarity_statistics(x, result.residuals, result.matrix, result.scale,
                                      weights=w, with_scale=with_scale, outlier_k=outlier_k)
        similarity = Similarity(Rotation.from_matrix(result.matrix), result.translation,
                                result.scale)
    extent = float(np.sqrt(((x - x.mean(axis=0)) ** 2).sum(axis=1)).max())
    return FitReport(planar=planar, similarity=similarity, result=result, stats=stats, ids=ids,
                     units=units, precision=precision, extent=extent)


def _check_outputs(source, target, params_out, residuals_out) -> None:
    """Never write a parameter or residual file over an input (or both into one file)."""
    from rotcli.io import check_not_input

    for output in (params_out, residuals_out):
        if output is not None:
            check_not_input(output, source, target)
    if params_out is not None and residuals_out not in (None, "-"):
        try:
            check_not_input(residuals_out, params_out)
        except DataError:
            raise DataError("-o and --residuals name the same file",
                            source=residuals_out) from None


def _rereadable(path, needed: bool):
    """Standard input as an in-memory file when it may be read more than once."""
    if path != "-" or not needed:
        return path
    import io
    import sys

    return io.BytesIO(sys.stdin.buffer.read())


def _shared_id(src, tgt, *, exclude, read_both):
    """``(name, src, tgt)`` re-read with the first column both files share, or None.

    A candidate is a header name present in both files (case-insensitively, in
    SOURCE's order) that is not a coordinate column of either file (nor in
    ``exclude``) and whose values are unique in each file.
    """
    coords = {str(n).lower() for n in (*src.names, *tgt.names)}
    coords |= {str(n).lower() for n in exclude if n is not None}
    in_target = {n.lower() for n in tgt.header}
    seen = set()
    for name in src.header:
        key = name.lower()
        if (key in coords or key not in in_target or key in seen or not key.strip()
                or key.strip().isdigit()):   # a number would be read as a column index
            continue
        seen.add(key)
        # skipped rows were reported by the first reading already
        s2, t2 = read_both(name, report=lambda msg: None)
        if all(len(set(t.ids.tolist())) == len(t.ids) for t in (s2, t2)):
            return name, s2, t2
    return None


def _one_column(text: str | None, option: str):
    if text is None:
        return None
    cols = parse_columns(text, option)
    if len(cols) != 1:
        raise click.BadParameter("give one column", param_hint=f"'{option}'")
    return cols[0]


def _align_by_line(wtab, src, option: str) -> np.ndarray:
    """Weights read in a second pass, matched to the coordinate rows by line number."""
    if len(wtab.lines) == 0:   # a file without data rows reads as shape (0, 0)
        return np.zeros(len(src.lines))
    by_line = dict(zip(wtab.lines.tolist(), wtab.values[:, 0].tolist()))
    missing = [line for line in src.lines.tolist() if line not in by_line]
    if missing:
        raise DataError(f"no weight on this line ({option})", source=src.source_name,
                        line=missing[0])
    return np.array([by_line[line] for line in src.lines.tolist()])


def pair_points(src, tgt, *, by_id: bool, weights=None):
    """(ids, source (N,k), target (N,k), weights) paired by row order or by id."""
    # a file without data rows reads as shape (0, 0): make it (0, 3)
    src_values, tgt_values = (np.reshape(t.values, (len(t.values), -1)) if np.size(t.values)
                              else np.zeros((0, 3)) for t in (src, tgt))
    if not by_id:
        if len(src_values) != len(tgt_values):
            raise DataError(f"SOURCE has {len(src_values)} points and TARGET has "
                            f"{len(tgt_values)}: pairing by row order needs the same number "
                            "(or pair by a shared column with --id)")
        ids = [str(i + 1) for i in range(len(src_values))]
        return ids, src_values, tgt_values, weights
    for table in (src, tgt):
        seen: dict[str, int] = {}
        for ident, line in zip(table.ids.tolist(), table.lines.tolist()):
            if ident in seen:
                raise DataError(f"id {ident!r} appears twice (first on line {seen[ident]})",
                                source=table.source_name, line=line)
            seen[ident] = line
    tgt_index = {ident: i for i, ident in enumerate(tgt.ids.tolist())}
    src_ids = src.ids.tolist()
    unmatched = [(ident, line) for ident, line in zip(src_ids, src.lines.tolist())
                 if ident not in tgt_index]
    if unmatched:
        ident, line = unmatched[0]
        raise DataError(f"id {ident!r} is not in {tgt.source_name} "
                        f"({len(unmatched)} unmatched id{'s' if len(unmatched) != 1 else ''})",
                        source=src.source_name, line=line)
    extra = set(tgt_index) - set(src_ids)
    if extra:
        first = min(extra, key=lambda ident: tgt_index[ident])
        raise DataError(f"id {first!r} is not in {src.source_name} "
                        f"({len(extra)} unmatched id{'s' if len(extra) != 1 else ''})",
                        source=tgt.source_name, line=int(tgt.lines[tgt_index[first]]))
    order = np.array([tgt_index[ident] for ident in src_ids], dtype=np.intp)
    return [str(i) for i in src_ids], src_values, tgt_values[order], weights
