"""Bundler ``bundle.out`` (v0.3).

Definition (N. Snavely, *Bundler v0.4 User's Manual*, "Output format")::

    # Bundle file v0.3
    <num_cameras> <num_points>
    <f> <k1> <k2>          per camera: focal length (pixels), radial distortion
    <R>                    3 lines: the 3×3 rotation, row-major
    <t>                    1 line: the translation
    <point>…               3 lines per point (position, colour, view list)

- ``X_cam = R·X + t`` (world→camera); "the camera looks down its −z axis,
  x right, y up": photogrammetric camera axes, so ``R = R_ΩΦΚᵀ`` and
  ``C = −Rᵀ·t``.
- A camera that was not reconstructed is written as zeros: skipped here with
  one warning and a count.
- Names are not in the file: they come from ``list.txt`` beside it (first
  word per line, Bundler's image list) when it has one line per camera, else
  the 0-based camera index.

Written: ``f k1 k2`` from the ``focal``/``k1``/``k2`` fields (0 when
unknown); Bundler → Bundler keeps the points when every camera is
written (their view lists index the cameras); otherwise 0 points.
"""

from __future__ import annotations

import os

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import (PoseFormat, PoseOptions, decode_rotations, numbers,
                                  parse_float, text_lines)
from rotcli.math.pose import Poses

__all__ = ["FORMAT", "list_names"]

_MAGIC = "# Bundle file v0.3"


def detect(name: str, head: bytes) -> bool:
    return os.path.basename(name).lower().endswith(".out") or head.startswith(b"# Bundle file")


def list_names(source: str, n: int) -> list[str] | None:
    """Image names from ``list.txt`` beside ``source`` (one line per camera), or None."""
    if source in ("-", "<stdin>"):
        return None
    path = os.path.join(os.path.dirname(source), "list.txt")
    if not os.path.isfile(path):
        return None
    with open(path, encoding="utf-8", errors="surrogateescape") as fh:
        names = [ln.split()[0] for ln in fh.read().splitlines() if ln.strip()]
    return names if len(names) == n else None


def read(data: bytes, source: str, options: PoseOptions) -> Poses:
    lines = text_lines(data, source)
    rows: list[tuple[int, list[str]]] = []
    for i, text in enumerate(lines, start=1):
        if text.strip() and not text.lstrip().startswith("#"):
            rows.append((i, text.split()))
    if not lines or not lines[0].startswith("# Bundle file"):
        raise DataError(f"not a Bundler file: the first line must be {_MAGIC!r}", source=source,
                        line=1)
    if not rows or len(rows[0][1]) != 2 or not all(t.isdigit() for t in rows[0][1]):
        raise DataError("expected '<num_cameras> <num_points>'", source=source,
                        line=rows[0][0] if rows else 1)
    n = int(rows[0][1][0])
    if len(rows) < 1 + 5 * n:
        raise DataError(f"truncated: {n} cameras need {5 * n} lines after the counts, the file "
                        f"has {len(rows) - 1}", source=source,
                        line=rows[-1][0])
    vals = np.empty((n, 15))
    where = np.empty(n, dtype=np.int64)
    for k in range(n):
        block = rows[1 + 5 * k:6 + 5 * k]
        where[k] = block[0][0]
        flat = []
        for line, tokens in block:
            if len(tokens) != 3:
                raise DataError(f"camera {k}: expected 3 numbers on this line, got "
                                f"{len(tokens)}", source=source, line=line)
            flat += [parse_float(t, source=source, line=line, what=f"camera {k}")
                     for t in tokens]
        vals[k] = flat
    unset = np.all(vals[:, 3:12] == 0, axis=1)
    if unset.any():
        options.report(f"warning: {source}: {int(unset.sum())} camera"
                       f"{'s' if unset.sum() > 1 else ''} not reconstructed (all zeros) skipped")
    r, keep = decode_rotations("matrix", np.where(unset[:, None], np.eye(3).reshape(-1),
                                                  vals[:, 3:12]), source, where, options, "R: ")
    keep &= ~unset
    names = list_names(source, n) or [str(k) for k in range(n)]
    fields = {"focal": vals[:, 0].copy(), "k1": vals[:, 1].copy(), "k2": vals[:, 2].copy(),
              "line": where}
    rest = [lines[i - 1] for i, _ in rows[1 + 5 * n:]]
    meta = {"format": "bundler", "bundler_points": (int(rows[0][1][1]), rest, n)}
    poses = Poses.from_world_to_camera(r, vals[:, 12:15], axes="photo", names=names,
                                       fields=fields, meta=meta)
    return poses if keep.all() else poses.take(keep)


def write(poses: Poses, options: PoseOptions) -> bytes:
    r, t = poses.world_to_camera("photo")
    n = len(poses)
    intr = np.zeros((n, 3))
    for j, key in enumerate(("focal", "k1", "k2")):
        if key in poses.fields:
            intr[:, j] = np.asarray(poses.fields[key], dtype=np.float64)
    texts = numbers(np.column_stack([intr, r.reshape(-1, 9), t]).reshape(-1), options.precision)
    npoints, rest = (0, [])
    if poses.meta.get("format") == "bundler" and "bundler_points" in poses.meta:
        npoints, rest, cameras = poses.meta["bundler_points"]
        if cameras != n:   # the points' view lists index the cameras: only all of them
            npoints, rest = (0, [])
    out = [_MAGIC, f"{n} {npoints}"]
    for k in range(n):
        row = texts[15 * k:15 * (k + 1)]
        out += [" ".join(row[3 * i:3 * i + 3]) for i in range(5)]
    out += rest
    return ("\n".join(out) + "\n").encode("utf-8", "surrogateescape")


FORMAT = PoseFormat("bundler", "Bundler bundle.out v0.3 (R, t world->camera, camera looks "
                    "along -z)", detect, read, write)
