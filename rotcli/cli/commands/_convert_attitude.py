"""Batch ``rotcli convert`` between camera attitudes (yaw/pitch/roll, DJI gimbal) and ΩΦΚ.

ΩΦΚ are in a projected world CRS (``--crs``); yaw is from true north, so each
camera's position (``--position-columns``, in ``--crs`` or ``--position-crs``)
gives the meridian convergence that turns one into the other (the formula and
its limits: :mod:`rotcli.geodesy.attitude`).  The position columns are read
only: they pass through byte for byte.  ``ypr`` ↔ ``gimbal`` needs no CRS.
"""

from __future__ import annotations

import threading

import click
import numpy as np

from rotcli.cli.commands._convert_batch import (
    DEFAULT_COLUMNS,
    _DIMS,
    _GIMBAL_LOCK,
    _Reasons,
    matrices_to_rows,
    pop_rotation_options,
    rows_to_matrices,
)
from rotcli.cli.commands.convert import column_names
from rotcli.cli.options import parse_columns
from rotcli.cli.pointfile import run_point_file
from rotcli.math import opk as opk_math
from rotcli.math.units import from_radians, to_radians

__all__ = ["convert_attitude_file"]

_ATTITUDES = ("ypr", "gimbal")
_BAD_POSITION = "camera position cannot be used (not finite, or PROJ cannot transform it)"
_LOCK_REASON = {
    "opk": _GIMBAL_LOCK,
    "ypr": "camera at the horizon (|pitch| = 90 deg): roll set to 0, yaw holds yaw -/+ roll",
}


def convert_attitude_file(from_: str, to: str, *, keep: bool, crs, position_columns,
                          position_crs, kwargs: dict) -> None:
    """Run ``convert --from ypr|gimbal`` or ``--to ypr|gimbal`` on a file."""
    from rotcli.io import ColumnEdit, RowResult

    units, out_units, scalar_last, normalize, orthonormalize = pop_rotation_options(kwargs)
    if to == "all":
        raise click.UsageError("--to all is for rotation forms; with ypr/gimbal give one form")
    key = "quat-scalar-last" if (from_ == "quat" and scalar_last) else from_
    names = column_names(to, scalar_last)
    columns = parse_columns(kwargs.pop("columns"))
    k = _DIMS[from_]
    if columns is None:
        columns = DEFAULT_COLUMNS[key][0]
    elif len(columns) != k:
        raise click.BadParameter(f"--from {from_} reads {k} columns, got {len(columns)}",
                                 param_hint="'-c'")
    edit_mode = "keep" if keep else "replace"

    if from_ in _ATTITUDES and to in _ATTITUDES:
        if crs or position_columns or position_crs:
            raise click.UsageError("ypr <-> gimbal needs no --crs or positions")
        from rotcli.geodesy import canonical_ypr, gimbal_to_ypr, ypr_to_gimbal

        def convert_angles(values: np.ndarray) -> np.ndarray:
            angles = to_radians(values, units)
            ypr = gimbal_to_ypr(angles) if from_ == "gimbal" else canonical_ypr(angles)
            out = ypr_to_gimbal(ypr) if to == "gimbal" else ypr
            return from_radians(out, out_units) + 0.0

        kwargs["columns"] = columns
        run_point_file(kwargs, convert_angles, edit=ColumnEdit(edit_mode, tuple(names)),
                       default_columns=(), dims=(k,))
        return

    if crs is None:
        raise click.UsageError(f"--from {from_} --to {to} needs --crs (the projected world CRS "
                               "of omega/phi/kappa)")
    if position_columns is None:
        raise click.UsageError("--position-columns X,Y is needed: yaw is from true north, and "
                               "grid north differs from it by the meridian convergence at "
                               "each camera")
    positions = parse_columns(position_columns)
    if len(positions) != 2:
        raise click.BadParameter("give two columns (x,y or lon,lat)", param_hint="'--position-columns'")
    from rotcli.geodesy import (camera_opk_from_ypr, camera_ypr_from_opk, gimbal_to_ypr,
                                parse_crs, projected_crs, ypr_to_gimbal)

    world = projected_crs(crs, option="--crs")
    pos_crs = parse_crs(position_crs, option="--position-crs") if position_crs else None
    from rotcli.cli.crsops import area_notices
    from rotcli.geodesy import geographic

    # camera positions that cannot be in --crs (lon/lat read as metres, x/y swapped...)
    outside = area_notices([(world, "--crs")])

    def position_notices(x, y):
        return outside(geographic(np.column_stack([x, y]), pos_crs or world))
    # The conformality warning of meridian_convergence: once, not once per chunk.
    first = threading.Lock()
    warned = [False]

    def should_warn() -> bool:
        with first:
            if warned[0]:
                return False
            warned[0] = True
            return True

    def convert_rows(values: np.ndarray):
        orient, x, y = values[:, :k], values[:, k], values[:, k + 1]
        if from_ in _ATTITUDES:
            angles = to_radians(orient, units)
            ypr = gimbal_to_ypr(angles) if from_ == "gimbal" else angles
            opk, locked, bad_pos = camera_opk_from_ypr(ypr, x, y, world, position_crs=pos_crs,
                                                       warn=should_warn())
            bad = bad_pos | ~np.all(np.isfinite(orient), axis=1)
            opk = np.where(bad[:, None], 0.0, opk)
            if to == "opk":
                out = from_radians(opk, out_units) + 0.0
            else:
                out, locked = matrices_to_rows(opk_math.opk_to_matrix(opk), to, units=out_units,
                                               scalar_last=scalar_last)
            reason = _LOCK_REASON["opk"]

            def describe(i):
                return _BAD_POSITION
        else:
            # every rotation form, checked row by row as in the other batch conversions
            matrices, bad_rot, describe_rot = rows_to_matrices(
                orient, from_, units=units, scalar_last=scalar_last, normalize=normalize,
                orthonormalize=orthonormalize)
            opk = opk_math.matrix_to_opk(matrices, warn=False)
            ypr, locked, bad_pos = camera_ypr_from_opk(opk, x, y, world, position_crs=pos_crs,
                                                       warn=should_warn())
            bad = bad_rot | bad_pos
            out = ypr_to_gimbal(ypr) if to == "gimbal" else ypr
            out = from_radians(np.where(bad[:, None], 0.0, out), out_units) + 0.0
            reason = _LOCK_REASON["ypr"]

            def describe(i, _rot=describe_rot, _bad_rot=bad_rot):
                return _rot(i) if _bad_rot[i] else _BAD_POSITION
        return RowResult(values=out, invalid=bad if bad.any() else None,
                         invalid_reason=_Reasons(len(values), describe),
                         warnings=[(locked & ~bad, reason)], notices=position_notices(x, y))

    kwargs["columns"] = (*columns, *positions)
    run_point_file(kwargs, convert_rows, edit=ColumnEdit(edit_mode, tuple(names), context=2),
                   default_columns=(), dims=(k + 2,), processes=False)  # pyproj: no fork

