"""`Rotation` (one or many rotations) and `Similarity` (rotation, translation, scale).

Conventions
-----------
Everything here follows :mod:`rotcli.math.opk` (R = R_Ω·R_Φ·R_Κ),
:mod:`rotcli.math.quaternion` (q0 scalar, Hamilton, R = M(q)) and
:mod:`rotcli.math.axis_angle`; this module only stores and dispatches.

- The one internal state is the rotation matrix, shape (N, 3, 3): it is what
  every form converts to first, and it is authoritative in parameter files.
- Forward transform ``X = R·x``, inverse ``x = Rᵀ·X`` (R⁻¹ = Rᵀ, seed §3.2).
- With translation T and scale s: forward ``X = T + s·R·x``, inverse
  ``x = Rᵀ·(X − T)/s``.
- Composition: ``(a * b).apply(x) == a.apply(b.apply(x))`` (matrix product
  ``R_a·R_b``; quaternion product ``q_a·q_b``).

Glossary
--------
single
    The rotation was built from one value (shape (3,), (4,), (3, 3)); readers
    then return one value instead of a stack of one.
points
    Arrays (N, 3) (or (3,) for one point), or (N, 2) for plane rotations.
"""

from __future__ import annotations

import numpy as np

from rotcli.errors import DataError
from rotcli.math import axis_angle as _aa
from rotcli.math import forms as _forms
from rotcli.math import opk as _opk
from rotcli.math import quaternion as _q
from rotcli.math.similarity import Similarity
from rotcli.math.steps import matrix_product
from rotcli.math.units import AngleUnit, from_radians, to_radians, wrap_half_open

__all__ = ["Rotation", "Similarity"]


