"""COLMAP ``images.txt`` and ``images.bin``.

Definition (COLMAP documentation, "Output format", and ``src/colmap/scene/
reconstruction_io.cc``; checked against pycolmap 4.2.1 in the tests):

- ``images.txt``: comment lines start with ``#``; each image is two lines,
  ``IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME`` and then its POINTS2D
  line ``X Y POINT3D_ID …`` (which may be empty).  Blank lines outside an
  image are skipped, as COLMAP does.
- The pose is world→camera, ``x_c = R(q)·X + t``, quaternion Hamilton and
  scalar first (``QW`` first), camera axes x right, y down, z forward (cv);
  the centre is ``C = −Rᵀ·t``.
- ``images.bin`` (little-endian): ``uint64`` number of images; per image
  ``uint32 image_id``, 4 ``double`` QW QX QY QZ, 3 ``double`` TX TY TZ,
  ``uint32 camera_id``, the name ``\\0``-terminated, ``uint64`` number of
  points, then per point ``double x, double y, uint64 point3D_id``
  (``2⁶⁴ − 1`` for none).
- A NAME is one token: COLMAP's text reader stops at the first space, so a
  name with spaces is an error here rather than a silently shortened name.

COLMAP → COLMAP keeps every comment line and each POINTS2D line as it was
(between text and binary the points are re-encoded).  From another format:
``IMAGE_ID`` is the ``image_id`` field if every value is an integer ≥ 1, else
1…N; ``CAMERA_ID`` the ``camera`` field if every value is an integer ≥ 1,
else each distinct camera gets 1, 2, … in order (all 1 without cameras);
POINTS2D lines are empty.
"""

from __future__ import annotations

import os
import re
import struct

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import (PoseFormat, PoseOptions, decode_rotations, numbers,
                                  parse_float, text_lines)
from rotcli.math.pose import Poses

__all__ = ["FORMAT", "integer_ids"]

HEADER = ("# Image list with two lines of data per image:\n"
          "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
          "#   POINTS2D[] as (X, Y, POINT3D_ID)\n")
_FIELDS = ("IMAGE_ID", "QW", "QX", "QY", "QZ", "TX", "TY", "TZ", "CAMERA_ID", "NAME")
_NO_POINT = 2**64 - 1
_SPACE = re.compile(r"\s")


def detect(name: str, head: bytes) -> bool:
    base = os.path.basename(name).lower()
    return (base.startswith("images") and base.endswith(".txt")) or base.endswith(".bin") or \
        b"IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME" in head or _looks_binary(head)


def _looks_binary(head: bytes) -> bool:
    """The first record of an images.bin: a count, a unit quaternion, a name."""
    if len(head) < 80 or b"\0" not in head[:8]:
        return False
    count, _, *vals = struct.unpack_from("<QI7dI", head, 0)[:9]
    end = head.find(b"\0", 72)
    return 0 < count and abs(sum(v * v for v in vals[:4]) - 1.0) < 1e-6 and end > 72


def _int(text: str, what: str, source: str, line: int) -> int:
    if not text.isdigit():
        raise DataError(f"{what}: expected a non-negative integer, got {text!r}", source=source,
                        line=line)
    return int(text)


def read(data: bytes, source: str, options: PoseOptions) -> Poses:
    """Read ``images.txt`` (or, by content, ``images.bin``) into the pose model."""
    if _is_binary(data, source):
        return _read_binary(data, source, options)
    lines = text_lines(data, source)
    if lines and lines[-1] == "":
        lines.pop()
    rows, where, points, before = [], [], [], []
    pending: list[str] = []
    i = 0
    while i < len(lines):
        text = lines[i]
        stripped = text.strip()
        if not stripped or stripped[0] == "#":
            pending.append(text)
            i += 1
            continue
        tokens = stripped.split()
        if len(tokens) != 10:
            _bad_fields(tokens, source, i + 1)
        rows.append(tokens)
        where.append(i + 1)
        if i + 1 >= len(lines):
            raise DataError(f"image {tokens[0]} has no POINTS2D line (truncated file?)",
                            source=source, line=i + 1)
        points.append(lines[i + 1])
        before.append(pending)
        pending = []
        i += 2
    ids, cams, names, arr = _columns(rows, where, source)
    meta = {"format": "colmap", "colmap_after": pending}
    return _poses(arr, ids, cams, names, where, {"colmap_points2d": points,
                                                  "colmap_before": before}, meta, source, options)


