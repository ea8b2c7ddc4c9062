"""``rotcli enu``: geodetic or ECEF points to a local east-north-up frame, and back."""

from __future__ import annotations

import click
import numpy as np

from rotcli.cli.batch import run_points
from rotcli.cli.jobs import Recipe
from rotcli.cli.options import common_options, many_files_options, operation_options
from rotcli.io import GEOGRAPHIC_COLUMNS
from rotcli.record import record

__all__ = ["enu", "EnuRecipe"]

EXAMPLES = """
Examples:

\b
  rotcli enu gnss.csv --origin 9.19 45.46 120 -c lon,lat,h
  rotcli enu ecef.csv --from-crs EPSG:4978 --origin 9.19 45.46 120
  rotcli enu local.csv --origin 9.19 45.46 120 --inverse -c e,n,u
  rotcli enu scan_ecef.laz --from-crs EPSG:4978 --origin 9.19 45.46 120 -o scan_enu.laz
"""

#: Local-frame names, after the geographic and x,y,z names of the io layer.
ENU_COLUMNS = (("e", "n", "u"), ("east", "north", "up"))


@record(frozen=True)
class EnuRecipe(Recipe):
    """Points of one file to the local east-north-up frame at ``origin`` (or back)."""

    origin: tuple
    crs: str
    inverse: bool = False
    allow_ballpark: bool = False
    show_operation: bool = False
    processes = False   # pyproj: a PROJ context must not cross a fork
    default_columns = GEOGRAPHIC_COLUMNS + (("x", "y", "z"),) + ENU_COLUMNS

    def make(self):
        return self.bind(None)

    def bind(self, report):
        from rotcli.cli.crsops import OperationReporter, with_ballpark_hint
        from rotcli.geodesy import from_enu, parse_crs, to_enu
        from rotcli.io import RowResult

        crs = parse_crs(self.crs, option="--from-crs")
        origin, inverse = self.origin, self.inverse
        how = dict(allow_ballpark=self.allow_ballpark,
                   on_operation=OperationReporter(show=self.show_operation, report=report))

        def move(values: np.ndarray):
            if inverse:
                out, invalid = from_enu(values, origin, to_crs=crs, **how)
            else:
                out, invalid = to_enu(values, origin, from_crs=crs, **how)
            return RowResult(values=out, invalid=invalid if invalid.any() else None,
                             invalid_reason="PROJ cannot transform this point")
        return with_ballpark_hint(move)

    def edit_las_header(self, header) -> None:
        from rotcli.geodesy.lascrs import drop_las_crs, set_las_crs

        if self.inverse:
            set_las_crs(header, self.crs)
        else:   # a local frame has no CRS record
            drop_las_crs(header)


@click.command(epilog=EXAMPLES)
@many_files_options
@click.option("--origin", nargs=3, type=float, required=True, metavar="LON LAT H",
              help="Origin of the local frame: longitude, latitude (degrees), ellipsoidal "
                   "height (metres).")
@click.option("--from-crs", default="EPSG:4979", show_default=True,
              help="CRS of the points: geodetic lon/lat/h (EPSG:4979) or ECEF (EPSG:4978).")
@click.option("--inverse", is_flag=True, help="Local east-north-up back to --from-crs.")
@operation_options
@common_options
def enu(origin, from_crs, inverse, allow_ballpark, show_operation, **kwargs):
    """Points to a local east-north-up frame at the origin: x_enu = R_enu·(X_ecef − X0).

    R_enu has the rows e = (−sin λ, cos λ, 0), n = (−sin φ cos λ, −sin φ sin λ,
    cos φ), u = (cos φ cos λ, cos φ sin λ, sin φ) at the origin (PROJ's
    topocentric conversion).  --inverse goes back to --from-crs.  LAS/LAZ
    output in the local frame has no CRS record (--inverse: --from-crs).
    Points in a CRS of another kind (projected, compound) are moved by PROJ
    to the 3-D geographic CRS of their datum first, with the best operation
    PROJ knows (else an error naming the missing grid, unless --allow-ballpark).
    """
    from rotcli.geodesy import parse_crs, to_enu

    crs = parse_crs(from_crs, option="--from-crs")
    # Check the origin (and the CRS's datum) before reading any data.
    to_enu(np.zeros((0, 3)), origin, from_crs=crs)
    run_points(kwargs, EnuRecipe(tuple(origin), from_crs, inverse,
                                 allow_ballpark=allow_ballpark, show_operation=show_operation))