class Rotation:
    """One or many 3-D rotations.

    Build with the ``from_*`` factories, read with the ``as_*`` methods.

    Examples
    --------
    >>> r = Rotation.from_opk([10.0, 20.0, 30.0])
    >>> q = r.as_quat()
    >>> Rotation.from_quat(q).as_opk().round(12)
    array([10., 20., 30.])
    >>> Rotation.from_opk([[0, 0, 90], [90, 0, 0]]).apply([1.0, 0.0, 0.0]).round(12) + 0.0
    array([[0., 1., 0.],
           [1., 0., 0.]])
    """

    __slots__ = ("_matrix", "_single", "_planar")

    def __init__(self, matrix: np.ndarray, *, single: bool, planar: bool = False) -> None:
        # Trusted constructor: use the from_* factories from outside.
        self._matrix = matrix
        self._single = single
        self._planar = planar

    # ----------------------------------------------------------- factories
    @classmethod
    def _wrap(cls, matrix: np.ndarray, single: bool, planar: bool = False) -> "Rotation":
        return cls(np.reshape(matrix, (-1, 3, 3)), single=single, planar=planar)

    @classmethod
    def identity(cls, n: int | None = None) -> "Rotation":
        """The identity (one, or a stack of ``n``)."""
        if n is None:
            return cls._wrap(np.eye(3), True)
        return cls._wrap(np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), False)

    @classmethod
    def from_form(cls, form, values, *, source: str | None = None, **options) -> "Rotation":
        """From rows of any registered form (:mod:`rotcli.math.forms`): ``values`` is
        (width,) or (N, width); ``options`` are :class:`~rotcli.math.forms.FormOptions`
        fields (``units``, ``scalar_last``, ``normalize``, ``orthonormalize``).

        Examples
        --------
        >>> Rotation.from_form("quat", [0.0, 0.0, 0.0, 1.0]).as_form("opk").round(12) + 0.0
        array([  0.,   0., 180.])
        """
        form = _forms.get_form(form)
        arr = _shaped(values, (form.width,), form.name)
        matrices = _forms.to_matrices(form, arr, _forms.FormOptions(**options), source=source)
        return cls._wrap(matrices, arr.ndim == 1, planar=form.planar)

    def as_form(self, form, *, warn: bool = True, return_locked: bool = False, **options):
        """Rows of any registered form: (width,) or (N, width); ``options`` as in
        :meth:`from_form` (``units`` is the unit written).  Warns
        (:class:`~rotcli.errors.GimbalLockWarning`) for rows written at a gimbal lock."""
        values, locked = _forms.from_matrices(form, self._matrix, _forms.FormOptions(**options),
                                              warn=warn)
        if return_locked:
            return self._out(values), self._out(locked)
        return self._out(values)

    @classmethod
    def from_opk(cls, opk, units: AngleUnit | str = AngleUnit.DEG, *,
                 source: str | None = None) -> "Rotation":
        """From (Ω, Φ, Κ), shape (3,) or (N, 3), in ``units``."""
        return cls.from_form("opk", opk, units=units, source=source)

    @classmethod
    def from_angle(cls, alpha, units: AngleUnit | str = AngleUnit.DEG) -> "Rotation":
        """Plane rotation R(α) (seed §3.1), stored as the rotation by α about z."""
        alpha = np.asarray(alpha, dtype=np.float64)
        if alpha.ndim > 1:
            raise ValueError(f"angle: expected shape () or (N,), got shape {alpha.shape}")
        return cls.from_form("angle", alpha[..., None], units=units)

    @classmethod
    def from_quat(cls, quat, *, scalar_last: bool = False, normalize: bool = False,
                  source: str | None = None) -> "Rotation":
        """From quaternions (4,) or (N, 4); q0 first unless ``scalar_last``.

        The unit check of :func:`rotcli.math.quaternion.check_unit_quat` applies.
        """
        return cls.from_form("quat", quat, scalar_last=scalar_last, normalize=normalize,
                             source=source)

    @classmethod
    def from_axis_angle(cls, axis, angle, units: AngleUnit | str = AngleUnit.DEG, *,
                        source: str | None = None) -> "Rotation":
        """From axes (3,) or (N, 3) and angles () or (N,) in ``units``."""
        axis = _shaped(axis, (3,), "axis")
        angle = np.asarray(angle, dtype=np.float64)
        single = axis.ndim == 1 and angle.ndim == 0
        axis, angle = np.broadcast_arrays(np.atleast_2d(axis), np.reshape(angle, (-1, 1)))
        rot = cls.from_form("axis-angle", np.column_stack([axis, angle[:, :1]]), units=units,
                            source=source)
        return cls._wrap(rot._matrix, single)

    @classmethod
    def from_matrix(cls, matrix, *, orthonormalize: bool = False,
                    source: str | None = None) -> "Rotation":
        """From matrices (3, 3) or (N, 3, 3), checked (or repaired) as rotations."""
        matrix = _shaped(matrix, (3, 3), "matrix")
        rot = cls.from_form("matrix", matrix.reshape(-1, 9), orthonormalize=orthonormalize,
                            source=source)
        return cls._wrap(rot._matrix, matrix.ndim == 2)

    @classmethod
    def from_euler(cls, seq: str, angles, units: AngleUnit | str = AngleUnit.DEG, *,
                   degrees: bool | None = None) -> "Rotation":
        """From Euler angles (3,) or (N, 3) of the axis sequence ``seq`` (scipy's
        spelling: ``"XYZ"`` intrinsic, ``"xyz"`` extrinsic, or a preset of
        :mod:`rotcli.math.euler`).  Angles in ``units`` (degrees by default, as
        everywhere in rotcli); ``degrees=False`` means radians, as in scipy.

        Examples
        --------
        >>> Rotation.from_euler("ZYX", [90.0, 0.0, 0.0]).as_matrix()[0].tolist()
        [0.0, -1.0, 0.0]
        """
        return cls.from_form(f"euler:{seq}", angles, units=_units(units, degrees))

    def as_euler(self, seq: str, units: AngleUnit | str = AngleUnit.DEG, *,
                 degrees: bool | None = None, warn: bool = True) -> np.ndarray:
        """Euler angles of ``seq``: first and third in (−180°, 180°], middle in
        [−90°, 90°] (Tait–Bryan) or [0°, 180°] (proper); at a gimbal lock the
        third is 0 (as scipy) and a GimbalLockWarning is issued."""
        return self.as_form(f"euler:{seq}", units=_units(units, degrees), warn=warn)

    @classmethod
    def from_rotvec(cls, rotvec, units: AngleUnit | str = AngleUnit.RAD, *,
                    degrees: bool | None = None) -> "Rotation":
        """From rotation vectors (axis × angle), (3,) or (N, 3), in radians by default.

        Examples
        --------
        >>> Rotation.from_rotvec([0.0, 0.0, np.pi / 2]).as_opk().round(12).tolist()
        [0.0, 0.0, 90.0]
        """
        return cls.from_form("rotvec", rotvec, units=_units(units, degrees))

    def as_rotvec(self, units: AngleUnit | str = AngleUnit.RAD, *,
                  degrees: bool | None = None) -> np.ndarray:
        """Rotation vectors, the shortest (length ≤ π), accurate for tiny rotations."""
        return self.as_form("rotvec", units=_units(units, degrees))

    @classmethod
    def concatenate(cls, rotations) -> "Rotation":
        """One stack of all the rotations of ``rotations`` (single ones or stacks), in order.

        Examples
        --------
        >>> r = Rotation.concatenate([Rotation.identity(), Rotation.from_opk([[0, 0, 90]] * 2)])
        >>> len(r), r[2].single
        (3, True)
        """
        rotations = list(rotations)
        if not rotations:
            raise ValueError("concatenate needs at least one rotation")
        return cls(np.concatenate([r._matrix for r in rotations]), single=False,
                   planar=all(r._planar for r in rotations))

    def __getitem__(self, index) -> "Rotation":
        if self._single:
            raise TypeError("a single rotation is not subscriptable")
        m = self._matrix[index]
        return Rotation(np.reshape(m, (-1, 3, 3)), single=m.ndim == 2, planar=self._planar)

    # ------------------------------------------------------------- readers
    def __len__(self) -> int:
        if self._single:
            raise TypeError("a single rotation has no len()")
        return self._matrix.shape[0]

    @property
    def single(self) -> bool:
        """True when built from one value."""
        return self._single

    @property
    def is_about_z(self) -> np.ndarray:
        """True where the rotation leaves the z axis fixed (a plane rotation)."""
        m = self._matrix
        off = np.abs(np.stack([m[:, 0, 2], m[:, 1, 2], m[:, 2, 0], m[:, 2, 1]], -1)).max(-1)
        out = (off <= 1e-15) & (np.abs(m[:, 2, 2] - 1.0) <= 1e-15)
        return bool(out[0]) if self._single else out

    @property
    def planar(self) -> bool:
        """True when built with :meth:`from_angle`."""
        return self._planar

    def _out(self, arr: np.ndarray) -> np.ndarray:
        return arr[0] if self._single else arr

    def as_matrix(self) -> np.ndarray:
        """Rotation matrices (3, 3) or (N, 3, 3)."""
        return self._out(self._matrix.copy())

    def as_plane_matrix(self) -> np.ndarray:
        """The 2×2 R(α) (or (N, 2, 2)); only for rotations about z."""
        if not np.all(self.is_about_z):
            raise DataError("a 2-D rotation needs a rotation about z "
                            "(--angle, or --opk 0 0 KAPPA)")
        return self._out(self._matrix[:, :2, :2].copy())

    def as_quat(self, *, scalar_last: bool = False) -> np.ndarray:
        """Canonical unit quaternions (q0 ≥ 0), scalar first unless ``scalar_last``."""
        q = _q.matrix_to_quat(self._matrix)
        return self._out(_q.to_scalar_last(q) if scalar_last else q)

    def as_opk(self, units: AngleUnit | str = AngleUnit.DEG, *, warn: bool = True,
               return_locked: bool = False):
        """(Ω, Φ, Κ) in ``units``; Ω, Κ in (−180°, 180°], Φ in [−90°, 90°].

        Gimbal lock (|Φ| = 90°) sets Ω = 0 and warns (see :mod:`rotcli.math.opk`).
        """
        opk, locked = _opk.matrix_to_opk(self._matrix, warn=False, return_locked=True)
        if warn and np.any(locked):
            # Re-emit from here so the warning points at the caller.
            _opk.matrix_to_opk(self._matrix[locked], warn=True)
        out = self._out(from_radians(opk, units))
        if return_locked:
            return out, self._out(locked)
        return out

    def as_axis_angle(self, units: AngleUnit | str = AngleUnit.DEG):
        """(axis, angle): unit axes and angles in [0°, 180°] in ``units``."""
        axis, angle = _aa.matrix_to_axis_angle(self._matrix)
        return self._out(axis), self._out(from_radians(angle, units))

    def as_angle(self, units: AngleUnit | str = AngleUnit.DEG) -> np.ndarray:
        """The plane angle α (only for rotations about z), in (−180°, 180°]."""
        plane = self.as_plane_matrix()
        plane = np.reshape(plane, (-1, 2, 2))
        alpha = wrap_half_open(np.arctan2(plane[:, 1, 0] + 0.0, plane[:, 0, 0]))  # −π → +π
        return self._out(from_radians(alpha, units))

    # ---------------------------------------------------------- operations
    def inv(self) -> "Rotation":
        """The inverse rotation Rᵀ."""
        return Rotation(np.swapaxes(self._matrix, -1, -2).copy(), single=self._single,
                        planar=self._planar)

    def __mul__(self, other: "Rotation") -> "Rotation":
        if not isinstance(other, Rotation):
            return NotImplemented
        return Rotation(self._matrix @ other._matrix, single=self._single and other._single,
                        planar=self._planar and other._planar)

    def apply(self, points, *, inverse: bool = False) -> np.ndarray:
        """Rotate points: ``R·x`` (forward) or ``Rᵀ·x`` (``inverse``).

        ``points`` is (3,) or (N, 3); 2-D points (2,) or (N, 2) need a rotation
        about z. One rotation applies to every point; N rotations pair with
        N points.
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim not in (1, 2) or pts.shape[-1] not in (2, 3):
            raise ValueError(f"points: expected shape (3,), (N, 3), (2,) or (N, 2), "
                             f"got shape {pts.shape}")
        dim = pts.shape[-1]
        m = self._matrix if dim == 3 else np.reshape(self.as_plane_matrix(), (-1, 2, 2))
        if inverse:
            m = np.swapaxes(m, -1, -2)
        if m.shape[0] == 1:
            return matrix_product(m[0], pts)
        if pts.ndim == 2 and pts.shape[0] != m.shape[0]:
            raise ValueError(f"points: {m.shape[0]} rotations need {m.shape[0]} points, "
                             f"got {pts.shape[0]}")
        return np.einsum("nij,nj->ni", m, np.broadcast_to(pts, (m.shape[0], dim)))

    def __repr__(self) -> str:
        n = "1" if self._single else str(self._matrix.shape[0])
        return f"Rotation(n={n}, matrix={self.as_matrix().tolist()!r})"


def _units(units, degrees: bool | None) -> AngleUnit | str:
    """scipy's ``degrees=`` flag, when given, decides the unit."""
    if degrees is None:
        return units
    return AngleUnit.DEG if degrees else AngleUnit.RAD


def _shaped(values, tail: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape[arr.ndim - len(tail):] != tail or arr.ndim not in (len(tail), len(tail) + 1):
        want = ", ".join(map(str, tail))
        raise ValueError(f"{name}: expected shape ({want}) or (N, {want}), got shape {arr.shape}")
    return arr
