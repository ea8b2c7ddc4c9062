"""ΩΦΚ text exports: Metashape "Omega Phi Kappa" and Pix4D external parameters.

Definitions
-----------
- **Metashape** (Agisoft Metashape Professional user manual, *Export
  cameras*, "Omega Phi Kappa (*.txt)")::

      # Cameras (N)
      # PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, r12, r13, r21, r22, r23, r31, r32, r33
      DSC00001.JPG<TAB>X<TAB>Y<TAB>Z<TAB>Ω<TAB>Φ<TAB>Κ<TAB>r11 … r33

  tab-separated (``,`` ``;`` or spaces are read too), angles in degrees,
  camera→world, photogrammetric camera axes: R_ΩΦΚ of SPEC §1.  The nine
  ``r`` values are rounded (6 decimals) and are R_ΩΦΚ or its transpose
  depending on the exporter (Metashape's own export writes the world→camera
  matrix, Rᵀ; tools read it transposed); rotcli accepts either, decides once
  per file (the first row where only one fits) and checks every row against
  its angles to 1e-5 per element: a row that disagrees is an error naming its
  line.  The angles are authoritative.  Rows of 7 fields (no matrix) are
  accepted too.  Written: the same layout, the matrix as the file read had it
  (Metashape → Metashape), else Rᵀ as Metashape writes it, every
  number lossless unless ``--precision``.
- **Pix4D** ``calibrated_external_camera_parameters.txt`` (Pix4Dmapper
  manual, *Output files*: "imageName X Y Z Omega Phi Kappa"): a header line,
  then one camera per line, space-separated, angles in degrees, the same
  camera→world ΩΦΚ.
"""

from __future__ import annotations

import os
import re

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import PoseFormat, PoseOptions, drop_invalid, number_columns, text_lines
from rotcli.io.numtext import parse_number
from rotcli.math.opk import opk_to_matrix, matrix_to_opk
from rotcli.math.pose import Poses

__all__ = ["METASHAPE_TEXT", "PIX4D", "MATRIX_AGREEMENT"]

#: Largest element difference between a row's matrix and the matrix of its angles.
MATRIX_AGREEMENT = 1e-5

_MS_HEADER = "# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, r12, r13, r21, r22, r23, r31, r32, r33"
_PIX4D_HEADER = "imageName X Y Z Omega Phi Kappa"
_NAMES = ("X", "Y", "Z", "Omega", "Phi", "Kappa") + tuple(f"r{i}{j}" for i in (1, 2, 3)
                                                           for j in (1, 2, 3))


def _split(line: str) -> list[str]:
    for sep in ("\t", ";", ","):
        if sep in line:
            return [f.strip() for f in line.split(sep)]
    return line.split()


def _rows(lines: list[str], source: str, skip_header: str | None):
    names, vals, where = [], [], []
    width = None
    for i, text in enumerate(lines, start=1):
        stripped = text.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if skip_header is not None and stripped.split() == skip_header.split():
            continue
        fields = _split(stripped)
        if len(fields) not in (7, 16):
            raise DataError(f"expected 7 fields (name, X, Y, Z, Omega, Phi, Kappa) or 16 (and "
                            f"r11 … r33), got {len(fields)}", source=source, line=i)
        if width is None:
            width = len(fields)
        elif len(fields) != width:
            raise DataError(f"{len(fields)} fields where the lines above have {width}",
                            source=source, line=i)
        row = []
        for text_value, what in zip(fields[1:], _NAMES):
            try:
                row.append(parse_number(text_value))
            except ValueError:
                raise DataError(f"{what}: cannot parse {text_value!r} as a number",
                                source=source, line=i) from None
        names.append(fields[0])
        vals.append(row)
        where.append(i)
    return names, np.array(vals, dtype=np.float64).reshape(len(vals), (width or 7) - 1), where


def _poses_from_opk(names, vals, where, source, options, fmt: str) -> Poses:
    angles = np.radians(vals[:, 3:6])
    finite = np.all(np.isfinite(vals[:, :6]), axis=1)
    keep = drop_invalid(~finite, lambda i: "X, Y, Z and the angles must be finite numbers",
                        where, source, options)
    r = opk_to_matrix(np.where(finite[:, None], angles, 0.0))
    meta = {"format": fmt}
    if vals.shape[1] == 15:
        choice, bad, why = _matrix_choice(r, vals[:, 6:].reshape(-1, 3, 3), keep)
        keep &= drop_invalid(bad & keep, why, where, source, options)
        meta["metashape_matrix"] = choice
    fields = {"line": np.array(where, dtype=np.int64)}
    poses = Poses.from_camera_to_world(r, vals[:, :3], names=names, fields=fields, meta=meta)
    return poses if keep.all() else poses.take(keep)