def _bad_fields(tokens, source: str, line: int):
    if len(tokens) < 10:
        raise DataError(f"an image line has {len(_FIELDS)} fields ({', '.join(_FIELDS)}), "
                        f"this one has {len(tokens)}", source=source, line=line)
    raise DataError(f"text after NAME {tokens[9]!r}: COLMAP names cannot contain spaces "
                    "(COLMAP would read only the first word)", source=source, line=line)


def _columns(rows, where, source: str):
    """IMAGE_ID, CAMERA_ID, NAME and the 7 pose numbers of the image lines, vectorised;
    the first bad field is an error naming its line."""
    from rotcli.io.numtext import parse_numbers

    cols = list(zip(*rows)) if rows else [()] * 10
    for j in (0, 8):
        if not "".join(cols[j]).isdigit() or not all(cols[j]):
            k = next(k for k, v in enumerate(cols[j]) if not v.isdigit())
            _int(cols[j][k], _FIELDS[j], source, where[k])
    flat = [t for j in range(1, 8) for t in cols[j]]
    try:
        arr = parse_numbers(flat).reshape(7, -1).T
    except ValueError as err:
        j, k = divmod(err.args[0], len(rows))
        parse_float(flat[err.args[0]], source=source, line=where[k], what=_FIELDS[1 + j])
        raise
    return (np.array(cols[0], dtype=np.int64), list(cols[8]), list(cols[9]),
            np.ascontiguousarray(arr, dtype=np.float64))


def _poses(arr, ids, cams, names, where, extra, meta, source, options) -> Poses:
    r, keep = decode_rotations("quat", arr[:, :4], source, where, options)
    fields = {"image_id": np.array(ids, dtype=np.int64), "camera": _objects([str(c) for c in cams]),
              "line": np.array(where if where is not None else np.arange(1, len(ids) + 1),
                               dtype=np.int64)}
    fields.update({k: _objects(v) for k, v in extra.items()})
    poses = Poses.from_world_to_camera(r, arr[:, 4:7], axes="cv", names=names,
                                       fields=fields, meta=meta)
    return poses if keep.all() else poses.take(keep)


def _objects(values) -> np.ndarray:
    out = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):   # element by element: a value may itself be a list
        out[i] = v
    return out


def _is_binary(data: bytes, source: str) -> bool:
    if source.lower().endswith(".bin"):
        return True
    return len(data) >= 8 and b"\0" in data[:64]


def _read_binary(data: bytes, source: str, options: PoseOptions) -> Poses:
    def truncated(k: int):
        return DataError(f"truncated images.bin: image {k + 1} of {count} is incomplete "
                         f"(file of {len(data)} bytes)", source=source)

    if len(data) < 8:
        raise DataError("not a COLMAP images.bin: shorter than its 8-byte image count",
                        source=source)
    (count,) = struct.unpack_from("<Q", data, 0)
    if count > len(data) // 64:
        raise DataError(f"not a COLMAP images.bin: {count} images cannot fit in "
                        f"{len(data)} bytes", source=source)
    pos = 8
    head = struct.Struct("<I7dI")
    ids, cams, names, vals, points = [], [], [], [], []
    for k in range(count):
        if pos + head.size > len(data):
            raise truncated(k)
        rec = head.unpack_from(data, pos)
        pos += head.size
        end = data.find(b"\0", pos)
        if end < 0:
            raise truncated(k)
        names.append(data[pos:end].decode("utf-8", "surrogateescape"))
        pos = end + 1
        if pos + 8 > len(data):
            raise truncated(k)
        (npts,) = struct.unpack_from("<Q", data, pos)
        pos += 8
        if pos + 24 * npts > len(data):
            raise truncated(k)
        points.append(np.frombuffer(data, dtype=_POINT, count=npts, offset=pos))
        pos += 24 * npts
        ids.append(rec[0])
        vals.append(rec[1:8])
        cams.append(rec[8])
    if pos != len(data):
        raise DataError(f"not a COLMAP images.bin: {len(data) - pos} bytes after the last of "
                        f"{count} images", source=source)
    arr = np.array(vals, dtype=np.float64).reshape(-1, 7)
    meta = {"format": "colmap", "colmap_after": []}
    before = [[] for _ in ids]
    if before:
        before[0] = HEADER.splitlines()     # written as text: COLMAP's own header
    extra = {"colmap_points2d": points, "colmap_before": before}
    return _poses(arr, ids, cams, names, None, extra, meta, source, options)


_POINT = np.dtype([("x", "<f8"), ("y", "<f8"), ("id", "<u8")])


