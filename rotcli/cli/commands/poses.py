"""``rotcli poses``: camera pose files from one tool's convention to another's."""

from __future__ import annotations

import click

from rotcli.cli.batch import run_files
from rotcli.cli.jobs import JobResult, Recipe
from rotcli.cli.options import common_options, fan_out_options, operation_options, precision_option
from rotcli.errors import DataError
from rotcli.record import record

__all__ = ["poses", "convert_pose_file", "PosesRecipe"]

EXAMPLES = """
Examples:

\b
  rotcli poses sparse/0/images.txt --to nerfstudio -o transforms.json
  rotcli poses cameras.xml --to pix4d --crs EPSG:32633 -o external.txt
  rotcli poses reconstruction.json --to colmap -o images.bin
  rotcli poses images.txt --to colmap --params fit.json -o geo/images.txt
  rotcli poses 'blocks/*/images.txt' --to colmap --params fit.json --out-dir geo/ --suffix _geo
"""

_FORMATS = ("colmap", "opensfm", "nerfstudio", "metashape", "pix4d", "bundler", "nvm", "csv")


def convert_pose_file(source, output, *, to: str, from_: str | None = None, options=None,
                      crs=None, similarity=None, inverse: bool = False,
                      allow_ballpark: bool = False, on_operation=None) -> int:
    """Read one pose file, carry it into ``crs`` and through ``similarity``, write it.

    The whole per-file job of ``rotcli poses`` (library errors are raised as
    they are).  Returns the number of cameras written.
    """
    import rotcli.io.poses as rp
    from rotcli.io.atomic import check_not_input

    options = options or rp.PoseOptions()
    check_not_input(output, source)
    poses = rp.read_poses(source, from_, options)
    if crs is not None:
        world = poses.meta.get("world")
        if world is None:
            raise DataError(f"the poses of this {poses.meta.get('format', 'file')} file are in a "
                            "local world: --crs needs a geocentric or topocentric one "
                            "(Metashape georeferenced, OpenSfM with reference_lla)",
                            source=_name(source))
        from rotcli.cli.crsops import with_ballpark_hint
        from rotcli.geodesy.poses import poses_to_crs

        r, c, invalid = with_ballpark_hint(lambda p: poses_to_crs(
            p.rotation, p.center, world, crs, allow_ballpark=allow_ballpark,
            on_operation=on_operation))(poses)
        poses = poses.replace(rotation=r, center=c, meta={**poses.meta, "world": None})
        if invalid.any():
            lines = poses.fields.get("line")
            keep = rp.base.drop_invalid(
                invalid, lambda i: f"camera {poses.names[i]!r}: PROJ cannot transform its "
                f"position into --crs", lines, _name(source), options)
            poses = poses.take(keep)
    if similarity is not None:
        poses = poses.transformed(similarity, inverse=inverse)
    try:
        rp.write_poses(poses, output, to, options)
    except DataError as err:
        raise err.located(source=_name(output) if output not in (None, "-") else f"--to {to}") \
            from None
    return len(poses)


@record(frozen=True)
class PosesRecipe(Recipe):
    """One pose file converted (the fields of :class:`rotcli.io.poses.PoseOptions` but
    ``report``, which is the runner's); picklable for worker processes."""

    to: str
    from_: str | None = None
    crs: str | None = None
    similarity: object = None
    inverse: bool = False
    options: dict | None = None
    allow_ballpark: bool = False
    show_operation: bool = False
    noun = ("camera", "cameras")
    processes = False

    def run(self, spec, source, output, *, report, progress=None, processes=False):
        import rotcli.io.poses as rp

        skipped = []

        def relay(message: str) -> None:
            if message.startswith("skipped:"):
                skipped.append(message)
            report(message)

        from rotcli.cli.crsops import OperationReporter

        options = rp.PoseOptions(report=relay, **(self.options or {}))
        n = convert_pose_file(source, "-" if output is None else output, to=self.to,
                              from_=self.from_, options=options, crs=self.crs,
                              similarity=self.similarity, inverse=self.inverse,
                              allow_ballpark=self.allow_ballpark,
                              on_operation=OperationReporter(show=self.show_operation,
                                                             report=report))
        return JobResult(source, output, rows=n, skipped=len(skipped))


def _delimiter(value: str) -> str:
    from rotcli.io import check_delimiter

    value = {"tab": "\t", "\\t": "\t", "space": " "}.get(value, value)
    try:
        return check_delimiter(value)
    except DataError:
        raise click.BadParameter(f"{value!r} is not a usable delimiter",
                                 param_hint="'-d'") from None


def _name(path) -> str:
    return "<stdin>" if path in (None, "-") else str(path)


@click.command(epilog=EXAMPLES)
@fan_out_options
@click.option("--to", "to", type=click.Choice(_FORMATS, case_sensitive=False), default=None,
              help="Format written (default: told from the -o name).")
@click.option("--from", "from_", type=click.Choice(_FORMATS, case_sensitive=False), default=None,
              help="Format read (default: told from the name and content of FILE).")
@click.option("--crs", default=None, metavar="CRS",
              help="Write a geocentric/topocentric world (Metashape georeferenced, OpenSfM "
                   "with reference_lla) in this CRS: positions by PROJ, rotations in its grid "
                   "frame at each camera (ENU, then meridian convergence).")
