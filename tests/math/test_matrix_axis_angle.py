"""Matrix checks and repair (SPEC §1), and the axis–angle form (seed §3.5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.spatial.transform import Rotation as SciRot
from transforms3d.axangles import axangle2mat, mat2axangle

from rotcli import DataError, Rotation
from rotcli.math import (
    axis_angle_to_matrix,
    check_rotation_matrix,
    matrix_to_axis_angle,
    nearest_rotation,
    opk_to_matrix,
    orthonormality_error,
)
from rotcli.math.matrix import ORTHONORMAL_TOLERANCE

RNG = np.random.default_rng(77)
ROTS = SciRot.random(30, random_state=77).as_matrix()


def gram_error(m):
    m = np.asarray(m)
    return np.max(np.abs(m.T @ m - np.eye(m.shape[0])))


# ---------------------------------------------------------- matrix checks
def test_orthonormality_error_is_max_abs_RtR_minus_I():
    for m in ROTS[:5]:
        assert orthonormality_error(m) <= 1e-15
        bad = m + RNG.normal(size=(3, 3)) * 1e-4
        assert orthonormality_error(bad) == pytest.approx(gram_error(bad), rel=1e-12)
    stacked = orthonormality_error(np.stack([np.eye(3), 2 * np.eye(3)]))
    np.testing.assert_array_equal(stacked, [0.0, 3.0])


@pytest.mark.parametrize("scale, ok", [(1 + 0.45e-6, True), (1 - 0.45e-6, True),
                                        (1 + 0.55e-6, False), (1 + 1e-5, False)])
def test_orthonormal_tolerance_boundary(scale, ok):
    # Scaling a rotation by s gives RᵀR − I = (s² − 1)·I, about 2(s − 1).
    m = ROTS[0] * scale
    assert ORTHONORMAL_TOLERANCE == 1e-6
    assert (gram_error(m) <= 1e-6) == ok
    if ok:
        np.testing.assert_array_equal(check_rotation_matrix(m), m)
        Rotation.from_matrix(m)
    else:
        with pytest.raises(DataError, match="orthonormalize=True"):
            check_rotation_matrix(m, source="--matrix")
        with pytest.raises(DataError, match=r"^--matrix: matrix is not orthonormal"):
            Rotation.from_matrix(m, source="--matrix")


def test_reflection_is_rejected_and_suggests_orthonormalize():
    reflection = ROTS[1] @ np.diag([1.0, 1.0, -1.0])
    assert gram_error(reflection) <= 1e-15
    with pytest.raises(DataError, match="orthonormalize=True") as err:
        check_rotation_matrix(reflection)
    assert "det" in str(err.value)
    with pytest.raises(DataError):
        Rotation.from_matrix(np.stack([ROTS[0], reflection]))


def test_nonfinite_and_singular_matrices():
    m = ROTS[2].copy()
    m[1, 1] = math.nan
    for orthonormalize in (False, True):
        with pytest.raises(DataError, match="non-finite"):
            check_rotation_matrix(m, orthonormalize=orthonormalize)
    with pytest.raises(DataError, match="singular"):
        check_rotation_matrix(np.zeros((3, 3)), orthonormalize=True)
    with pytest.raises(DataError, match="singular"):
        nearest_rotation(np.outer([1.0, 2, 3], [1.0, 0, 1]))


def test_nearest_rotation_matches_polar_decomposition_and_scipy():
    for m in ROTS[:15]:
        noisy = m + RNG.normal(size=(3, 3)) * 1e-2
        assert np.linalg.det(noisy) > 0
        ours = nearest_rotation(noisy)
        polar = scipy.linalg.polar(noisy)[0]  # the nearest orthogonal matrix
        np.testing.assert_allclose(ours, polar, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ours, SciRot.from_matrix(noisy).as_matrix(), rtol=0, atol=1e-12)
        assert gram_error(ours) <= 4e-15 and np.linalg.det(ours) == pytest.approx(1.0, abs=4e-15)
        repaired = check_rotation_matrix(noisy, orthonormalize=True)
        np.testing.assert_allclose(repaired, polar, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Rotation.from_matrix(noisy, orthonormalize=True).as_matrix(),
                                   polar, rtol=0, atol=1e-12)


def test_nearest_rotation_is_never_a_reflection():
    """For det < 0 the answer is U·diag(1, 1, −1)·Vᵀ (flip the smallest singular value)."""
    for _ in range(30):
        m = RNG.normal(size=(3, 3))
        ours = nearest_rotation(m)
        assert np.linalg.det(ours) == pytest.approx(1.0, abs=1e-12)
        assert gram_error(ours) <= 1e-14
        u, s, vt = np.linalg.svd(m)
        d = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
        np.testing.assert_allclose(ours, u @ d @ vt, rtol=0, atol=1e-12)
        # Nearer than any of a batch of random rotations.
        best = np.linalg.norm(ours - m)
        assert all(np.linalg.norm(r - m) >= best - 1e-12 for r in ROTS)
    stacked = nearest_rotation(RNG.normal(size=(10, 3, 3)))
    assert stacked.shape == (10, 3, 3)
    assert np.allclose(np.linalg.det(stacked), 1.0)


def test_exact_rotation_is_untouched_by_orthonormalize():
    for m in ROTS[:5]:
        np.testing.assert_allclose(nearest_rotation(m), m, rtol=0, atol=1e-15)


# --------------------------------------------------------------- axis–angle
def rodrigues(axis, angle):
    """Independent: R = I + sin θ·K + (1 − cos θ)·K², K = [a]×, a unit."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, 1, 1),
                                  (-2, 0.5, 3), (0, -1, -1)])
