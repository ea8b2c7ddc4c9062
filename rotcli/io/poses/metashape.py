"""Metashape: ``cameras.xml`` (read) and the "Omega Phi Kappa" text export (read, write).

``cameras.xml`` definition (Agisoft Metashape Python API reference,
``Camera.transform`` and ``Chunk.transform`` / ``Component.transform``; the
XML written by *File → Export → Export Cameras → Agisoft XML*; the same
reading as nerfstudio's ``process_data/metashape_utils.py``):

- ``<camera id label sensor_id [component_id]>`` holds ``<transform>``: 16
  numbers, a row-major 4×4 camera→chunk matrix ``[R | C]`` whose camera axes
  are x right, y down, z along the view (cv).  A camera without
  ``<transform>`` is not aligned: skipped, with one warning and a count.
  Cameras may sit inside ``<group>`` elements.
- The chunk (Metashape 1.x: ``<chunk><transform>``; 2.x: per component,
  ``<components><component id><transform>``, chosen by the camera's
  ``component_id``) maps chunk coordinates to the world:
  ``X = T + s·R·x`` from ``<rotation>`` (9, row-major), ``<translation>``
  and ``<scale>`` (absent: identity, zeros, 1).  A camera uses its
  component's transform when it has one, else the chunk's: never both.
- So ``R_world = R_chunk·R_camera`` (cv axes, then ×D to photo axes) and
  ``C = T + s·R_chunk·C_camera``.  When the chunk is georeferenced
  (``<reference>`` a CRS other than ``LOCAL_CS``) the world is geocentric
  (ECEF of the reference CRS's datum): ``--crs`` then carries the poses into
  a map CRS (:mod:`rotcli.geodesy.poses`).

The text export is :mod:`rotcli.io.poses.opk_text`; ``--to metashape``
writes that text.
"""

from __future__ import annotations

import os
from xml.parsers import expat

import numpy as np

from rotcli.errors import DataError
from rotcli.io.poses.base import PoseFormat, PoseOptions, decode_rotations
from rotcli.io.poses.opk_text import METASHAPE_TEXT
from rotcli.math.pose import Poses

__all__ = ["FORMAT"]

_text_detect, _text_read, _text_write = METASHAPE_TEXT


def detect(name: str, head: bytes) -> bool:
    if _text_detect(name, head):
        return True
    return os.path.basename(name).lower().endswith(".xml") or (
        b"<document" in head and b"<chunk" in head)


def read(data: bytes, source: str, options: PoseOptions) -> Poses:
    """Read ``cameras.xml`` or the ΩΦΚ text export (told apart by content)."""
    if data.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"<"):
        return _read_xml(data, source, options)
    return _text_read(data, source, options)


def _numbers(text: str, count: int, what: str, source: str, line: int) -> np.ndarray:
    parts = text.split()
    try:
        values = np.array([float(p) for p in parts], dtype=np.float64)
    except ValueError:
        raise DataError(f"<{what}>: not {count} numbers: {text.strip()[:60]!r}", source=source,
                        line=line) from None
    if len(values) != count:
        raise DataError(f"<{what}>: expected {count} numbers, got {len(values)}",
                        source=source, line=line)
    return values


