"""VisualSFM NVM (``NVM_V3``).

Definition (Changchang Wu, VisualSFM documentation, "NVM file format")::

    NVM_V3 [optional calibration]
    <num_cameras>
    <name> <focal> <qw> <qx> <qy> <qz> <cx> <cy> <cz> <radial distortion> 0
    <num_points>
    <point>…
    (more models: <num_cameras> …; a count of 0 ends the file)

- The quaternion (scalar first) is the world→camera rotation R and the
  file stores the camera **centre** C: ``x_cam = R·(X − C)``; camera axes x
  right, y down, z forward (the camera looks along +z), so
  ``R = D·R_ΩΦΚᵀ`` like COLMAP's.
- ``NVM_V3_R9T`` stores the 9 elements of R (row-major) instead of q.
- Every model is read (its index rides along as the ``model`` field).

Written: one model per ``model`` field value (one model from another
format), ``focal`` and the radial distortion from the ``focal``/``k1`` fields
(0 when unknown); NVM → NVM keeps each model's points when all its cameras are
written (the points index the cameras), else 0 points.
"""

from __future__ import annotations

import os

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import (PoseFormat, PoseOptions, decode_rotations, numbers,
                                  parse_float, text_lines)
from rotcli.math.pose import Poses

__all__ = ["FORMAT"]


def detect(name: str, head: bytes) -> bool:
    return os.path.basename(name).lower().endswith(".nvm") or \
        head.lstrip(b"\xef\xbb\xbf").startswith(b"NVM_V3")


def _count(rows, i: int, source: str, what: str) -> int:
    line, tokens = rows[i]
    if len(tokens) != 1 or not tokens[0].isdigit():
        raise DataError(f"expected the number of {what}, got {' '.join(tokens)[:40]!r}",
                        source=source, line=line)
    return int(tokens[0])


def read(data: bytes, source: str, options: PoseOptions) -> Poses:
    lines = text_lines(data, source)
    rows = [(i, text.split()) for i, text in enumerate(lines, start=1) if text.strip()]
    if not rows or not rows[0][1][0].startswith("NVM_V3"):
        raise DataError("not an NVM file: the first line must start with NVM_V3",
                        source=source, line=1)
    r9t = rows[0][1][0] == "NVM_V3_R9T"
    width = 2 + (9 if r9t else 4) + 3 + 2
    names, vals, where, model, points, counts = [], [], [], [], [], []
    i, m = 1, 0
    while i < len(rows):
        n = _count(rows, i, source, "cameras")
        if n == 0:
            break
        if i + n >= len(rows):
            raise DataError(f"truncated: model {m} has {n} cameras, the file ends first",
                            source=source, line=rows[-1][0])
        for line, tokens in rows[i + 1:i + 1 + n]:
            if len(tokens) != width:
                raise DataError(f"a camera line has {width} fields (name focal "
                                f"{'r11 … r33' if r9t else 'qw qx qy qz'} cx cy cz "
                                f"distortion 0), got {len(tokens)}", source=source, line=line)
            names.append(tokens[0])
            vals.append([parse_float(t, source=source, line=line, what="camera")
                         for t in tokens[1:-1]])
            where.append(line)
            model.append(m)
        i += 1 + n
        npts = _count(rows, i, source, "points") if i < len(rows) else 0
        if npts and i + npts >= len(rows):
            raise DataError(f"truncated: model {m} has {npts} points, the file ends first",
                            source=source, line=rows[-1][0])
        points.append([lines[ln - 1] for ln, _ in rows[i + 1:i + 1 + npts]])
        counts.append(n)
        i += 1 + npts
        m += 1
    k = 9 if r9t else 4
    arr = np.array(vals, dtype=np.float64).reshape(len(vals), width - 2)
    r, keep = decode_rotations("matrix" if r9t else "quat", arr[:, 1:1 + k], source, where,
                               options)
    fields = {"focal": arr[:, 0].copy(), "k1": arr[:, 1 + k + 3].copy(),
              "model": np.array(model, dtype=np.int64), "line": np.array(where, dtype=np.int64)}
    c2w = np.swapaxes(r, 1, 2)
    meta = {"format": "nvm", "nvm_points": points, "nvm_counts": counts}
    poses = Poses.from_camera_to_world(c2w, arr[:, 1 + k:4 + k], axes="cv", names=names,
                                       fields=fields, meta=meta)
    return poses if keep.all() else poses.take(keep)


def write(poses: Poses, options: PoseOptions) -> bytes:
    from rotcli.math.quaternion import matrix_to_quat

    for name in poses.names:
        if not name or any(ch.isspace() for ch in name):
            raise DataError(f"NVM image names cannot be empty or contain spaces: {name!r}")
    r, _ = poses.world_to_camera("cv")
    n = len(poses)
    focal = np.asarray(poses.fields.get("focal", np.zeros(n)), dtype=np.float64)
    k1 = np.asarray(poses.fields.get("k1", np.zeros(n)), dtype=np.float64)
    texts = numbers(np.column_stack([focal, matrix_to_quat(r), poses.center, k1]).reshape(-1),
                    options.precision)
    same = poses.meta.get("format") == "nvm"
    models = np.asarray(poses.fields.get("model", np.zeros(n, dtype=np.int64)))
    out = ["NVM_V3", ""]
    for m in dict.fromkeys(models.tolist()):
        idx = np.flatnonzero(models == m)
        out.append(str(len(idx)))
        for k in idx.tolist():
            out.append(f"{poses.names[k]} {' '.join(texts[9 * k:9 * k + 9])} 0")
        pts = []
        if same and m < len(poses.meta["nvm_points"]) and poses.meta["nvm_counts"][m] == len(idx):
            pts = poses.meta["nvm_points"][m]
        out += [str(len(pts))] + pts + [""]
    out.append("0")
    return ("\n".join(out) + "\n").encode("utf-8", "surrogateescape")


FORMAT = PoseFormat("nvm", "VisualSFM NVM_V3 (world->camera quaternion and camera centre)",
                    detect, read, write)
