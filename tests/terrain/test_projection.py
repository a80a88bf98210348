"""Depth -> points in the map frame, and the D435 depth error model."""

import math

import numpy as np
import pytest

from terraprobe.terrain import depth_sigma, depth_to_points, depth_variance, optical_pose


def test_optical_pose_axes():
    pose = optical_pose(np.array([1.0, 2.0, 0.5]), yaw=0.0, pitch_down=math.radians(30))
    r = pose[:3, :3]
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r[:, 2], [math.cos(math.radians(30)), 0.0, -0.5], atol=1e-12)  # view axis
    np.testing.assert_allclose(r[:, 0], [0.0, -1.0, 0.0], atol=1e-12)  # image right = map -y
    assert r[2, 1] < 0  # image down points down


def test_plane_points_land_on_plane(helpers):
    intr = helpers.INTR
    pose = optical_pose(np.array([1.0, 2.0, 0.5]), yaw=0.3, pitch_down=math.radians(30))
    depth = helpers.plane_depth(pose, intr)  # float64, analytic
    pts, rng, pix = depth_to_points(helpers.make_frame(pose, depth, intr))
    valid = (depth >= intr.min_range) & (depth <= intr.max_range)
    assert len(pts) == valid.sum() and len(pts) > 1000
    np.testing.assert_array_equal(pix, np.flatnonzero(valid))
    assert np.max(np.abs(pts[:, 2])) < 1e-6
    # x, y by hand: the ray of pixel (u, v) hits z = 0 at t + s R r with s = -t_z / (R r)_z
    v, u = np.divmod(pix, intr.width)
    r = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(len(u))], axis=1)
    d = r @ pose[:3, :3].T
    s = -0.5 / d[:, 2]
    np.testing.assert_allclose(pts[:, :2], pose[:2, 3] + s[:, None] * d[:, :2], atol=1e-5)
    np.testing.assert_allclose(rng, s, rtol=1e-6)  # range_m is the depth along the optical axis


def test_centre_pixel_by_hand():
    # camera 0.5 m up pitched 30 deg down; the principal point (40, 30) looks along the optical axis,
    # which meets the ground at depth 0.5 / sin 30 = 1 m, 0.5 / tan 30 = 0.8660 m ahead
    from terraprobe.types import CameraIntrinsics, RGBDFrame

    intr = CameraIntrinsics(fx=50.0, fy=50.0, cx=40.0, cy=30.0, width=80, height=60)
    pose = optical_pose(np.array([0.0, 0.0, 0.5]), pitch_down=math.radians(30))
    depth = np.full((60, 80), np.nan, np.float32)
    depth[30, 40] = 1.0
    depth[30, 90 - 40] = 1.0  # u = 50: x_opt = (50 - 40) / 50 * 1 = 0.2 m to the right = map -y
    frame = RGBDFrame(np.zeros((60, 80, 3), np.uint8), depth, intr, pose, 0.0)
    pts, rng, pix = depth_to_points(frame)
    assert pix.tolist() == [30 * 80 + 40, 30 * 80 + 50]
    np.testing.assert_allclose(pts[0], [math.sqrt(3) / 2, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(pts[1], [math.sqrt(3) / 2, -0.2, 0.0], atol=1e-6)
    np.testing.assert_allclose(rng, [1.0, 1.0])


def test_invalid_depth_dropped(helpers):
    intr = helpers.SMALL
    pose = optical_pose(np.array([0.0, 0.0, 0.5]), pitch_down=0.5)
    depth = np.full((intr.height, intr.width), 2.0, np.float32)
    depth[0, :5] = [0.0, np.nan, np.inf, -np.inf, 0.1]  # no return, NaN, inf, -inf, below min_range
    depth[1, 0] = 6.5  # beyond max_range
    depth[1, 1] = intr.min_range  # the bounds themselves are valid
    depth[1, 2] = intr.max_range
    pts, rng, pix = depth_to_points(helpers.make_frame(pose, depth, intr))
    assert len(pts) == intr.width * intr.height - 6
    assert np.isfinite(pts).all() and 0 not in pix and intr.width not in pix and intr.width + 1 in pix
    empty = np.zeros((intr.height, intr.width), np.float32)
    pts, rng, pix = depth_to_points(helpers.make_frame(pose, empty, intr))
    assert pts.shape == (0, 3) and rng.shape == (0,) and pix.shape == (0,)


def test_bad_depth_shape_raises(helpers):
    intr = helpers.SMALL
    with pytest.raises(ValueError, match="depth image"):
        depth_to_points(helpers.make_frame(np.eye(4), np.ones((3, 3), np.float32), intr))


def test_depth_variance_model():
    # sigma = z^2 * 0.08 / (447 * 0.05) = z^2 * 3.579e-3: 3.58 mm at 1 m, 4x that at 2 m
    assert depth_sigma(1.0) == pytest.approx(0.08 / (447 * 0.05))
    assert depth_sigma(2.0) == pytest.approx(4 * depth_sigma(1.0))
    assert depth_variance(3.0) == pytest.approx((9 * 0.08 / 22.35) ** 2)
    assert depth_variance(1.0, focal_px=277.0) > depth_variance(1.0)
    z = np.array([0.3, 1.0, 3.0, 6.0])
    assert np.all(np.diff(depth_variance(z)) > 0)
