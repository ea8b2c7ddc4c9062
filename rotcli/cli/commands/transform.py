"""``rotcli transform``: apply X = T + s·R·x (or its inverse) to every point of a file."""

from __future__ import annotations

import click
import numpy as np

from rotcli.cli.batch import run_points
from rotcli.cli.datum import datum_given, datum_options, resolve_transformation
from rotcli.cli.jobs import Recipe
from rotcli.cli.options import (
    common_options,
    many_files_options,
    orientation_options,
    transform_options,
)
from rotcli.cli.orientation import modifiers_used, orientation_form, refuse_unused
from rotcli.errors import DataError
from rotcli.math.forms import MODIFIERS
from rotcli.record import record

__all__ = ["transform", "TransformRecipe"]

EXAMPLES = """
Examples:

\b
  rotcli transform examples/points.csv --opk 1.2 -0.7 35.5 --translation -500000 -4250000 0
  rotcli transform pts.csv --params fit.json --inverse -o local.csv
  cat pts.txt | rotcli transform --quat 0.5 0.5 0.5 0.5 -c 2,3,4 --precision 3
  rotcli transform plan.csv --angle 12.5 -c e,n
  rotcli transform tile.laz --params fit.json -o tile_grid.laz
  rotcli transform 'tiles/*.laz' --params fit.json --out-dir grid/ -j 8
  rotcli transform ecef.csv --helmert 0 0 4.5 0 0 0.554 0.219 --convention position-vector
  rotcli transform itrf.csv --proj "+proj=helmert +x=0.01 +rz=0.001 +convention=coordinate_frame"
  rotcli transform gnss.csv --helmert 0 0 0 0 0 0 0 --convention coordinate-frame \
      --rates 0 0 0 0.0015 0.0012 0.0012 0 --reference-epoch 2020 --epoch-column epoch
"""


@record(frozen=True)
class TransformRecipe(Recipe):
    """X = T + s·R·x (or the inverse) on the points of one file."""

    similarity: object     # rotcli.math.rotation.Similarity
    inverse: bool = False
    dims = (2, 3)

    def make(self):
        # a PointMap: the engine can run its affine steps in the C kernel's one pass
        from rotcli.math.similarity import SimilarityMap

        return SimilarityMap(self.similarity, self.inverse)

    def check_columns(self, k: int, names, source: str) -> None:
        try:
            self.similarity.check_dim(k, names)
        except DataError as err:
            raise err.located(source=source) from None
        if k == 3 and self.similarity.rotation.planar:
            raise DataError(f"--angle is a plane rotation for 2-D points, but 3 columns were "
                            f"selected ({', '.join(map(str, names))}); use --opk 0 0 ALPHA "
                            "to rotate 3-D points about z, or -c to pick two columns",
                            source=source)


@record(frozen=True)
class DatumRecipe(Recipe):
    """A Helmert or affine transformation (rotcli.math.helmert / affine) on 3-D points,
    with the epoch fixed or, with ``epoch_column``, read per point as a 4th column."""

    operation: object
    inverse: bool = False
    epoch: float | None = None
    epoch_column: str | int | None = None

    @property
    def dims(self):
        return (4,) if self.epoch_column is not None else (3,)

    @property
    def edit(self):
        from rotcli.io import ColumnEdit

        return ColumnEdit(context=1) if self.epoch_column is not None else None

    @property
    def default_columns(self):
        if self.epoch_column is None:
            return None
        from rotcli.io.records import DEFAULT_COLUMNS

        return tuple((*names, self.epoch_column) for names in DEFAULT_COLUMNS)

    def make(self):
        op, inverse, epoch, per_point = (self.operation, self.inverse, self.epoch,
                                         self.epoch_column is not None)
        helmert = hasattr(op, "time_dependent")

        def apply(values: np.ndarray) -> np.ndarray:
            pts = values[:, :3]
            kw = {}
            if helmert:
                kw["epoch"] = values[:, 3] if per_point else epoch
            with np.errstate(invalid="ignore", over="ignore"):
                return op.apply(pts, inverse=inverse, **kw)
        return apply

    def check_columns(self, k: int, names, source: str) -> None:
        if k != self.dims[0]:
            raise DataError(f"a 3-D datum transformation needs 3 coordinate columns, got {k} "
                            f"({', '.join(map(str, names))})", source=source)


@click.command(epilog=EXAMPLES)
@many_files_options
@orientation_options
@datum_options
@click.option("--epoch-column", default=None, metavar="NAME",
              help="Column with each point's epoch (decimal year) for a time-dependent "
                   "transformation; read only.")
@transform_options
@common_options
def transform(inverse, epoch_column, **kwargs):
    """Rotate, scale and translate the points of FILE... (or standard input).

    Forward X = T + s·R·x; --inverse x = Rᵀ·(X − T)/s.  Only the coordinate
    columns change; every other byte of the file comes out as it went in.
    Columns default to x,y,z (or X,Y,Z / E,N,H / easting,northing,height),
    else the first three numeric columns; 2-D points (two columns) take
    --angle or a rotation about z, with TZ = 0.  LAS/LAZ files keep every
    other dimension and record; several files go to --out-dir.
    """
    flag, form, _ = orientation_form(kwargs)
    flag = flag or datum_given(kwargs)
    used = modifiers_used(form) | ({"units"} if kwargs.get("helmert") is not None else set())
    refuse_unused(used, MODIFIERS,
                  f"'transform {flag or ''}' writes points, not angles or quaternions")
    from rotcli.cli.options import parse_columns

    kwargs.pop("out_units", None)
    epoch_spec = None
    if epoch_column is not None:
        cols = parse_columns(epoch_column)
        if len(cols) != 1:
            raise click.BadParameter("give one column", param_hint="'--epoch-column'")
        epoch_spec = cols[0]
    resolved = resolve_transformation(kwargs, epoch_column=epoch_spec)
    kwargs.pop("units", None)
    inverse = inverse != resolved.inverse
    if resolved.similarity is not None:
        # the point columns: the io layer's defaults (x,y,z / X,Y,Z / E,N,H / easting,…)
        run_points(kwargs, TransformRecipe(resolved.similarity, inverse))
        return
    op = resolved.operation
    if getattr(op, "time_dependent", False) and resolved.epoch is None and epoch_spec is None:
        raise click.UsageError("a time-dependent transformation needs the epoch: --epoch T "
                               "or --epoch-column NAME")
    if epoch_spec is not None:
        columns = parse_columns(kwargs.get("columns"))
        if columns is not None:
            if len(columns) != 3:
                raise click.UsageError("-c names the 3 coordinate columns; the epoch column "
                                       "comes from --epoch-column")
            kwargs["columns"] = (*columns, epoch_spec)
        elif isinstance(epoch_spec, int):
            raise click.UsageError("--epoch-column by number needs -c for the coordinates too")
    run_points(kwargs, DatumRecipe(op, inverse, resolved.epoch, epoch_spec))
