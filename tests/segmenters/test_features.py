import numpy as np
import pytest

from terraprobe.plugins.segmenters.features import geometry_planes, nearest_resize, scaled_intrinsics
from terraprobe.types import CameraIntrinsics

from .conftest import down_looking_frame


def test_flat_ground_seen_from_above_is_level_and_horizontal():
    f = down_looking_frame(np.zeros((24, 32, 3), np.uint8), height_m=1.5)
    height, nz = geometry_planes(f.depth, f.intrinsics, f.camera_pose)
    np.testing.assert_allclose(height, 0.0, atol=1e-5)  # every pixel is ground at z = 0
    np.testing.assert_allclose(nz[1:-1, 1:-1], 1.0, atol=1e-5)  # the normal points up


def test_wall_in_front_is_vertical_and_no_return_is_zero():
    # a camera looking along +x (optical z = map x) at a wall 2 m ahead: normal z = 0,
    # height of the centre row = camera height; no-return pixels give 0 in both planes
    k = CameraIntrinsics(fx=20.0, fy=20.0, cx=15.5, cy=11.5, width=32, height=24)
    pose = np.eye(4)
    pose[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    pose[2, 3] = 0.7
    depth = np.full((24, 32), 2.0, np.float32)
    depth[:, :3] = 0.0
    height, nz = geometry_planes(depth, k, pose)
    np.testing.assert_allclose(nz[1:-1, 5:-1], 0.0, atol=1e-5)
    # row v sees z = 0.7 - (v - cy) / fy * 2; height plane is z / 2 (HEIGHT_RANGE upper end)
    assert height[11, 10] == pytest.approx((0.7 + 0.5 / 20 * 2) / 2, abs=1e-5)
    assert (height[:, :3] == 0).all() and (nz[:, :3] == 0).all()


def test_nearest_resize_and_scaled_intrinsics():
    img = np.arange(16).reshape(4, 4)
    np.testing.assert_array_equal(nearest_resize(img, (2, 2)), [[5, 7], [13, 15]])
    k = scaled_intrinsics(CameraIntrinsics(100.0, 100.0, 159.5, 119.5, 320, 240), (160, 120))
    assert (k.fx, k.cx, k.cy, k.width, k.height) == (50.0, 79.5, 59.5, 160, 120)
