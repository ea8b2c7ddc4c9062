"""Batch ``rotcli convert`` between camera attitudes (yaw/pitch/roll, DJI gimbal) and rotation forms.

ΩΦΚ are in a projected world CRS (``--crs``); yaw is from true north, so each
camera's position (``--position-columns``, in ``--crs`` or ``--position-crs``)
gives the meridian convergence that turns one into the other (the formula and
its limits: :mod:`rotcli.geodesy.attitude`).  The position columns are read
only: they pass through byte for byte.  ``ypr`` ↔ ``gimbal`` needs no CRS and
loads no pyproj (:mod:`rotcli.math.euler`).  Rotation forms are read and
written through the registry (:mod:`rotcli.math.forms`).
"""

from __future__ import annotations

import threading

import click
import numpy as np

from rotcli.cli.options import parse_columns
from rotcli.cli.pointfile import run_point_file
from rotcli.cli.rows import LazyReasons, pop_modifiers, target_names
from rotcli.math import euler
from rotcli.math import forms
from rotcli.math import opk as opk_math
from rotcli.math.units import AngleUnit, from_radians, to_radians

__all__ = ["convert_attitude_file", "ATTITUDE_COLUMNS"]

ATTITUDES = ("ypr", "gimbal")
#: Header names of yaw/pitch/roll and gimbal columns.
ATTITUDE_COLUMNS = ("yaw", "pitch", "roll")
_BAD_POSITION = "camera position cannot be used (not finite, or PROJ cannot transform it)"
_BAD_ANGLES = "camera attitude has a non-finite value (or an angle too large)"
_LOCK_REASON = {
    "ypr": "camera at the horizon (|pitch| = 90 deg): roll set to 0, yaw holds yaw -/+ roll",
    "gimbal": euler.GIMBAL_LOCK_TEXT,
}


def _angles(values: np.ndarray, units: AngleUnit):
    rad = to_radians(values, units)
    bad = ~np.all(np.isfinite(rad), axis=1)
    return np.where(bad[:, None], 0.0, rad), bad


def _attitude_out(ypr: np.ndarray, to: str):
    """Canonical ypr or gimbal angles of the cameras with these ypr, and the lock mask."""
    return euler.ypr_to_gimbal(ypr) if to == "gimbal" else euler.canonical_ypr(ypr)


def convert_attitude_file(from_: str, to: str, *, keep: bool, crs, position_columns,
                          position_crs, kwargs: dict) -> None:
    """Run ``convert --from ypr|gimbal`` or ``--to ypr|gimbal`` on a file."""
    from rotcli.io import ColumnEdit, RowResult

    options = pop_modifiers(kwargs)
    if to == "all":
        raise click.UsageError("--to all is for rotation forms; with ypr/gimbal give one form")
    units = options.read_units(forms.FORMS["opk"])
    out_units = options.write_units(forms.FORMS["opk"])
    source = None if from_ in ATTITUDES else forms.get_form(from_)
    names = ATTITUDE_COLUMNS if to in ATTITUDES else target_names(to, options.scalar_last)
    columns = parse_columns(kwargs.pop("columns"))
    k = 3 if source is None else source.width
    if columns is None:
        columns = ATTITUDE_COLUMNS if source is None else source.header_sets(options.scalar_last)[0]
    elif len(columns) != k:
        raise click.BadParameter(f"--from {from_} reads {k} columns, got {len(columns)}",
                                 param_hint="'-c'")
    edit_mode = "keep" if keep else "replace"

    if from_ in ATTITUDES and to in ATTITUDES:
        if crs or position_columns or position_crs:
            raise click.UsageError("ypr <-> gimbal needs no --crs or positions")

        def convert_angles(values: np.ndarray):
            angles, bad = _angles(values, units)
            ypr = euler.gimbal_to_ypr(angles)[0] if from_ == "gimbal" else angles
            out, locked = _attitude_out(ypr, to)
            return RowResult(values=from_radians(np.where(bad[:, None], 0.0, out), out_units) + 0.0,
                             invalid=bad if bad.any() else None, invalid_reason=_BAD_ANGLES,
                             warnings=[(locked & ~bad, _LOCK_REASON[to])])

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
    from rotcli.geodesy import camera_opk_from_ypr, camera_ypr_from_opk, parse_crs, projected_crs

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
        if source is None:
            angles, bad_angles = _angles(orient, units)
            ypr = euler.gimbal_to_ypr(angles)[0] if from_ == "gimbal" else angles
            opk, _, bad_pos = camera_opk_from_ypr(ypr, x, y, world, position_crs=pos_crs,
                                                  warn=should_warn())
            bad = bad_pos | bad_angles
            matrices = opk_math.opk_to_matrix(np.where(bad[:, None], 0.0, opk))
            converted = forms.convert(matrices.reshape(-1, 9), "matrix", (to,), options)
            out = converted.values
            warn = [(mask & ~bad, text) for mask, text, _ in converted.warnings]

            def describe(i):
                return _BAD_ANGLES if bad_angles[i] else _BAD_POSITION
        else:
            # every rotation form, checked row by row by the one validator
            decoded = source.decode(orient, options)
            opk = opk_math.matrix_to_opk(decoded.matrices, warn=False)
            ypr, _, bad_pos = camera_ypr_from_opk(opk, x, y, world, position_crs=pos_crs,
                                                  warn=should_warn())
            bad = decoded.invalid | bad_pos
            out, locked = _attitude_out(np.where(bad[:, None], 0.0, ypr), to)
            out = from_radians(out, out_units) + 0.0
            warn = [(mask & ~bad, text) for mask, text, _ in decoded.warnings]
            warn.append((locked & ~bad, _LOCK_REASON[to]))

            def describe(i, _bad=decoded.invalid, _problem=decoded.problem):
                return _problem(i).text(cli=True) if _bad[i] else _BAD_POSITION
        return RowResult(values=out, invalid=bad if bad.any() else None,
                         invalid_reason=LazyReasons(len(values), describe), warnings=warn,
                         notices=position_notices(x, y))

    kwargs["columns"] = (*columns, *positions)
    run_point_file(kwargs, convert_rows, edit=ColumnEdit(edit_mode, tuple(names), context=2),
                   default_columns=(), dims=(k + 2,), processes=False)  # pyproj: no fork