@pytest.mark.parametrize("deg", [0.0, 1e-8, 10.0, 90.0, 179.9, 180.0, -45.0, 300.0])
def test_axis_angle_to_matrix_against_oracles(axis, deg):
    theta = math.radians(deg)
    m = axis_angle_to_matrix(axis, theta)
    np.testing.assert_allclose(m, rodrigues(axis, theta), rtol=0, atol=1e-15)
    np.testing.assert_allclose(m, axangle2mat(axis, theta), rtol=0, atol=1e-15)
    unit = np.asarray(axis, float) / np.linalg.norm(axis)
    np.testing.assert_allclose(m, SciRot.from_rotvec(unit * theta).as_matrix(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(Rotation.from_axis_angle(axis, deg).as_matrix(), m, rtol=0, atol=1e-15)
    # Back: θ in [0°, 180°], a unit axis, the same rotation.
    back_axis, back_angle = Rotation.from_matrix(m).as_axis_angle()
    assert 0.0 <= back_angle <= 180.0
    assert abs(np.linalg.norm(back_axis) - 1) <= 1e-15
    np.testing.assert_allclose(Rotation.from_axis_angle(back_axis, back_angle).as_matrix(), m,
                               rtol=0, atol=1e-12)
    want = abs(math.remainder(deg, 360.0))
    assert abs(back_angle - want) <= 1e-12
    if 0 < want < 179.0:
        # Positive angle about a, or −θ about −a: the axis written follows the sign.
        sign = 1.0 if math.remainder(deg, 360.0) > 0 else -1.0
        np.testing.assert_allclose(back_axis, sign * unit, rtol=0, atol=1e-9)


def test_rotation_about_z_is_R_kappa():
    for deg in (-120.0, 15.0, 90.0):
        np.testing.assert_allclose(axis_angle_to_matrix([0, 0, 1], math.radians(deg)),
                                   opk_to_matrix([0, 0, math.radians(deg)]), rtol=0, atol=1e-15)


def test_matrix_to_axis_angle_matches_transforms3d_and_scipy():
    for m in ROTS:
        axis, angle = matrix_to_axis_angle(m)
        t_axis, t_angle = mat2axangle(m)
        if t_angle < 0:
            t_axis, t_angle = -t_axis, -t_angle
        assert abs(angle - t_angle) <= 1e-12
        np.testing.assert_allclose(axis, t_axis, rtol=0, atol=1e-9)
        np.testing.assert_allclose(axis * angle, SciRot.from_matrix(m).as_rotvec(), rtol=0, atol=1e-12)


def test_identity_axis_is_z():
    axis, angle = matrix_to_axis_angle(np.eye(3))
    np.testing.assert_array_equal(axis, [0.0, 0.0, 1.0])
    assert angle == 0.0
    axis, angle = Rotation.from_opk([0.0, 0.0, 0.0]).as_axis_angle()
    np.testing.assert_array_equal(axis, [0.0, 0.0, 1.0])
    assert angle == 0.0


def test_zero_axis():
    np.testing.assert_array_equal(axis_angle_to_matrix([0, 0, 0], 0.0), np.eye(3))
    np.testing.assert_array_equal(Rotation.from_axis_angle([0, 0, 0], 0.0).as_matrix(), np.eye(3))
    with pytest.raises(DataError, match="axis is zero"):
        axis_angle_to_matrix([0, 0, 0], 0.1)
    with pytest.raises(DataError) as err:
        Rotation.from_axis_angle([0, 0, 0], 10.0, source="--axis-angle")
    assert str(err.value).startswith("--axis-angle: ")
    with pytest.raises(DataError):
        Rotation.from_axis_angle([[1, 0, 0], [0, 0, 0]], [10.0, 10.0])
    with pytest.raises(DataError):
        axis_angle_to_matrix([1, 0, 0], math.nan)


def test_axis_is_normalised_on_reading():
    np.testing.assert_allclose(axis_angle_to_matrix([0, 0, 5], 0.3), axis_angle_to_matrix([0, 0, 1], 0.3),
                               rtol=0, atol=1e-16)
    np.testing.assert_allclose(Rotation.from_axis_angle([1e-3, 1e-3, 0], 100.0, "gon").as_matrix(),
                               rodrigues([1, 1, 0], math.pi / 2), rtol=0, atol=1e-15)


def test_vectorised_axis_angle():
    axes = RNG.normal(size=(20, 3))
    angles = RNG.uniform(0, 180, size=20)
    m = Rotation.from_axis_angle(axes, angles).as_matrix()
    want = [rodrigues(a, math.radians(t)) for a, t in zip(axes, angles)]
    np.testing.assert_allclose(m, want, rtol=0, atol=1e-14)
    back_axes, back_angles = Rotation.from_matrix(m).as_axis_angle()
    np.testing.assert_allclose(back_angles, angles, rtol=0, atol=1e-10)
    np.testing.assert_allclose(back_axes, axes / np.linalg.norm(axes, axis=1, keepdims=True),
                               rtol=0, atol=1e-10)


def test_small_angles_keep_their_axis():
    for axis in [(1, 0, 0), (1, 1, 1), (-1, 2, 0.5)]:
        m = axis_angle_to_matrix(axis, math.radians(1e-8))
        back_axis, back_angle = Rotation.from_matrix(m).as_axis_angle()
        assert abs(back_angle - 1e-8) <= 1e-14
        np.testing.assert_allclose(back_axis, np.asarray(axis) / np.linalg.norm(axis), atol=1e-5)
