"""``rotcli transform``: apply X = T + s·R·x (or its inverse) to every point of a file."""

from __future__ import annotations

import click
import numpy as np

from dataclasses import dataclass

from rotcli.cli.batch import Recipe, run_points
from rotcli.cli.options import (
    common_options,
    many_files_options,
    orientation_from_options,
    orientation_options,
    transform_options,
)
from rotcli.cli.orientation import modifiers_used, orientation_form, refuse_unused
from rotcli.errors import DataError
from rotcli.math.forms import MODIFIERS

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
"""


@dataclass(frozen=True)
class TransformRecipe(Recipe):
    """X = T + s·R·x (or the inverse) on the points of one file."""

    similarity: object     # rotcli.math.rotation.Similarity
    inverse: bool = False
    dims = (2, 3)

    def make(self):
        similarity, inverse = self.similarity, self.inverse

        def apply(values: np.ndarray) -> np.ndarray:
            # nan/inf coordinates (read as numbers) give nan/inf out, without
            # numpy's "invalid value encountered in matmul" on stderr.
            with np.errstate(invalid="ignore", over="ignore"):
                return similarity.apply(values, inverse=inverse)
        return apply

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


@click.command(epilog=EXAMPLES)
@many_files_options
@orientation_options
@transform_options
@common_options
def transform(inverse, **kwargs):
    """Rotate, scale and translate the points of FILE... (or standard input).

    Forward X = T + s·R·x; --inverse x = Rᵀ·(X − T)/s.  Only the coordinate
    columns change; every other byte of the file comes out as it went in.
    Columns default to x,y,z (or X,Y,Z / E,N,H / easting,northing,height),
    else the first three numeric columns; 2-D points (two columns) take
    --angle or a rotation about z, with TZ = 0.  LAS/LAZ files keep every
    other dimension and record; several files go to --out-dir.
    """
    flag, form, _ = orientation_form(kwargs)
    refuse_unused(modifiers_used(form), MODIFIERS,
                  f"'transform {flag or ''}' writes points, not angles or quaternions")
    kwargs.pop("out_units", None)
    similarity = orientation_from_options(kwargs)
    kwargs.pop("units", None)
    # the point columns: the io layer's defaults (x,y,z / X,Y,Z / E,N,H / easting,…)
    run_points(kwargs, TransformRecipe(similarity, inverse))