def integer_ids(values, n: int) -> np.ndarray | None:
    """The values as integers ≥ 1 if every one is such an integer, else None.

    Examples
    --------
    >>> integer_ids(["3", 4], 2).tolist(), integer_ids(["a", "b"], 2)
    ([3, 4], None)
    """
    if values is None or len(values) != n:
        return None
    arr = np.asarray(values)
    if arr.dtype.kind not in "iu":
        texts = [str(v) for v in values]
        if not all(texts) or not "".join(texts).isdigit() or max(map(len, texts), default=0) > 10:
            return None
        arr = np.array(texts, dtype=np.int64)
    if len(arr) and (arr.min() < 1 or arr.max() >= 2**32):
        return None
    return arr.astype(np.int64)


def _camera_ids(poses: Poses) -> np.ndarray:
    cams = poses.fields.get("camera")
    ids = integer_ids(cams, len(poses))
    if ids is not None:
        return ids
    if cams is None:
        return np.ones(len(poses), dtype=np.int64)
    order: dict = {}
    return np.array([order.setdefault(c, len(order) + 1) for c in cams], dtype=np.int64)


def _image_ids(poses: Poses) -> np.ndarray:
    ids = integer_ids(poses.fields.get("image_id"), len(poses))
    if ids is None or len(set(ids.tolist())) != len(ids):
        return np.arange(1, len(poses) + 1, dtype=np.int64)
    return ids


def _check_names(poses: Poses) -> None:
    names = poses.names.tolist()
    if names and (not min(map(len, names)) or _SPACE.search("".join(names))):
        name = next(n for n in names if not n or _SPACE.search(n))
        raise DataError(f"COLMAP image names cannot be empty or contain spaces: {name!r}")


def _points_text(p) -> str:
    if isinstance(p, str):
        return p
    if p is None or len(p) == 0:
        return ""
    ids = p["id"].astype(object)
    ids[p["id"] == _NO_POINT] = -1
    xy = numbers(np.column_stack([p["x"], p["y"]]).reshape(-1))
    return " ".join(f"{xy[2 * i]} {xy[2 * i + 1]} {ids[i]}" for i in range(len(p)))


def _points_binary(p, name: str) -> np.ndarray:
    if not isinstance(p, str):
        return np.zeros(0, _POINT) if p is None else p
    tokens = p.split()
    if len(tokens) % 3:
        raise DataError(f"image {name!r}: its POINTS2D line has {len(tokens)} values, "
                        "not triples (X, Y, POINT3D_ID)")
    out = np.zeros(len(tokens) // 3, _POINT)
    out["x"] = [float(t) for t in tokens[0::3]]
    out["y"] = [float(t) for t in tokens[1::3]]
    out["id"] = [_NO_POINT if int(t) < 0 else int(t) for t in tokens[2::3]]
    return out


def _qt(poses: Poses):
    from rotcli.math.quaternion import matrix_to_quat

    r, t = poses.world_to_camera("cv")
    return matrix_to_quat(r), t


def write(poses: Poses, options: PoseOptions) -> bytes:
    """``images.txt`` text, or the binary model when the output is named ``*.bin``."""
    _check_names(poses)
    q, t = _qt(poses)
    image_ids, cam_ids = _image_ids(poses), _camera_ids(poses)
    same = poses.meta.get("format") == "colmap"
    points = poses.fields.get("colmap_points2d") if same else None
    if options.output_name and options.output_name.lower().endswith(".bin"):
        out = [struct.pack("<Q", len(poses))]
        head = struct.Struct("<I7dI")
        for k in range(len(poses)):
            pts = _points_binary(points[k] if points is not None else None, poses.names[k])
            out.append(head.pack(int(image_ids[k]), *q[k].tolist(), *t[k].tolist(),
                                 int(cam_ids[k])))
            out.append(poses.names[k].encode("utf-8", "surrogateescape") + b"\0")
            out.append(struct.pack("<Q", len(pts)) + pts.astype(_POINT).tobytes())
        return b"".join(out)
    cols = [numbers(col, options.precision) for col in np.column_stack([q, t]).T]
    rows = list(map(" ".join, zip(map(str, image_ids.tolist()), *cols,
                                  map(str, cam_ids.tolist()), poses.names.tolist())))
    if not same:   # each image line and its empty POINTS2D line
        return (HEADER + "".join(row + "\n\n" for row in rows)).encode("utf-8",
                                                                         "surrogateescape")
    before = poses.fields.get("colmap_before")
    lines = []
    for k in range(len(poses)):
        lines.extend(before[k])
        lines.append(rows[k])
        lines.append(_points_text(points[k]))
    lines.extend(poses.meta.get("colmap_after", []))
    return ("\n".join(lines) + "\n").encode("utf-8", "surrogateescape")


FORMAT = PoseFormat("colmap", "COLMAP images.txt / images.bin (world->camera, cv axes)",
                    detect, read, write)