class _Parser:
    """expat handlers collecting what poses need, with line numbers."""

    def __init__(self, source: str):
        self.source = source
        self.stack: list[str] = []
        self.texts: list[list[str]] = []
        self.lines: list[int] = []
        self.cameras: list[dict] = []
        self.chunk_transform: dict | None = None
        self.components: dict[str, dict] = {}
        self.component: str | None = None
        self.transform: dict | None = None
        self.reference: str | None = None
        self.camera: dict | None = None

    def start(self, name, attrs):
        line = self.parser.CurrentLineNumber
        parent = self.stack[-1] if self.stack else None
        self.stack.append(name)
        self.texts.append([])
        self.lines.append(line)
        if name == "chunk" and any(s == "chunk" for s in self.stack[:-1]):
            raise DataError("nested <chunk> elements", source=self.source, line=line)
        if name == "chunk" and self.cameras:
            raise DataError("more than one <chunk>: export one chunk per cameras.xml",
                            source=self.source, line=line)
        if name == "camera" and parent in ("cameras", "group"):
            self.camera = {"attrs": dict(attrs), "line": line, "transform": None}
            self.cameras.append(self.camera)
        elif name == "component" and parent == "components":
            self.component = attrs.get("id")
        elif name == "transform" and parent in ("chunk", "component"):
            self.transform = {"line": line}
            if parent == "chunk":
                self.chunk_transform = self.transform
            else:
                self.components[self.component] = self.transform

    def end(self, name):
        self.stack.pop()
        text = "".join(self.texts.pop())
        line = self.lines.pop()
        parent = self.stack[-1] if self.stack else None
        if name == "transform" and parent == "camera" and self.camera is not None:
            self.camera["transform"] = _numbers(text, 16, "transform", self.source, line)
            self.camera["transform_line"] = line
        elif name in ("rotation", "translation", "scale") and parent == "transform" \
                and self.transform is not None and len(self.stack) >= 2 \
                and self.stack[-2] in ("chunk", "component"):
            count = {"rotation": 9, "translation": 3, "scale": 1}[name]
            self.transform[name] = _numbers(text, count, name, self.source, line)
        elif name == "transform" and parent in ("chunk", "component"):
            self.transform = None
        elif name == "camera" and parent in ("cameras", "group"):
            self.camera = None
        elif name == "reference" and parent == "chunk":
            self.reference = text.strip()

    def chars(self, data):
        if self.texts:
            self.texts[-1].append(data)

    def run(self, data: bytes):
        self.parser = expat.ParserCreate()
        self.parser.StartElementHandler = self.start
        self.parser.EndElementHandler = self.end
        self.parser.CharacterDataHandler = self.chars
        try:
            self.parser.Parse(data, True)
        except expat.ExpatError as err:
            raise DataError(f"not well-formed XML: {expat.ErrorString(err.code)}",
                            source=self.source, line=err.lineno) from None
        return self


def _similarity(transform: dict | None, source: str):
    if transform is None:
        return np.eye(3), np.zeros(3), 1.0
    r = transform.get("rotation", np.eye(3).reshape(-1)).reshape(3, 3)
    from rotcli.math.matrix import describe_matrix_problem, matrix_problems

    if matrix_problems(r):
        raise DataError(f"chunk <rotation>: {describe_matrix_problem(r).text()}", source=source,
                        line=transform["line"])
    s = float(transform.get("scale", [1.0])[0])
    if not np.isfinite(s) or s <= 0:
        raise DataError(f"chunk <scale> must be positive, got {s!r}", source=source,
                        line=transform["line"])
    return r, transform.get("translation", np.zeros(3)), s


def _read_xml(data: bytes, source: str, options: PoseOptions) -> Poses:
    p = _Parser(source).run(data)
    aligned = [c for c in p.cameras if c["transform"] is not None]
    missing = len(p.cameras) - len(aligned)
    if missing:
        options.report(f"warning: {source}: {missing} camera{'s' if missing > 1 else ''} "
                       "without <transform> (not aligned) skipped")
    n = len(aligned)
    t4 = np.array([c["transform"] for c in aligned], dtype=np.float64).reshape(n, 4, 4)
    lines = np.array([c["transform_line"] for c in aligned], dtype=np.int64)
    r_cam, keep = decode_rotations("matrix", t4[:, :3, :3].reshape(n, 9), source, lines, options,
                                   "camera <transform>: ")
    rot = np.empty((n, 3, 3))
    center = np.empty((n, 3))
    for k, cam in enumerate(aligned):
        comp = cam["attrs"].get("component_id")
        transform = p.components.get(comp) if comp in p.components else p.chunk_transform
        r, t, s = _similarity(transform, source)
        rot[k] = r @ r_cam[k]
        center[k] = t + s * (r @ t4[k, :3, 3])
    georeferenced = (p.reference is not None and not p.reference.startswith("LOCAL_CS")
                     and (p.chunk_transform is not None or bool(p.components)))
    meta = {"format": "metashape"}
    if georeferenced:
        meta["world"] = {"kind": "geocentric", "crs_wkt": p.reference}

    def attr(key):
        return np.array([c["attrs"].get(key) for c in aligned], dtype=object)

    poses = Poses.from_camera_to_world(rot, center, axes="cv", names=[c["attrs"].get("label") or c["attrs"].get("id", "")
                                              for c in aligned],
                                       fields={"image_id": attr("id"), "camera": attr("sensor_id"),
                                               "line": lines}, meta=meta)
    return poses if keep.all() else poses.take(keep)


FORMAT = PoseFormat("metashape", "Metashape cameras.xml (read) and Omega Phi Kappa text "
                    "(camera->world)", detect, read, _text_write)
