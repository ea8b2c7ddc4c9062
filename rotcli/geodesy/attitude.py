"""Camera attitudes: yaw/pitch/roll (Pix4D) and DJI gimbal angles ↔ ΩΦΚ in a map CRS.

All angles are in **radians**, in and out (the CLI converts units).

Formula (Pix4D)
---------------
Pix4D, "How are yaw, pitch, roll related to omega, phi, kappa" / "Yaw, Pitch,
Roll and Omega, Phi, Kappa angles" (support article 202558969, with the PATB
companion note of article 205678146, after Bäumker & Heimes, *New
calibration and computing method for direct georeferencing of image and
scanner data using the position and angular data of an hybrid inertial
navigation system*, OEEPE workshop, 2001)::

    C = C_En · C_nb · C_bB          ΩΦΚ = angles of C in R = R_Ω·R_Φ·R_Κ

- **B, camera (image) frame**: x to the right of the image, y to the top of
  the image, z backwards out of the lens (the camera looks along −z).  These
  are the image axes of rotcli's ΩΦΚ (and Pix4D's).
- **b, body frame**: x forward (the top of the image for Pix4D's standard
  mount), y right, z down.  ``C_bB = [[0, 1, 0], [1, 0, 0], [0, 0, −1]]``
  (swap x and y, flip z) maps B coordinates to b coordinates.
- **n, navigation frame** at the camera: x = true north, y = east, z = down.
  ``C_nb = R_z(yaw)·R_y(pitch)·R_x(roll)`` (elementary rotations with the
  same sign convention as R_Ω, R_Φ, R_Κ) maps b to n: yaw about down, positive
  turning north to east; pitch = 0 is nadir, +90° looks forward; roll about the
  forward axis.
- **E, world (map) frame**: x = grid east, y = grid north, z = up of the
  projected CRS.  ``C_En = R_z(γ)·[[0, 1, 0], [1, 0, 0], [0, 0, −1]]`` maps n to
  E: swap north/east, flip down to up, then turn by the meridian convergence
  γ about the vertical.  γ is pyproj's ``meridian_convergence`` (the grid
  bearing of true north is −γ, i.e. γ is the bearing of grid north measured
  clockwise from true north; in UTM, γ ≈ Δλ·sin φ, positive east of the
  central meridian in the northern hemisphere).  Bäumker & Heimes carry the
  same term as a small-angle matrix with ``ev = (λ − λ0)·sin φ``; rotcli uses
  the exact rotation with PROJ's γ.

C maps camera-frame coordinates to world coordinates (``X_world = C·x_cam``),
exactly like rotcli's ``R = R_Ω·R_Φ·R_Κ`` (SPEC §1: ``X = R·x``), so ΩΦΚ are
``matrix_to_opk(C)`` and ``C = opk_to_matrix(ΩΦΚ)``.

Checks that hold (and are tested): yaw ψ, pitch = roll = 0 gives
ΩΦΚ = (0, 0, γ − ψ); on the central meridian (γ = 0) Κ = −ψ.

Limits
------
- The world CRS must be projected and should be **conformal** (UTM, Gauss-
  Krüger, Lambert conformal conic, stereographic...): only then is the grid
  frame a pure rotation of the local east-north-up frame.  A non-conformal
  CRS (e.g. LAEA, EPSG:3035) draws a :class:`~rotcli.errors.RotcliWarning`.
- γ is taken at each camera's position; a camera looking far off-nadir sees
  ground where γ differs slightly (≈ Δλ·sin φ per unit of longitude).
- Scale (grid scale factor, ellipsoid vs. height) does not change a rotation
  and is ignored; the up axis is the ellipsoid normal at the camera (vertical
  deflection ignored).
- Yaw is relative to **true** (geodetic) north, not magnetic north.

Ranges and gimbal lock
----------------------
- Output ΩΦΚ: Ω, Κ in (−π, π], Φ in [−π/2, π/2] (:mod:`rotcli.math.opk`).
- ypr and DJI gimbal angles, and everything about them that needs no CRS
  (C_nb, the gimbal's camera axes, ranges, locks) are
  :mod:`rotcli.math.euler`'s (both are ``ZYX`` Euler angles; this module adds
  only the frames of the map grid and the meridian convergence).
- Output yaw, pitch, roll: yaw, roll in (−π, π], pitch in [−π/2, π/2]; a
  camera looking above the horizon (pitch > 90°) comes out as
  (yaw + 180°, 180° − pitch, roll + 180°), the same rotation.  Lock at
  |pitch| = 90° (camera at the horizon): roll = 0, yaw holds the rest.
- DJI gimbal: ``C_nb = R_Z(ψ)·R_Y(θ)·R_X(φ)·R_Y(90°)`` (roll about the optical
  axis); with roll = 0, ``gimbal pitch = ypr pitch − 90°``.  Output gimbal
  angles: yaw, roll in (−π, π], pitch in [−π/2, π/2]; lock at pitch ±90°
  (nadir): roll = 0 and yaw holds ψ + φ.

Glossary
--------
ypr
    Array (N, 3) of (yaw, pitch, roll), radians, Pix4D's definition.
gimbal
    Array (N, 3) of DJI (GimbalYawDegree, GimbalPitchDegree,
    GimbalRollDegree) in radians and this (yaw, pitch, roll) order.
opk
    Array (N, 3) of (Ω, Φ, Κ), radians.
convergence
    Array (N,) of γ, radians (see above); NaN where it cannot be computed.
locked
    Boolean array (N,): gimbal lock of the output angles.
invalid
    Boolean array (N,): the camera position could not be used (NaN output).
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import pyproj
from pyproj.exceptions import CRSError, ProjError

from rotcli.errors import DataError, RotcliWarning
from rotcli.geodesy.crs import _one_line, parse_crs, projected_crs, reproject
from rotcli.math.euler import (canonical_ypr, gimbal_to_ypr, matrix_to_ypr, ypr_matrix,
                               ypr_to_gimbal)
from rotcli.math.opk import matrix_to_opk, opk_to_matrix, sin_cos

__all__ = [  # ypr/gimbal functions re-exported from rotcli.math.euler, where they live
    "C_BB", "SWAP_NED_ENU", "ypr_matrix", "matrix_to_ypr", "gimbal_to_ypr", "ypr_to_gimbal",
    "canonical_ypr", "world_from_navigation", "positions_to_crs",
    "meridian_convergence", "ypr_to_opk", "opk_to_ypr", "camera_opk_from_ypr",
    "camera_ypr_from_opk", "camera_opk_from_gimbal", "camera_gimbal_from_opk",
]

#: Camera frame B (x right, y image top, z back) → body frame b (x fwd, y right, z down).
C_BB = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
C_BB.flags.writeable = False

#: (north, east, down) → (east, north, up); the same matrix as C_BB (and its own inverse).
SWAP_NED_ENU = C_BB

#: Largest angular distortion (degrees, as pyproj reports it) accepted silently as
#: "conformal"; PROJ's numerical derivatives leave ~1e-6° even for UTM.
_CONFORMAL_TOL_DEG = 1e-3


def _angles(arr, name: str) -> np.ndarray:
    a = np.asarray(arr, dtype=np.float64)
    if a.ndim == 1 and a.shape[0] == 3:
        a = a[np.newaxis, :]
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name}: expected an array of shape (N, 3), got shape {a.shape}")
    return a


def _rz(angle) -> np.ndarray:
    s, c = sin_cos(angle)
    out = np.zeros(np.shape(angle) + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def world_from_navigation(convergence) -> np.ndarray:
    """``C_En = R_z(γ)·SWAP_NED_ENU``: navigation (N, E, D) → map grid (E, N, U), (N, 3, 3).

    Examples
    --------
    >>> import numpy as np
    >>> # γ = +2°: true north points 2° west of grid north (east of the central meridian).
    >>> north = world_from_navigation(np.radians([2.0]))[0] @ [1.0, 0.0, 0.0]
    >>> round(float(np.degrees(np.arctan2(north[0], north[1]))), 12)
    -2.0
    """
    g = np.asarray(convergence, dtype=np.float64).reshape(-1)
    return _rz(g) @ SWAP_NED_ENU


def ypr_to_opk(ypr, convergence) -> tuple[np.ndarray, np.ndarray]:
    """Pix4D yaw/pitch/roll → ΩΦΚ: ``matrix_to_opk(C_En(γ)·C_nb·C_bB)``.

    Parameters
    ----------
    ypr : array_like (N, 3)
        Radians.
    convergence : array_like (N,) or scalar
        Meridian convergence γ at each camera, radians
        (:func:`meridian_convergence`).

    Returns
    -------
    opk : ndarray (N, 3)
        Radians; NaN where an input is NaN.
    locked : ndarray (N,), bool
        |Φ| = 90° (ΩΦΚ gimbal lock; Ω set to 0).

    Examples
    --------
    >>> import numpy as np
    >>> opk, locked = ypr_to_opk(np.radians([[30.0, 0.0, 0.0]]), 0.0)
    >>> np.round(np.degrees(opk), 9) + 0.0
    array([[  0.,   0., -30.]])
    """
    a = _angles(ypr, "ypr")
    g = np.broadcast_to(np.asarray(convergence, dtype=np.float64), a.shape[:1])
    c = world_from_navigation(g) @ ypr_matrix(a) @ C_BB
    opk, locked = matrix_to_opk(c, warn=False, return_locked=True)
    bad = ~(np.all(np.isfinite(a), axis=1) & np.isfinite(g))
    opk[bad] = np.nan
    return opk, locked & ~bad


def opk_to_ypr(opk, convergence) -> tuple[np.ndarray, np.ndarray]:
    """ΩΦΚ → Pix4D yaw/pitch/roll: ``C_nb = C_Enᵀ·R(Ω, Φ, Κ)·C_bBᵀ``.

    Returns ``(ypr, locked)``, ``locked`` meaning |pitch| = 90° (module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> ypr, locked = opk_to_ypr(np.radians([[0.0, 0.0, -30.0]]), 0.0)
    >>> np.round(np.degrees(ypr), 9) + 0.0
    array([[30.,  0.,  0.]])
    """
    a = _angles(opk, "opk")
    g = np.broadcast_to(np.asarray(convergence, dtype=np.float64), a.shape[:1])
    c_en = world_from_navigation(g)
    # C_bB and C_En are rotations: their inverses are their transposes.
    c_nb = np.swapaxes(c_en, -1, -2) @ opk_to_matrix(a) @ C_BB.T
    ypr, locked = matrix_to_ypr(c_nb)
    bad = ~(np.all(np.isfinite(a), axis=1) & np.isfinite(g))
    ypr[bad] = np.nan
    return ypr, locked & ~bad


@functools.lru_cache(maxsize=16)
def _proj(crs: pyproj.CRS) -> pyproj.Proj:
    with warnings.catch_warnings():
        # Proj() exports the CRS to a PROJ string; only the projection is
        # needed for the factors, so the "lose information" warning is noise.
        warnings.simplefilter("ignore", UserWarning)
        return pyproj.Proj(crs)


def positions_to_crs(x, y, position_crs, crs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera positions from ``position_crs`` into ``crs`` (x = easting/longitude).

    Returns ``(x, y, invalid)``, each (N,).

    Examples
    --------
    >>> x, y, bad = positions_to_crs([15.0], [45.0], "EPSG:4326", "EPSG:32633")
    >>> round(float(x[0]), 6), bool(bad[0])
    (500000.0, False)
    """
    pts = np.column_stack(np.broadcast_arrays(np.asarray(x, dtype=np.float64).reshape(-1),
                                              np.asarray(y, dtype=np.float64).reshape(-1)))
    # positions only give the meridian convergence: any available operation will do
    out, invalid = reproject(pts, parse_crs(position_crs, option="--position-crs"),
                             parse_crs(crs, option="--crs"), allow_ballpark=True)
    return out[:, 0], out[:, 1], invalid


def meridian_convergence(crs, x, y, *, position_crs=None, warn: bool = True) -> np.ndarray:
    """Meridian convergence γ (radians, (N,)) of projected ``crs`` at camera positions.

    γ is the grid bearing of grid north measured clockwise from true north
    (pyproj's ``Proj.get_factors(...).meridian_convergence``; the grid bearing
    of true north is −γ).  Positive east of the central meridian of a UTM
    zone in the northern hemisphere.

    Parameters
    ----------
    crs : str or pyproj.CRS
        The projected world CRS (compound allowed: its horizontal part is used).
    x, y : array_like (N,)
        Positions in ``crs``, or in ``position_crs`` if given (e.g. lon, lat
        with ``position_crs="EPSG:4326"``).
    position_crs : str or pyproj.CRS, optional
    warn : bool
        Warn (:class:`~rotcli.errors.RotcliWarning`) if ``crs`` is not
        conformal at some camera.

    Returns
    -------
    ndarray (N,)
        Radians; NaN where the position is invalid.

    Examples
    --------
    >>> import numpy as np
    >>> g = meridian_convergence("EPSG:32633", [18.0, 15.0], [45.0, 45.0], position_crs="EPSG:4326")
    >>> np.round(np.degrees(g), 4) + 0.0
    array([2.1223, 0.    ])
    """
    world = projected_crs(crs)
    geodetic = world.geodetic_crs
    xs = np.asarray(x, dtype=np.float64).reshape(-1)
    ys = np.asarray(y, dtype=np.float64).reshape(-1)
    src = world if position_crs is None else parse_crs(position_crs, option="--position-crs")
    # get_factors wants lon/lat on the projection's own geodetic CRS.
    lonlat, invalid = reproject(np.column_stack(np.broadcast_arrays(xs, ys)), src, geodetic,
                                allow_ballpark=True)   # a metre moves γ by << 1e-6°
    lon = np.where(invalid, 0.0, lonlat[:, 0])
    lat = np.where(invalid, 0.0, lonlat[:, 1])
    try:
        factors = _proj(world).get_factors(lon, lat, errcheck=False)
    except (CRSError, ProjError) as err:
        raise DataError(f"cannot compute the meridian convergence: {_one_line(err)}", source="--crs") from None
    gamma = np.radians(np.asarray(factors.meridian_convergence, dtype=np.float64).reshape(-1))
    distortion = np.asarray(factors.angular_distortion, dtype=np.float64).reshape(-1)
    invalid = invalid | ~np.isfinite(gamma)
    gamma[invalid] = np.nan
    if warn:
        worst = np.max(np.where(invalid | ~np.isfinite(distortion), 0.0, distortion), initial=0.0)
        if worst > _CONFORMAL_TOL_DEG:
            warnings.warn(
                f"{world.name!r} is not conformal (angular distortion up to "
                f"{worst:.3g} deg at the cameras): omega/phi/kappa in it are "
                "only approximate",
                RotcliWarning,
                stacklevel=2,
            )
    return gamma


def camera_opk_from_ypr(ypr, x, y, crs, *, position_crs=None,
                        warn: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ΩΦΚ in projected ``crs`` of cameras with Pix4D ypr at positions (x, y).

    Returns ``(opk, locked, invalid)``; ``invalid`` rows (unusable position)
    are NaN.  See :func:`meridian_convergence` for ``x``, ``y``,
    ``position_crs`` and ``warn``.

    Examples
    --------
    >>> import numpy as np
    >>> opk, locked, bad = camera_opk_from_ypr(np.radians([[30.0, 0.0, 0.0]]), [18.0], [45.0],
    ...                                        "EPSG:32633", position_crs="EPSG:4326")
    >>> np.round(np.degrees(opk), 4) + 0.0   # Κ = γ − ψ = 2.1223° − 30°
    array([[  0.    ,   0.    , -27.8777]])
    """
    gamma = meridian_convergence(crs, x, y, position_crs=position_crs, warn=warn)
    opk, locked = ypr_to_opk(ypr, gamma)
    return opk, locked, ~np.isfinite(gamma)


def camera_ypr_from_opk(opk, x, y, crs, *, position_crs=None,
                        warn: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pix4D ypr of cameras with ΩΦΚ in projected ``crs``; ``(ypr, locked, invalid)``.

    Examples
    --------
    >>> import numpy as np
    >>> ypr, locked, bad = camera_ypr_from_opk(np.radians([[0.0, 0.0, -27.8777]]), [18.0], [45.0],
    ...                                        "EPSG:32633", position_crs="EPSG:4326")
    >>> np.round(np.degrees(ypr), 3) + 0.0
    array([[30.,  0.,  0.]])
    """
    gamma = meridian_convergence(crs, x, y, position_crs=position_crs, warn=warn)
    ypr, locked = opk_to_ypr(opk, gamma)
    return ypr, locked, ~np.isfinite(gamma)


def camera_opk_from_gimbal(gimbal, x, y, crs, *, position_crs=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ΩΦΚ from DJI gimbal angles: :func:`gimbal_to_ypr` then :func:`camera_opk_from_ypr`.

    Examples
    --------
    >>> import numpy as np
    >>> opk, locked, bad = camera_opk_from_gimbal(np.radians([[30.0, -90.0, 0.0]]), [500000.0],
    ...                                           [4982950.4], "EPSG:32633")
    >>> np.round(np.degrees(opk), 9) + 0.0
    array([[  0.,   0., -30.]])
    """
    return camera_opk_from_ypr(gimbal_to_ypr(gimbal)[0], x, y, crs, position_crs=position_crs)


def camera_gimbal_from_opk(opk, x, y, crs, *, position_crs=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """DJI gimbal angles from ΩΦΚ: :func:`camera_ypr_from_opk` then :func:`ypr_to_gimbal`.

    ``locked`` is the gimbal lock (gimbal pitch ±90°: nadir or zenith, roll set to 0).

    Examples
    --------
    >>> import numpy as np
    >>> g, locked, bad = camera_gimbal_from_opk(np.radians([[0.0, 0.0, -30.0]]), [500000.0],
    ...                                         [4982950.4], "EPSG:32633")
    >>> np.round(np.degrees(g), 9) + 0.0
    array([[ 30., -90.,   0.]])
    """
    ypr, _, invalid = camera_ypr_from_opk(opk, x, y, crs, position_crs=position_crs)
    gimbal, locked = ypr_to_gimbal(ypr)
    gimbal[invalid] = np.nan
    return gimbal, locked & ~invalid, invalid
