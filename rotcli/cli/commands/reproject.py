"""``rotcli reproject``: move the points of a file between CRSs (pyproj, always x/y = east/north)."""

from __future__ import annotations

import click
import numpy as np

from rotcli.cli.batch import run_points
from rotcli.cli.jobs import Recipe
from rotcli.cli.options import common_options, many_files_options, operation_options
from rotcli.errors import DataError
from rotcli.io import DEFAULT_COLUMNS, GEOGRAPHIC_COLUMNS
from rotcli.record import record

__all__ = ["reproject", "ReprojectRecipe"]

EXAMPLES = """
Examples:

\b
  rotcli reproject lonlat.csv --from-crs EPSG:4326 --to-crs EPSG:32633 -c lon,lat
  rotcli reproject utm.csv --from-crs EPSG:25832 --to-crs EPSG:4937 --precision 9
  rotcli reproject pts.txt --from-crs "+proj=utm +zone=33 +ellps=GRS80" --to-crs EPSG:4258
  rotcli reproject tile.laz --from-crs EPSG:32633 --to-crs EPSG:25833 -o tile_etrs.laz
  rotcli reproject gnss.csv --from-crs EPSG:4979 --to-crs EPSG:32632+5773 --show-operation
"""


@record(frozen=True)
class ReprojectRecipe(Recipe):
    """pyproj from one CRS to another (always x/y = east/north) on the points of one file."""

    from_crs: str
    to_crs: str
    units: str = "m"
    allow_ballpark: bool = False
    show_operation: bool = False
    dims = (2, 3)
    processes = False   # pyproj: a PROJ context must not cross a fork
    default_columns = DEFAULT_COLUMNS + GEOGRAPHIC_COLUMNS

    def make(self):
        return self.bind(None)

    def bind(self, report):
        from rotcli.cli.crsops import OperationReporter, area_notices, with_ballpark_hint
        from rotcli.geodesy import geographic, network_enabled, parse_crs
        from rotcli.geodesy import reproject as reproject_points
        from rotcli.io import RowResult

        source_crs = parse_crs(self.from_crs, option="--from-crs")
        target_crs = parse_crs(self.to_crs, option="--to-crs")
        reporter = OperationReporter(show=self.show_operation, report=report)
        notices = area_notices([(source_crs, "--from-crs"), (target_crs, "--to-crs")])
        cannot = "PROJ cannot transform this point"
        if network_enabled():
            cannot += " (PROJ_NETWORK is on: a grid it needs may have failed to download)"
        allow = self.allow_ballpark

        def move(values: np.ndarray):
            # where the points are: the area their operation is judged for, and checked
            # against both CRSs' areas of use (one conversion, used twice)
            lonlat = geographic(values, source_crs)
            out, invalid = reproject_points(values, source_crs, target_crs,
                                            allow_ballpark=allow, on_operation=reporter,
                                            lonlat=lonlat)
            return RowResult(values=out, invalid=invalid if invalid.any() else None,
                             invalid_reason=cannot, notices=notices(lonlat))
        return with_ballpark_hint(move)

    def bind_las(self, report, header, source: str):
        """--from-crs, or the file's CRS record when it is not given (and a warning when
        the two differ)."""
        from rotcli.record import replace

        from rotcli.geodesy import parse_crs
        from rotcli.geodesy.lascrs import las_crs

        try:
            recorded = las_crs(header)
        except DataError as err:
            raise err.located(source=source) from None
        if self.from_crs is None:
            if recorded is None:
                raise DataError("the file has no CRS record: give --from-crs", source=source)
            return replace(self, from_crs=recorded.to_wkt()).bind(report)
        given = parse_crs(self.from_crs, option="--from-crs")
        if recorded is not None and report is not None and not recorded.equals(
                given, ignore_axis_order=True):
            report(f"warning: {source}: its CRS record is {recorded.name!r}, not --from-crs "
                   f"{given.name!r}; the points are read in --from-crs")
        return self.bind(report)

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
@click.option("--from-crs", default=None,
              help="CRS of the points (anything pyproj accepts); LAS/LAZ: default the file's "
                   "CRS record.")
@click.option("--to-crs", required=True, help="CRS to write the points in.")
@operation_options
@common_options
def reproject(from_crs, to_crs, allow_ballpark, show_operation, **kwargs):
    """Move the points of FILE... (or standard input) from one CRS to another.

    Axis order is always x = easting/longitude, y = northing/latitude, z =
    height (pyproj's always_xy), whatever the CRS definition says.  2-D and
    3-D points.  A point PROJ cannot transform is an error naming its line,
    or dropped with --skip-invalid.  PROJ's network stays as you set it
    (off unless PROJ_NETWORK=ON).  LAS/LAZ files get --to-crs as their CRS
    record.

    The operation must be the best one PROJ knows for the points' area: when
    it needs a grid that is not installed (a geoid model, say), that is an
    error naming the grid, unless --allow-ballpark.  Points outside the area
    of use of --from-crs or --to-crs are warned about (once per file).
    """
    from rotcli.cli.batch import expand_inputs
    from rotcli.cli.jobs import is_las
    from rotcli.geodesy import parse_crs, transformer

    target_crs = parse_crs(to_crs, option="--to-crs")
    if from_crs is None:
        fmt = kwargs.get("file_format")
        if not all(is_las(p, fmt and fmt.lower()) for p in expand_inputs(kwargs["files"])):
            raise click.UsageError("give --from-crs (only LAS/LAZ files carry a CRS record)")
    else:
        source_crs = parse_crs(from_crs, option="--from-crs")
        transformer(source_crs, target_crs)  # fail on "no operation" before reading any data
    recipe = ReprojectRecipe(from_crs, to_crs, units="deg" if target_crs.is_geographic else "m",
                             allow_ballpark=allow_ballpark, show_operation=show_operation)
    run_points(kwargs, recipe)