@click.option("--params", type=click.Path(dir_okay=False), default=None, metavar="FILE",
              help="Apply the similarity of a parameter file: R' = R_s·R, C' = T + s·R_s·C.")
@click.option("--inverse", is_flag=True, help="Apply the inverse of --params.")
@click.option("--pose", type=click.Choice(["c2w", "w2c"]), default=None,
              help="CSV: the rotation is camera→world (c2w, the default) or world→camera.")
@click.option("--camera-axes", type=click.Choice(["photo", "cv"]), default=None,
              help="CSV: camera axes photo (x right, y up, z back; the default) or cv (x right, "
                   "y down, z forward).")
@click.option("--position", type=click.Choice(["center", "translation"]), default=None,
              help="CSV: the position columns hold the camera centre C (the default) or the "
                   "translation t of x = R·X + t (with c2w, the translation is the centre).")
@click.option("--rotation", "rotation_form", default=None, metavar="FORM",
              help="CSV: the rotation form of the columns (opk, quat, axis-angle, matrix, "
                   "rotvec, euler:SEQ) of the CSV written (default opk), or of the CSV read "
                   "when another format is written (default: told from the header).")
@click.option("--units", type=click.Choice(["deg", "rad", "gon", "arcsec", "mgon"]),
              default=None, help="CSV: unit of the angles (default: the form's, degrees; "
                                 "radians for rotvec).")
@click.option("-d", "--delimiter", default=None,
              help="CSV: field delimiter (read: default sniffed; written: ',').")
@click.option("--skip-invalid", is_flag=True,
              help="Drop cameras that cannot be read (each reported on stderr) instead of "
                   "stopping.")
@click.option("--normalize", is_flag=True,
              help="Accept quaternions of any non-zero length and normalise them.")
@click.option("--orthonormalize", is_flag=True,
              help="Replace matrices that are not orthonormal by the nearest rotation (SVD).")
@operation_options
@precision_option
@common_options
def poses(to, from_, crs, params, inverse, pose, camera_axes, position, rotation_form, units,
          delimiter, skip_invalid, normalize, orthonormalize, precision, allow_ballpark,
          show_operation, **kwargs):
    """Convert the camera poses of FILE... (or standard input) between formats.

    One internal pose per camera: the camera→world rotation in photogrammetric
    axes (x right, y up, z back; this is R_ΩΦΚ) and the centre C.  COLMAP and
    NVM store world→camera in computer-vision axes (x right, y down, z
    forward): R_COLMAP = D·R_ΩΦΚᵀ with D = diag(1, −1, −1); nerfstudio's 3×3
    block is R_ΩΦΚ.  Formats: colmap, opensfm, nerfstudio, metashape, pix4d,
    bundler, nvm, csv.  Local worlds are kept as they are.  The CSV options
    (--pose, --camera-axes, --position, --rotation, --units, -d) describe
    the CSV written with --to csv, else the CSV read; a CSV read while a CSV
    is written is c2w, photo, center.  Several files go
    to --out-dir (-o COLMAP name rules do not apply there: give --to).
    """
    import rotcli.io.poses as rp

    if inverse and params is None:
        raise click.UsageError("--inverse needs --params")
    output = kwargs.get("output")
    if to is None:
        if kwargs.get("out_dir") is not None:
            raise click.UsageError("give --to FORMAT with --out-dir")
        to = rp.output_format(output or "-")
        if to is None:
            raise click.UsageError("give --to FORMAT (the -o name does not tell it)")
    csv_given = [flag for flag, value in (("--pose", pose), ("--camera-axes", camera_axes),
                                          ("--position", position), ("--rotation", rotation_form),
                                          ("--units", units), ("--delimiter", delimiter))
                 if value is not None]
    files = kwargs.get("files") or ()
    if csv_given and "csv" not in (to, from_) and not (
            files and all(rp.detect_format(str(f)) == "csv" for f in files)):
        raise click.UsageError(f"{csv_given[0]} describes a CSV of poses; it does nothing "
                               "without --from csv or --to csv")
    if rotation_form is not None:
        from rotcli.math.forms import get_form

        try:
            get_form(rotation_form)
        except ValueError as err:
            raise click.BadParameter(str(err), param_hint="'--rotation'") from None
    similarity = None
    if params is not None:
        from rotcli.io.params import read_params

        similarity = read_params(params).similarity
    options = dict(precision=precision, skip_invalid=skip_invalid, normalize=normalize,
                   cli_names=True,
                   orthonormalize=orthonormalize, pose=pose or "c2w",
                   camera_axes=camera_axes or "photo", position=position or "center",
                   rotation_form=rotation_form if to == "csv" else None,
                   read_form=rotation_form if to != "csv" else None, units=units,
                   read_as=("c2w", "photo", "center") if to == "csv" else None,
                   delimiter=None if delimiter is None else _delimiter(delimiter))
    if (allow_ballpark or show_operation) and crs is None:
        raise click.UsageError("--allow-ballpark and --show-operation go with --crs")
    run_files(kwargs, PosesRecipe(to, from_, crs, similarity, inverse, options,
                                  allow_ballpark=allow_ballpark, show_operation=show_operation))
