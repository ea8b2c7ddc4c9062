"""nerfstudio ``transforms.json``.

Definition (nerfstudio documentation, *Data conventions*: "camera-to-world
… OpenGL/Blender convention … +X right, +Y up, +Z pointing back";
``nerfstudio/process_data/colmap_utils.py`` ``colmap_to_json``: ``c2w =
inv(w2c)``, then ``c2w[0:3, 1:3] *= -1`` from COLMAP's OpenCV axes):

- ``frames[k].transform_matrix``: a 4×4 row-major camera→world matrix
  ``[[R, C], [0, 0, 0, 1]]``, camera axes x right, y up, z back (photo), so
  its 3×3 block *is* R_ΩΦΚ and its last column the centre.
- ``frames[k].file_path`` is the image name.
- Every other key (of the file and of each frame: intrinsics, ``applied_transform``,
  masks…) is kept when nerfstudio is written from nerfstudio.

rotcli never permutes the world: nerfstudio's own ``colmap_to_json`` swaps
world axes (``c2w[[0, 2, 1]]``, ``c2w[2] *= -1``, recorded in
``applied_transform``) unless ``keep_original_world_coordinate``; rotcli
writes COLMAP's world as is (as with ``keep_original_world_coordinate``) and
reads a file's world as is, leaving ``applied_transform`` untouched.
"""

from __future__ import annotations

import os

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import PoseFormat, PoseOptions, decode_rotations, numbers
from rotcli.io.poses.jsontext import Raw, dumps, key_lines, load
from rotcli.math.pose import Poses

__all__ = ["FORMAT"]


def detect(name: str, head: bytes) -> bool:
    base = os.path.basename(name).lower()
    return base.startswith("transforms") and base.endswith(".json") or (
        b'"frames"' in head and b'"transform_matrix"' in head)


def _matrix(value, k: int, source: str, line) -> np.ndarray:
    try:
        m = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        m = None
    if m is None or m.shape not in ((4, 4), (3, 4)):
        raise DataError(f"frames[{k}].transform_matrix: expected a 4x4 matrix of numbers",
                        source=source, line=line)
    if m.shape == (4, 4) and not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
        raise DataError(f"frames[{k}].transform_matrix: last row must be 0 0 0 1, got "
                        f"{' '.join(map(repr, m[3].tolist()))}", source=source, line=line)
    return m[:3]


def read(data: bytes, source: str, options: PoseOptions) -> Poses:
    doc, text = load(data, source)
    if not isinstance(doc, dict) or not isinstance(doc.get("frames"), list):
        raise DataError("not a nerfstudio transforms.json: no 'frames' list", source=source)
    lines = key_lines(text, "transform_matrix")
    frames = doc["frames"]
    if len(lines) != len(frames):
        lines = [None] * len(frames)
    mats, names = [], []
    for k, frame in enumerate(frames):
        if not isinstance(frame, dict) or "transform_matrix" not in frame:
            raise DataError(f"frames[{k}] has no transform_matrix", source=source, line=lines[k])
        name = frame.get("file_path")
        if not isinstance(name, str):
            raise DataError(f"frames[{k}] has no file_path", source=source, line=lines[k])
        mats.append(_matrix(frame["transform_matrix"], k, source, lines[k]))
        names.append(name)
    m = np.array(mats, dtype=np.float64).reshape(-1, 3, 4)
    r, keep = decode_rotations("matrix", m[:, :, :3].reshape(-1, 9), source,
                               None if None in lines else lines, options)
    records = np.empty(len(frames), dtype=object)
    for k, frame in enumerate(frames):
        records[k] = {key: v for key, v in frame.items()}
    top = {key: v for key, v in doc.items() if key != "frames"}
    poses = Poses.from_camera_to_world(r, m[:, :, 3], axes="photo", names=names,
                                       fields={"nerfstudio_frame": records},
                                       meta={"format": "nerfstudio", "nerfstudio_top": top})
    return poses if keep.all() else poses.take(keep)


def write(poses: Poses, options: PoseOptions) -> bytes:
    """``transforms.json`` with one frame per camera (camera→world 4×4, photo axes)."""
    same = poses.meta.get("format") == "nerfstudio"
    top = dict(poses.meta.get("nerfstudio_top", {})) if same else {}
    records = poses.fields.get("nerfstudio_frame") if same else None
    n = len(poses)
    block = np.zeros((n, 4, 4))
    block[:, :3, :3] = poses.rotation
    block[:, :3, 3] = poses.center
    block[:, 3, 3] = 1.0
    texts = numbers(block.reshape(-1), options.precision)
    frames = []
    for k in range(n):
        frame = dict(records[k]) if records is not None else {"file_path": poses.names[k]}
        frame["file_path"] = poses.names[k]
        row = texts[16 * k:16 * (k + 1)]
        frame["transform_matrix"] = [[Raw(v) for v in row[4 * i:4 * i + 4]] for i in range(4)]
        frames.append(frame)
    top["frames"] = frames
    return (dumps(top) + "\n").encode("utf-8")


FORMAT = PoseFormat("nerfstudio", "nerfstudio transforms.json (camera->world 4x4, OpenGL axes)",
                    detect, read, write)
