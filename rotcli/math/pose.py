"""Camera poses: one model for every pose file (SPEC §7), pure numpy.

The pose model
--------------
Per camera: a ``name``, the camera→world rotation ``R`` in **photogrammetric
camera axes** (x right, y up, z back: the camera looks along −z; this ``R`` is
rotcli's R_ΩΦΚ, ``X = R·x``) and the camera centre ``C`` in world
coordinates, so that a world point ``X`` has camera coordinates
``x = Rᵀ·(X − C)``.  What a format carries besides (image ids, camera or
sensor ids, focal lengths, whole records to pass through) rides along in
``fields`` (one array per name, one value per camera) and ``meta`` (per file).

Every reader converts to this model and every writer from it, so n formats
need n readers and n writers.  The two ways a format may differ are written
here once:

- **direction**: camera→world (``X = R·x + C``) or world→camera
  (``x = R_w2c·X + t`` with ``R_w2c = Rᵀ`` and ``t = −R_w2c·C``, so
  ``C = −R_w2cᵀ·t``);
- **camera axes**: ``photo`` (x right, y up, z back; rotcli, ΩΦΚ, OpenGL,
  nerfstudio, Bundler) or ``cv`` (x right, y down, z forward; COLMAP,
  OpenSfM, OpenCV, NVM, Metashape's camera frame).  They differ by
  ``D = diag(1, −1, −1)`` (``x_cv = D·x_photo``, ``D = D⁻¹ = Dᵀ``), so a
  camera→world rotation in cv axes is ``R·D``.

Hence ``R_COLMAP = D·R_ΩΦΚᵀ``.  The table of formats (stored values,
direction, camera axes, layout, source) is in :mod:`rotcli.io.poses`.

Glossary
--------
R
    (N, 3, 3) camera→world rotations, photogrammetric camera axes.
C
    (N, 3) camera centres in world coordinates.
similarity
    ``X′ = T + s·R_s·X`` (:class:`rotcli.math.rotation.Similarity`); applied
    to poses it gives ``R′ = R_s·R`` and ``C′ = T + s·R_s·C``.
"""

from __future__ import annotations

import numpy as np

from rotcli.record import field, record

__all__ = ["CAMERA_AXES", "AXES_FLIP", "Poses", "axes_to_photo", "photo_to_axes"]

#: Camera axes a pose file may use: name → description.
CAMERA_AXES = {
    "photo": "x right, y up, z back (the camera looks along -z): photogrammetry, OpenGL",
    "cv": "x right, y down, z forward (the camera looks along +z): computer vision, OpenCV",
}

#: ``D = diag(1, −1, −1)``: ``x_cv = D·x_photo`` (and back: D is its own inverse).
AXES_FLIP = np.diag([1.0, -1.0, -1.0])


def _check_axes(axes: str) -> None:
    if axes not in CAMERA_AXES:
        raise ValueError(f"camera axes must be one of {', '.join(CAMERA_AXES)}, got {axes!r}")


def axes_to_photo(c2w, axes: str) -> np.ndarray:
    """Camera→world rotations in ``axes`` → in photogrammetric axes (``R·D`` for cv).

    Only the sign of the 2nd and 3rd columns changes: exact, no rounding.

    Examples
    --------
    >>> axes_to_photo(np.eye(3), "cv") + 0.0
    array([[ 1.,  0.,  0.],
           [ 0., -1.,  0.],
           [ 0.,  0., -1.]])
    """
    _check_axes(axes)
    m = np.array(c2w, dtype=np.float64)
    if axes == "cv":
        m[..., :, 1:] *= -1.0
    return m


def photo_to_axes(c2w, axes: str) -> np.ndarray:
    """Camera→world rotations in photogrammetric axes → in ``axes`` (the inverse step).

    Examples
    --------
    >>> r = np.arange(9.0).reshape(3, 3)
    >>> bool(np.array_equal(photo_to_axes(axes_to_photo(r, "cv"), "cv"), r))
    True
    """
    return axes_to_photo(c2w, axes)   # D is its own inverse


def _names(names, n: int) -> np.ndarray:
    out = np.empty(n, dtype=object)
    if names is None:
        out[:] = [str(i + 1) for i in range(n)]
    else:
        out[:] = list(names)
    return out


