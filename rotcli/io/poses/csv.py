"""``csv``: poses in any point-file layout — a name, a position, a rotation form.

Conventions
-----------
- Read with the point-file reader (:func:`rotcli.io.read_points`): the same
  delimiter and header sniffing, comments, numbers, ``file:line`` errors and
  ``skip_invalid``.  The header must name the columns:

  - the name: ``name``, ``image``, ``imagename``, ``image_name``, ``photoid``,
    ``label``, ``file``, ``filename`` or ``file_path`` (case-insensitive);
  - the position: the point-file defaults (``x,y,z``, ``X,Y,Z``, ``E,N,H``,
    ``easting,northing,height``);
  - the rotation: the column names of a form of the rotation-form registry
    (:mod:`rotcli.math.forms`), told from the header exactly as ``convert``
    names them (``omega,phi,kappa``, ``q0…q3`` / ``qw,qx,qy,qz`` /
    ``qx,qy,qz,qw``, ``ax,ay,az,angle``, ``r11…r33``, ``rx,ry,rz``, …); with
    ``read_form`` (``--rotation`` on a CSV read) that form's names
    (``euler:SEQ`` reads ``a1,a2,a3``); more than one form in the header is an
    error that asks for ``--rotation``.
- What the columns mean (``PoseOptions``): ``pose`` ``c2w`` (camera→world,
  default) or ``w2c``; ``camera_axes`` ``photo`` (default) or ``cv``;
  ``position`` ``center`` (default) or ``translation`` (``t`` of
  ``x = R·X + t``; with ``c2w`` the translation *is* the centre); ``read_as``
  ``(pose, camera_axes, position)`` gives the CSV read a meaning of its own
  (the command: with ``--to csv`` the options describe the CSV written, and a
  CSV read is c2w, photo, center).
- Written: ``name,x,y,z`` and the columns of ``rotation_form`` (default
  ``opk``, degrees; ``units`` for angles), with the same meaning options, so a
  CSV read with some options and written with the same ones is the same
  poses.  Numbers lossless or ``--precision``.
"""

from __future__ import annotations

import io
import os

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import PoseFormat, PoseOptions, drop_invalid, number_columns
from rotcli.math.pose import Poses

__all__ = ["FORMAT", "NAME_COLUMNS"]

#: Header names of the image-name column (case-insensitive), in order of preference.
NAME_COLUMNS = ("name", "image", "imagename", "image_name", "photoid", "label", "file",
                "filename", "file_path")


def detect(name: str, head: bytes) -> bool:
    return os.path.basename(name).lower().endswith((".csv", ".tsv"))


def _form_options(options: PoseOptions, scalar_last: bool = False):
    from rotcli.math.forms import FormOptions

    return FormOptions(units=options.units, scalar_last=scalar_last, normalize=options.normalize,
                       orthonormalize=options.orthonormalize)


def _candidates(header: list[str], options: PoseOptions):
    """(form, column names, scalar_last) of every rotation form the header names."""
    from rotcli.math.forms import FORMS, get_form

    lower = [h.lower() for h in header]
    forms = [get_form(options.read_form)] if options.read_form else \
        [f for f in FORMS.values() if not f.planar]
    found = []
    for form in forms:
        for scalar_last in (False, True):
            for names in form.header_sets(scalar_last):
                if all(n.lower() in lower for n in names) and (form, names) not in \
                        [(f, n) for f, n, _ in found]:
                    found.append((form, tuple(names), scalar_last))
    return found


def _layout(data: bytes, source: str, options: PoseOptions):
    from rotcli.io.layout import Reader, read_prologue
    from rotcli.io.records import ColumnEdit, PointFileOptions

    popts = PointFileOptions(delimiter=options.delimiter, header=True)
    pro = read_prologue(Reader(io.BytesIO(data)), source, popts, ColumnEdit(),
                        default_columns=_position_sets(), dims=(3,))
    if pro.layout is None or not pro.layout.header_names:
        raise DataError("a CSV of poses needs a header line naming its columns (name, x, y, z "
                        "and the rotation)", source=source, line=pro.lineno)
    return pro.layout, popts


def _position_sets():
    from rotcli.io import DEFAULT_COLUMNS

    return DEFAULT_COLUMNS


def read(data: bytes, source: str, options: PoseOptions) -> Poses:
    from rotcli.io.table import read_points

    layout, popts = _layout(data, source, options)
    header = list(layout.header_names)
    lower = [h.lower() for h in header]
    found = _candidates(header, options)
    if not found:
        want = (f"the columns of --rotation {options.read_form}" if options.read_form
                else "the columns of a rotation form (omega,phi,kappa; q0,q1,q2,q3; r11…r33; …)")
        raise DataError(f"the header names no rotation: expected {want}", source=source)
    if len({f.name for f, _, _ in found}) > 1:
        raise DataError("the header names several rotations ("
                        + "; ".join(",".join(n) for _, n, _ in found)
                        + "): give --rotation FORM", source=source)
    form, rot_names, scalar_last = found[0]
    name_col = next((n for n in NAME_COLUMNS if n in lower), None)
    if name_col is None:
        raise DataError(f"no name column in the header (one of {', '.join(NAME_COLUMNS)})",
                        source=source)
    pos = [header[i] for i in layout.columns]
    from rotcli.record import replace

    popts = replace(popts, columns=tuple(pos) + rot_names, skip_invalid=options.skip_invalid)
    table = read_points(io.BytesIO(data), options=popts, dims=(3 + form.width,),
                        id_column=name_col, report=options.report)
    table.source_name = source
    decoded = form.decode(table.values[:, 3:], _form_options(options, scalar_last))
    keep = drop_invalid(decoded.invalid, lambda i: decoded.problem(i).text(cli=options.cli_names),
                        table.lines, source, options)
    r = decoded.matrices
    position = table.values[:, :3]
    fields = {"line": table.lines}
    pose, axes, where = options.read_as or (options.pose, options.camera_axes, options.position)
    if pose == "c2w":
        poses = Poses.from_camera_to_world(r, position, axes=axes,
                                           names=table.ids.tolist(), fields=fields,
                                           meta={"format": "csv"})
    elif where == "translation":
        poses = Poses.from_world_to_camera(r, position, axes=axes,
                                           names=table.ids.tolist(), fields=fields,
                                           meta={"format": "csv"})
    else:
        poses = Poses.from_camera_to_world(np.swapaxes(r, 1, 2), position,
                                           axes=axes, names=table.ids.tolist(),
                                           fields=fields, meta={"format": "csv"})
    return poses if keep.all() else poses.take(keep)


def write(poses: Poses, options: PoseOptions) -> bytes:
    from rotcli.io.table import write_table
    from rotcli.math.forms import from_matrices, get_form

    form = get_form(options.rotation_form or "opk")
    if options.pose == "c2w":
        r, position = poses.camera_to_world(options.camera_axes)
    else:
        r, t = poses.world_to_camera(options.camera_axes)
        position = t if options.position == "translation" else poses.center
    values, _ = from_matrices(form, r, _form_options(options))
    cols = number_columns(np.column_stack([position, values]), options.precision)
    delimiter = options.delimiter or ","
    out = io.BytesIO()
    write_table(out, ["name", "x", "y", "z", *form.names()], zip(poses.names, *cols),
                delimiter=delimiter)
    return out.getvalue()


FORMAT = PoseFormat("csv", "CSV of poses (name, position, any rotation form; --pose, "
                    "--camera-axes, --position)", detect, read, write)
