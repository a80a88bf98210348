"""Shared builders for the terrain tests: synthetic depth frames computed analytically."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.terrain import optical_pose
from terraprobe.types import CameraIntrinsics, RGBDFrame, Segmentation

INTR = CameraIntrinsics(fx=277.0, fy=277.0, cx=159.5, cy=119.5, width=320, height=240)
SMALL = CameraIntrinsics(fx=70.0, fy=70.0, cx=39.5, cy=29.5, width=80, height=60)


def plane_depth(pose: np.ndarray, intr: CameraIntrinsics, ground_z: float = 0.0, slope_x: float = 0.0) -> np.ndarray:
    """Depth image (float64, m along the optical axis) of the plane z = ground_z + slope_x * x (m);
    inf where the ray misses it.

    Pixel ray in the optical frame r = ((u - cx)/fx, (v - cy)/fy, 1); in the map d = R r; the point
    t + s d lies on the plane n . p = ground_z, n = (-slope_x, 0, 1), when
    s = (ground_z - n . t) / (n . d), and s is the depth (r_z = 1).
    """
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    r = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(u.shape)], axis=-1)
    d = r @ pose[:3, :3].T
    n = np.array([-slope_x, 0.0, 1.0])
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (ground_z - n @ pose[:3, 3]) / (d @ n)
    return np.where(s > 0, s, np.inf)


def make_frame(pose: np.ndarray, depth: np.ndarray, intr: CameraIntrinsics) -> RGBDFrame:
    return RGBDFrame(rgb=np.zeros((intr.height, intr.width, 3), np.uint8), depth=depth, intrinsics=intr,
                     camera_pose=pose, stamp=0.0)


def down_frame(xy=(0.0, 0.0), height: float = 1.0, labels: np.ndarray | None = None,
               intr: CameraIntrinsics = SMALL) -> tuple[RGBDFrame, Segmentation | None]:
    """A camera ``height`` m above ``xy`` looking straight down at z = 0 (image right = map -y,
    image down = map -x), with an optional label image."""
    pose = optical_pose(np.array([xy[0], xy[1], height]), pitch_down=math.pi / 2)
    frame = make_frame(pose, plane_depth(pose, intr).astype(np.float32), intr)
    return frame, None if labels is None else Segmentation(np.asarray(labels, np.uint8))


class _Helpers:
    INTR = INTR
    SMALL = SMALL
    plane_depth = staticmethod(plane_depth)
    make_frame = staticmethod(make_frame)
    down_frame = staticmethod(down_frame)


@pytest.fixture
def helpers():
    """The builders above, for tests (conftest modules are not importable by name)."""
    return _Helpers
