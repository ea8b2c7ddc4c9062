"""``rotcli reproject``: move the points of a file between CRSs (pyproj, always x/y = east/north)."""

from __future__ import annotations

import click
import numpy as np

from dataclasses import dataclass

from rotcli.cli.batch import Recipe, run_points
from rotcli.cli.options import common_options, many_files_options
from rotcli.errors import DataError
from rotcli.io import DEFAULT_COLUMNS, GEOGRAPHIC_COLUMNS

__all__ = ["reproject", "ReprojectRecipe"]

EXAMPLES = """
Examples:

\b
  rotcli reproject lonlat.csv --from-crs EPSG:4326 --to-crs EPSG:32633 -c lon,lat
  rotcli reproject utm.csv --from-crs EPSG:25832 --to-crs EPSG:4937 --precision 9
  rotcli reproject pts.txt --from-crs "+proj=utm +zone=33 +ellps=GRS80" --to-crs EPSG:4258
  rotcli reproject tile.laz --from-crs EPSG:32633 --to-crs EPSG:25833 -o tile_etrs.laz
"""


@dataclass(frozen=True)
class ReprojectRecipe(Recipe):
    """pyproj from one CRS to another (always x/y = east/north) on the points of one file."""

    from_crs: str
    to_crs: str
    units: str = "m"
    dims = (2, 3)
    processes = False   # pyproj: a PROJ context must not cross a fork
    default_columns = DEFAULT_COLUMNS + GEOGRAPHIC_COLUMNS

    def make(self):
        from rotcli.geodesy import parse_crs, reproject as reproject_points
        from rotcli.io import RowResult

        source_crs = parse_crs(self.from_crs, option="--from-crs")
        target_crs = parse_crs(self.to_crs, option="--to-crs")

        def move(values: np.ndarray):
            out, invalid = reproject_points(values, source_crs, target_crs)
            return RowResult(values=out, invalid=invalid if invalid.any() else None,
                             invalid_reason="PROJ cannot transform this point")
        return move

    def check_columns(self, k: int, names, source: str) -> None:
        from rotcli.geodesy import parse_crs

        # PROJ would give x, y, z; two columns cannot hold a geocentric point.
        if k == 2 and (parse_crs(self.from_crs).is_geocentric
                       or parse_crs(self.to_crs).is_geocentric):
            raise DataError(f"2-D points ({', '.join(map(str, names))}) cannot be moved to or "
                            "from a geocentric CRS: give three columns (-c)", source=source)

    def edit_las_header(self, header) -> None:
        from rotcli.geodesy.lascrs import set_las_crs

        set_las_crs(header, self.to_crs)



@click.command(epilog=EXAMPLES)
@many_files_options
@click.option("--from-crs", required=True, help="CRS of the points (anything pyproj accepts).")
@click.option("--to-crs", required=True, help="CRS to write the points in.")
@common_options
def reproject(from_crs, to_crs, **kwargs):
    """Move the points of FILE... (or standard input) from one CRS to another.

    Axis order is always x = easting/longitude, y = northing/latitude, z =
    height (pyproj's always_xy), whatever the CRS definition says.  2-D and
    3-D points.  A point PROJ cannot transform is an error naming its line,
    or dropped with --skip-invalid.  PROJ's network stays as you set it
    (off unless PROJ_NETWORK=ON).  LAS/LAZ files get --to-crs as their CRS
    record.
    """
    from rotcli.geodesy import parse_crs, transformer
    source_crs = parse_crs(from_crs, option="--from-crs")
    target_crs = parse_crs(to_crs, option="--to-crs")
    transformer(source_crs, target_crs)  # fail on "no operation" before reading any data
    recipe = ReprojectRecipe(from_crs, to_crs, units="deg" if target_crs.is_geographic else "m")
    run_points(kwargs, recipe)