def _matrix_choice(r, m, usable):
    """'R' or 'R^T' (None if no row decides), the rows that disagree, and why."""
    err_r = np.max(np.abs(m - r), axis=(1, 2))
    err_t = np.max(np.abs(m - np.swapaxes(r, 1, 2)), axis=(1, 2))
    fit_r, fit_t = err_r <= MATRIX_AGREEMENT, err_t <= MATRIX_AGREEMENT
    deciding = np.flatnonzero(usable & (fit_r != fit_t))
    choice = None
    if len(deciding):
        choice = "R" if fit_r[deciding[0]] else "R^T"
    if choice == "R":
        bad, err = ~fit_r, err_r
    elif choice == "R^T":
        bad, err = ~fit_t, err_t
    else:
        bad, err = ~(fit_r | fit_t), np.minimum(err_r, err_t)

    def why(i: int) -> str:
        if choice is None:
            return (f"r11 … r33 are neither the matrix of Omega, Phi, Kappa nor its transpose "
                    f"(differ by {err[i]:.3g} > {MATRIX_AGREEMENT:g})")
        return (f"r11 … r33 disagree with Omega, Phi, Kappa by {err[i]:.3g} "
                f"(> {MATRIX_AGREEMENT:g}); the rows above hold {choice} of the angles")
    return choice, bad, why


def _opk_columns(poses: Poses, precision) -> list[list[str]]:
    opk = np.degrees(matrix_to_opk(poses.rotation))
    return number_columns(np.column_stack([poses.center, opk]), precision)


# ------------------------------------------------------------------ Metashape
def _ms_detect(name: str, head: bytes) -> bool:
    return b"# PhotoID, X, Y, Z, Omega, Phi, Kappa" in head


def _ms_read(data: bytes, source: str, options: PoseOptions) -> Poses:
    names, vals, where = _rows(text_lines(data, source), source, None)
    return _poses_from_opk(names, vals, where, source, options, "metashape")


def _ms_write(poses: Poses, options: PoseOptions) -> bytes:
    cols = _opk_columns(poses, options.precision)
    m = poses.rotation
    if not (poses.meta.get("format") == "metashape" and poses.meta.get("metashape_matrix") == "R"):
        m = np.swapaxes(m, 1, 2)
    cols += number_columns(m.reshape(-1, 9), options.precision)
    _check_names(poses, "\t")
    lines = [f"# Cameras ({len(poses)})", _MS_HEADER]
    lines += ["\t".join(row) for row in zip(poses.names, *cols)]
    return ("\n".join(lines) + "\n").encode("utf-8", "surrogateescape")


def _check_names(poses: Poses, sep: str | None) -> None:
    for name in poses.names:
        if not name or (sep is None and re.search(r"\s", name)) or (sep and sep in name) \
                or name.startswith("#") or "\n" in name:
            raise DataError(f"image name {name!r} cannot be written in this format "
                            "(empty, a delimiter or a leading '#')")


# ---------------------------------------------------------------------- Pix4D
def _p4_detect(name: str, head: bytes) -> bool:
    return os.path.basename(name).lower().endswith("calibrated_external_camera_parameters.txt") \
        or head.lstrip(b"\xef\xbb\xbf").split(b"\n", 1)[0].split() == _PIX4D_HEADER.encode().split()


def _p4_read(data: bytes, source: str, options: PoseOptions) -> Poses:
    names, vals, where = _rows(text_lines(data, source), source, _PIX4D_HEADER)
    if vals.shape[1] != 6:
        raise DataError("Pix4D external parameters have 7 fields per line "
                        f"({_PIX4D_HEADER})", source=source, line=where[0])
    return _poses_from_opk(names, vals, where, source, options, "pix4d")


def _p4_write(poses: Poses, options: PoseOptions) -> bytes:
    _check_names(poses, None)
    cols = _opk_columns(poses, options.precision)
    lines = [_PIX4D_HEADER] + [" ".join(row) for row in zip(poses.names, *cols)]
    return ("\n".join(lines) + "\n").encode("utf-8", "surrogateescape")


METASHAPE_TEXT = (_ms_detect, _ms_read, _ms_write)
PIX4D = PoseFormat("pix4d", "Pix4D calibrated_external_camera_parameters.txt (X Y Z Omega Phi "
                   "Kappa, camera->world)", _p4_detect, _p4_read, _p4_write)
