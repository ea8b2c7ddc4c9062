"""Camera pose files: one registry of formats, each read into and written from
:class:`rotcli.math.pose.Poses` (camera→world R in photogrammetric axes = R_ΩΦΚ,
camera centre C).

Formats
-------
========== ============================== ============== ================== ===============================
format     stored                         direction      camera axes        source of the definition
========== ============================== ============== ================== ===============================
colmap     ``IMAGE_ID QW QX QY QZ TX TY   world→camera   x right, y down,   COLMAP docs "Output format";
           TZ CAMERA_ID NAME`` (+POINTS2D  x_c = R·X + t  z forward (cv)     reconstruction_io.cc; pycolmap
           line); images.bin; q Hamilton,  C = −Rᵀ·t
           scalar first
opensfm    shots ``rotation`` (axis–angle world→camera   cv                 OpenSfM docs; types.py /
           vector, rad), ``translation``  x_c = R·X + t                     pygeometry Pose; kapture
           (topocentric at reference_lla)
nerfstudio ``frames[].transform_matrix``  camera→world   x right, y up,     nerfstudio "Data conventions";
           4×4 row-major [R C; 0 0 0 1]                  z back (photo)     colmap_utils.colmap_to_json
metashape  cameras.xml camera             camera→chunk   cv (z along the    Metashape API Camera.transform,
           ``<transform>`` 4×4 + chunk /  →world         view)              Chunk/Component.transform;
           component rotation,                                              nerfstudio metashape_utils
           translation, scale; text:
           ``PhotoID X Y Z Ω Φ Κ r11…r33`` camera→world  photo              Metashape manual, export cameras
pix4d      ``imageName X Y Z Omega Phi    camera→world   photo              Pix4Dmapper output files
           Kappa``
bundler    per camera ``f k1 k2``, R (3   world→camera   x right, y up,     Snavely, Bundler user manual
           lines), t                      x_c = R·X + t  z back (photo)     (bundle.out v0.3)
nvm        ``name f qw qx qy qz cx cy cz  world→camera,  cv                 Wu, VisualSFM "NVM file format"
           k 0`` (the centre C)           x_c = R(X−C)
csv        name, position, any rotation   --pose c2w|    --camera-axes      rotcli (SPEC §7)
           form (told from the header)    w2c            photo|cv
========== ============================== ============== ================== ===============================

Hence ``R_COLMAP = D·R_ΩΦΚᵀ`` with ``D = diag(1, −1, −1)`` and nerfstudio's
3×3 block = R_ΩΦΚ.  Each module's docstring gives its layout in full.

Examples
--------
>>> import io, rotcli.io.poses as rp
>>> text = b"1 1 0 0 0 0 0 5 1 a.jpg\\n\\n"        # COLMAP: identity w2c, t = (0, 0, 5)
>>> poses = rp.read_poses(io.BytesIO(text), "colmap")
>>> poses.center.tolist(), poses.rotation[0].diagonal().tolist()
([[0.0, 0.0, -5.0]], [1.0, -1.0, -1.0])
>>> print(rp.write_poses(poses, None, "pix4d").decode(), end="")
imageName X Y Z Omega Phi Kappa
a.jpg 0.0 0.0 -5.0 180.0 0.0 0.0
"""

from __future__ import annotations

import os

from rotcli.errors import DataError
from rotcli.io.poses import bundler, colmap, csv, metashape, nerfstudio, nvm, opensfm, opk_text
from rotcli.io.poses.base import PoseFormat, PoseOptions

__all__ = ["FORMATS", "POSE_FORMATS", "PoseFormat", "PoseOptions", "register", "detect_format", "read_poses",
           "write_poses", "output_format"]

#: name → format record; the one place that lists the formats.
FORMATS: dict[str, PoseFormat] = {}


POSE_FORMATS = FORMATS   # the name under which ``rotcli`` exports the registry


def register(fmt: PoseFormat) -> None:
    """Add a format to the registry (a later record of the same name replaces it)."""
    FORMATS[fmt.name] = fmt


for _fmt in (colmap.FORMAT, opensfm.FORMAT, nerfstudio.FORMAT, metashape.FORMAT, opk_text.PIX4D,
             bundler.FORMAT, nvm.FORMAT, csv.FORMAT):
    register(_fmt)


def detect_format(name: str, head: bytes = b"") -> str | None:
    """The format of a file from its name and first bytes (content first), or None.

    Examples
    --------
    >>> detect_format("sparse/0/images.bin"), detect_format("x.txt", b"NVM_V3\\n")
    ('colmap', 'nvm')
    """
    by_content = [f.name for f in FORMATS.values() if head and f.detect("", head)]
    if len(by_content) == 1:
        return by_content[0]
    by_name = [f.name for f in FORMATS.values() if f.detect(name, b"")]
    if len(by_name) == 1:
        return by_name[0]
    return by_content[0] if by_content else None


def output_format(name: str) -> str | None:
    """The format an output file name implies (``images.bin`` → colmap), or None."""
    return detect_format(name, b"") if name not in (None, "-") else None


def _read_source(source) -> tuple[bytes, str]:
    if hasattr(source, "read"):
        return source.read(), getattr(source, "name", "<stdin>") if isinstance(
            getattr(source, "name", None), str) else "<stdin>"
    if source in (None, "-"):
        import sys

        return sys.stdin.buffer.read(), "<stdin>"
    name = os.fspath(source)
    try:
        with open(name, "rb") as fh:
            return fh.read(), name
    except IsADirectoryError:
        raise DataError("is a directory (give the pose file inside it)", source=name) from None
    except OSError as err:
        raise DataError(f"cannot read: {err.strerror}", source=name) from None


def read_poses(source, fmt: str | None = None, options: PoseOptions = PoseOptions()):
    """Read a pose file (a path, ``"-"`` or a binary file object) into :class:`Poses`.

    ``fmt`` is a name of :data:`FORMATS`; None tells it from the name and content.
    """
    data, name = _read_source(source)
    if fmt is None:
        fmt = detect_format(name, data[:4096])
        if fmt is None:
            raise DataError("cannot tell the pose format from the name or content; give it "
                            f"(one of {', '.join(FORMATS)})", source=name)
    if fmt not in FORMATS:
        raise DataError(f"unknown pose format {fmt!r} (known: {', '.join(FORMATS)})")
    return FORMATS[fmt].read(data, name, options)


def write_poses(poses, output, fmt: str, options: PoseOptions = PoseOptions()) -> bytes:
    """Write poses in ``fmt`` to ``output`` (a path, written atomically; ``"-"``; a
    binary file object; None: only return the bytes).  Returns the bytes written."""
    from rotcli.io.atomic import open_output

    if fmt not in FORMATS:
        raise DataError(f"unknown pose format {fmt!r} (known: {', '.join(FORMATS)})")
    if options.output_name is None and isinstance(output, (str, os.PathLike)) and output != "-":
        from rotcli.record import replace

        options = replace(options, output_name=os.fspath(output))
    data = FORMATS[fmt].write(poses, options)
    if output is not None:
        with open_output(output) as fh:
            fh.write(data)
    return data
