"""The pose model: direction and camera-axes conversions, similarity, against scipy."""

import io

import numpy as np
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation as S

import rotcli.io.poses as rp
from rotcli.math.pose import AXES_FLIP as D, Poses
from rotcli.math.rotation import Rotation, Similarity

angles = st.tuples(st.floats(-180, 180), st.floats(-90, 90), st.floats(-180, 180))
coords = st.tuples(*[st.floats(-1e5, 1e5, allow_subnormal=False)] * 3)


@settings(max_examples=60, deadline=None)
@given(angles, coords, st.sampled_from(["photo", "cv"]))
def test_w2c_c2w_round_trip(opk, c, axes):
    r = S.from_euler("XYZ", opk, degrees=True).as_matrix()
    p = Poses.from_camera_to_world(r[None], [c])
    w2c, t = p.world_to_camera(axes)
    np.testing.assert_allclose(w2c[0], (r @ D).T if axes == "cv" else r.T, atol=1e-15)
    back = Poses.from_world_to_camera(w2c, t, axes=axes)
    np.testing.assert_allclose(back.rotation, p.rotation, atol=1e-15)
    np.testing.assert_allclose(back.center, p.center, atol=1e-9, rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(angles, coords)
def test_colmap_text_round_trip(opk, c):
    r = S.from_euler("XYZ", opk, degrees=True).as_matrix()
    p = Poses.from_camera_to_world(r[None], [c], names=["a.jpg"])
    back = rp.read_poses(io.BytesIO(rp.write_poses(p, None, "colmap")), "colmap")
    np.testing.assert_allclose(back.rotation, p.rotation, atol=1e-12)
    np.testing.assert_allclose(back.center, p.center, atol=1e-12 * max(1.0, np.abs(c).max()))


@settings(max_examples=40, deadline=None)
@given(angles, angles, coords, st.floats(0.1, 10))
def test_similarity_keeps_camera_coordinates_up_to_scale(opk, opk_s, c, s):
    """x = Rᵀ(X − C) for every world point: a similarity moves both, x scales by s."""
    p = Poses.from_camera_to_world(S.from_euler("XYZ", opk, degrees=True).as_matrix()[None], [c])
    sim = Similarity(Rotation.from_opk(opk_s), translation=(1e3, -2e3, 50.0), scale=s)
    X = np.array([[10.0, -20.0, 5.0]])
    before = p.camera_coordinates(X)
    after = p.transformed(sim).camera_coordinates(sim.apply(X))
    np.testing.assert_allclose(after, s * before, atol=1e-7 * max(1.0, np.abs(c).max()))
    inv = p.transformed(sim).transformed(sim, inverse=True)
    np.testing.assert_allclose(inv.rotation, p.rotation, atol=1e-14)
