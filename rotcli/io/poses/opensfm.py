"""OpenSfM ``reconstruction.json``.

Definition (OpenSfM documentation, *Dataset structure* → reconstruction
file format; ``opensfm/types.py`` and ``pygeometry.Pose``: "the pose
transforms world coordinates to camera coordinates", ``x_cam = R·X + t``
with ``R`` from the axis–angle ``rotation`` vector; camera axes x right,
y down, z forward; kapture's ``import_opensfm`` reads it the same way):

- the file is a JSON list of reconstructions; each has ``shots``:
  ``{name: {"camera": id, "rotation": [rx, ry, rz], "translation": [tx, ty, tz], …}}``;
  every reconstruction is read (its index rides along as the ``reconstruction``
  field).
- ``rotation`` is a rotation vector (axis × angle in radians), world→camera,
  ``C = −Rᵀ·t``.
- The world is topocentric (east, north, up) at ``reference_lla``
  (``latitude``, ``longitude``, ``altitude`` on WGS 84), kept in the
  reconstruction (newer OpenSfM) or in ``reference_lla.json`` beside the file.
  ``--crs`` carries the poses into a CRS (:mod:`rotcli.geodesy.poses`).

OpenSfM → OpenSfM keeps every other key (cameras, points, rigs, shot
fields); from another format each camera is a shot of one reconstruction with
``camera`` the camera id (``"unknown"`` without one) and empty ``cameras``
and ``points`` (OpenSfM's own tools need the cameras filled in).
"""

from __future__ import annotations

import json
import os

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import PoseFormat, PoseOptions, drop_invalid, numbers
from rotcli.io.poses.jsontext import Raw, dumps, key_lines, load
from rotcli.math.axis_angle import axis_angle_to_matrix, matrix_to_axis_angle
from rotcli.math.pose import Poses

__all__ = ["FORMAT", "rotation_vectors_to_matrices", "matrices_to_rotation_vectors"]


def detect(name: str, head: bytes) -> bool:
    base = os.path.basename(name).lower()
    return base.startswith("reconstruction") and base.endswith(".json") or (
        head.lstrip().startswith(b"[") and b'"shots"' in head)