@record
class Poses:
    """N camera poses: ``names``, camera→world ``rotation`` (photo axes), ``center``.

    Build with :meth:`from_camera_to_world` or :meth:`from_world_to_camera`
    (which take either camera-axes convention); read back with
    :meth:`camera_to_world` and :meth:`world_to_camera`.

    Examples
    --------
    A nadir camera 100 m above the origin, written the COLMAP way
    (world→camera, cv axes) and read back:

    >>> nadir = Poses.from_camera_to_world(np.eye(3)[None], [[0.0, 0.0, 100.0]], names=["a"])
    >>> R, t = nadir.world_to_camera("cv")
    >>> R[0] + 0.0, t[0] + 0.0
    (array([[ 1.,  0.,  0.],
           [ 0., -1.,  0.],
           [ 0.,  0., -1.]]), array([  0.,   0., 100.]))
    >>> back = Poses.from_world_to_camera(R, t, axes="cv", names=["a"])
    >>> back.center.tolist(), bool(np.array_equal(back.rotation, nadir.rotation))
    ([[0.0, 0.0, 100.0]], True)
    """

    names: np.ndarray                      # (N,) object: str
    rotation: np.ndarray                   # (N, 3, 3) camera→world, photo axes
    center: np.ndarray                     # (N, 3) world
    fields: dict = field(default_factory=dict)   # name → (N,) array (ids, focal, records…)
    meta: dict = field(default_factory=dict)     # per file: format, world, pass-through data

    def __post_init__(self) -> None:
        self.rotation = np.asarray(self.rotation, dtype=np.float64).reshape(-1, 3, 3)
        n = len(self.rotation)
        self.center = np.asarray(self.center, dtype=np.float64).reshape(n, 3)
        self.names = _names(self.names, n)
        for key, value in self.fields.items():
            if len(value) != n:
                raise ValueError(f"field {key!r}: {len(value)} values for {n} poses")

    # ------------------------------------------------------------ building
    @classmethod
    def from_camera_to_world(cls, rotation, center, *, axes: str = "photo", names=None,
                             fields=None, meta=None) -> "Poses":
        """From camera→world rotations in ``axes`` and camera centres."""
        r = axes_to_photo(np.reshape(np.asarray(rotation, dtype=np.float64), (-1, 3, 3)), axes)
        return cls(names, r, center, dict(fields or {}), dict(meta or {}))

    @classmethod
    def from_world_to_camera(cls, rotation, translation, *, axes: str = "cv", names=None,
                             fields=None, meta=None) -> "Poses":
        """From world→camera ``x = R_w2c·X + t`` in ``axes``: ``C = −R_w2cᵀ·t``."""
        r = np.reshape(np.asarray(rotation, dtype=np.float64), (-1, 3, 3))
        t = np.reshape(np.asarray(translation, dtype=np.float64), (-1, 3))
        c2w = np.swapaxes(r, -1, -2)
        center = -np.einsum("nij,nj->ni", c2w, t) + 0.0   # no negative zeros
        return cls.from_camera_to_world(c2w, center, axes=axes, names=names, fields=fields,
                                        meta=meta)

    # ------------------------------------------------------------- reading
    def __len__(self) -> int:
        return len(self.rotation)

    def camera_to_world(self, axes: str = "photo") -> tuple[np.ndarray, np.ndarray]:
        """``(R_c2w, C)`` with the rotation in ``axes``."""
        return photo_to_axes(self.rotation, axes), self.center.copy()

    def world_to_camera(self, axes: str = "cv") -> tuple[np.ndarray, np.ndarray]:
        """``(R_w2c, t)`` with ``x = R_w2c·X + t`` in ``axes`` (``t = −R_w2c·C``)."""
        w2c = np.swapaxes(photo_to_axes(self.rotation, axes), -1, -2).copy()
        t = -np.einsum("nij,nj->ni", w2c, self.center)
        return w2c, t + 0.0

    def camera_coordinates(self, points, axes: str = "photo") -> np.ndarray:
        """World points (N, 3) (one per camera, or one (3,) for all) in camera axes.

        Examples
        --------
        >>> p = Poses.from_camera_to_world(np.eye(3)[None], [[0.0, 0.0, 100.0]])
        >>> p.camera_coordinates([0.0, 0.0, 0.0]).tolist()    # straight below: -z
        [[0.0, 0.0, -100.0]]
        """
        x = np.einsum("nji,nj->ni", self.rotation,
                      np.broadcast_to(np.asarray(points, dtype=np.float64), self.center.shape)
                      - self.center)
        return x if axes == "photo" else x @ AXES_FLIP

    # ---------------------------------------------------------- operations
    def take(self, index) -> "Poses":
        """The poses at ``index`` (a boolean mask or integer indices)."""
        fields = {k: v[index] for k, v in self.fields.items()}
        return Poses(self.names[index], self.rotation[index], self.center[index], fields,
                     dict(self.meta))

    def replace(self, *, rotation=None, center=None, names=None, meta=None) -> "Poses":
        """A copy with some of the arrays replaced (fields are shared)."""
        return Poses(self.names if names is None else names,
                     self.rotation if rotation is None else rotation,
                     self.center if center is None else center,
                     dict(self.fields), dict(self.meta if meta is None else meta))

    def transformed(self, similarity, *, inverse: bool = False) -> "Poses":
        """Apply ``X′ = T + s·R_s·X`` to the poses: ``R′ = R_s·R``, ``C′ = T + s·R_s·C``.

        ``inverse`` applies ``X′ = R_sᵀ·(X − T)/s``: ``R′ = R_sᵀ·R``.

        Examples
        --------
        >>> from rotcli.math.rotation import Rotation, Similarity
        >>> sim = Similarity(Rotation.from_opk([0, 0, 90]), translation=(10.0, 0, 0), scale=2.0)
        >>> p = Poses.from_camera_to_world(np.eye(3)[None], [[1.0, 0.0, 0.0]])
        >>> q = p.transformed(sim)
        >>> q.center.round(12).tolist(), q.rotation[0].round(12).tolist()
        ([[10.0, 2.0, 0.0]], [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        >>> bool(np.allclose(q.transformed(sim, inverse=True).center, p.center))
        True
        """
        rs = similarity.rotation.as_matrix()
        if inverse:
            rotation = np.swapaxes(rs, -1, -2) @ self.rotation
        else:
            rotation = rs @ self.rotation
        center = similarity.apply(self.center, inverse=inverse)
        return self.replace(rotation=rotation, center=center)