def rotation_vectors_to_matrices(rv) -> np.ndarray:
    """Rotation vectors (N, 3) (axis × angle, radians) → matrices (N, 3, 3).

    Examples
    --------
    >>> rotation_vectors_to_matrices([[0.0, 0.0, np.pi / 2]]).round(12)[0] + 0.0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    rv = np.asarray(rv, dtype=np.float64).reshape(-1, 3)
    angle = np.linalg.norm(rv, axis=1)
    axis = np.where(angle[:, None] > 0, rv, [0.0, 0.0, 1.0])
    return axis_angle_to_matrix(axis, angle)


def matrices_to_rotation_vectors(m) -> np.ndarray:
    """Matrices (N, 3, 3) → rotation vectors (N, 3), angle in [0, π]."""
    axis, angle = matrix_to_axis_angle(np.asarray(m, dtype=np.float64).reshape(-1, 3, 3))
    return axis * angle[:, None]


def _reference(rec: dict, source: str):
    ref = rec.get("reference_lla")
    if ref is None:
        path = os.path.join(os.path.dirname(source), "reference_lla.json")
        if source not in ("-", "<stdin>") and os.path.isfile(path):
            with open(path, "rb") as fh:
                ref, _ = load(fh.read(), path)
    if ref is None:
        return None
    try:
        return (float(ref["longitude"]), float(ref["latitude"]), float(ref.get("altitude", 0.0)))
    except (KeyError, TypeError, ValueError):
        raise DataError("reference_lla needs numbers 'latitude', 'longitude', 'altitude'",
                        source=source) from None


def _vector(shot, key: str, name: str, source: str, line) -> list[float]:
    value = shot.get(key) if isinstance(shot, dict) else None
    try:
        out = [float(v) for v in value]
    except (TypeError, ValueError):
        out = []
    if len(out) != 3 or any(isinstance(v, bool) for v in value):
        raise DataError(f"shot {name!r}: '{key}' must be 3 numbers, got {json.dumps(value)}",
                        source=source, line=line)
    return out


def read(data: bytes, source: str, options: PoseOptions) -> Poses:
    doc, text = load(data, source)
    if not isinstance(doc, list) or not all(isinstance(r, dict) and "shots" in r for r in doc):
        raise DataError("not an OpenSfM reconstruction.json: expected a list of "
                        "reconstructions with 'shots'", source=source)
    lines = key_lines(text, "translation")
    if len(lines) != sum(len(rec["shots"]) for rec in doc):   # rigs carry translations too
        lines = []
    names, rv, t, recs, shots, origins, where = [], [], [], [], [], [], []
    k = 0
    for ri, rec in enumerate(doc):
        origin = _reference(rec, source)
        for name, shot in rec["shots"].items():
            line = lines[k] if k < len(lines) else None
            rv.append(_vector(shot, "rotation", name, source, line))
            t.append(_vector(shot, "translation", name, source, line))
            names.append(name)
            recs.append(ri)
            shots.append(shot)
            origins.append(origin)
            where.append(line)
            k += 1
    rv = np.array(rv, dtype=np.float64).reshape(-1, 3)
    t = np.array(t, dtype=np.float64).reshape(-1, 3)
    bad = ~np.all(np.isfinite(rv) & np.isfinite(t), axis=1)
    keep = drop_invalid(bad, lambda i: f"shot {names[i]!r}: non-finite rotation or translation",
                        where if None not in where else None, source, options)
    r = rotation_vectors_to_matrices(np.where(bad[:, None], 0.0, rv))
    shot_arr = np.empty(len(shots), dtype=object)
    for i, s in enumerate(shots):
        shot_arr[i] = s
    fields = {"camera": np.array([str(s.get("camera", "")) for s in shots], dtype=object),
              "reconstruction": np.array(recs, dtype=np.int64), "opensfm_shot": shot_arr}
    meta = {"format": "opensfm",
            "opensfm_reconstructions": [{k2: v for k2, v in rec.items() if k2 != "shots"}
                                        for rec in doc]}
    if origins and all(o is not None for o in origins):
        meta["world"] = {"kind": "topocentric", "origin": np.array(origins, dtype=np.float64)}
    poses = Poses.from_world_to_camera(r, t, axes="cv", names=names, fields=fields, meta=meta)
    if not keep.all():
        poses = poses.take(keep)
        if "world" in meta:
            poses.meta["world"] = {"kind": "topocentric", "origin": meta["world"]["origin"][keep]}
    return poses


def write(poses: Poses, options: PoseOptions) -> bytes:
    r, t = poses.world_to_camera("cv")
    texts = numbers(np.column_stack([matrices_to_rotation_vectors(r), t]).reshape(-1),
                    options.precision)
    same = poses.meta.get("format") == "opensfm"
    if same:
        recs = [dict(rec) for rec in poses.meta["opensfm_reconstructions"]]
        index = poses.fields["reconstruction"]
        originals = poses.fields["opensfm_shot"]
    else:
        recs = [{"cameras": {}, "shots": {}, "points": {}}]
        index = np.zeros(len(poses), dtype=np.int64)
        originals = None
        cams = poses.fields.get("camera")
    shots: list[dict] = [dict() for _ in recs]
    for k in range(len(poses)):
        shot = dict(originals[k]) if originals is not None else {
            "camera": str(cams[k]) if cams is not None and cams[k] is not None else "unknown"}
        shot["rotation"] = [Raw(v) for v in texts[6 * k:6 * k + 3]]
        shot["translation"] = [Raw(v) for v in texts[6 * k + 3:6 * k + 6]]
        shots[int(index[k])][poses.names[k]] = shot
    out = []
    for rec, rec_shots in zip(recs, shots):
        rec = dict(rec)
        rec["shots"] = rec_shots
        out.append(rec)
    return (dumps(out) + "\n").encode("utf-8")


FORMAT = PoseFormat("opensfm", "OpenSfM reconstruction.json (axis-angle world->camera, cv axes)",
                    detect, read, write)
