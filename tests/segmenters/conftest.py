"""Shared helpers for the segmenter tests: hand-built frames with known regions."""

from __future__ import annotations

import numpy as np
import pytest

from terraprobe.types import CameraIntrinsics, RGBDFrame


def down_looking_frame(rgb: np.ndarray, truth: np.ndarray | None = None, height_m: float = 1.0) -> RGBDFrame:
    """A frame from a camera ``height_m`` above flat ground, looking straight down (every pixel
    is ground at z = 0, depth = height_m)."""
    h, w = rgb.shape[:2]
    k = CameraIntrinsics(fx=w, fy=w, cx=w / 2, cy=h / 2, width=w, height=h)
    pose = np.eye(4)
    pose[:3, :3] = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # optical z = -map z
    pose[2, 3] = height_m
    depth = np.full((h, w), height_m, np.float32)
    return RGBDFrame(rgb=rgb, depth=depth, intrinsics=k, camera_pose=pose, stamp=0.0, truth=truth)


@pytest.fixture
def known_scene() -> RGBDFrame:
    """240x320: brown soil with fine noise; a plant-texture square (per-pixel green leaves of
    random brightness on dark gaps, all labelled plants); a flat blue water square; a flat,
    evenly shaded green block (labelled none)."""
    rng = np.random.default_rng(7)
    h, w = 240, 320
    img = np.empty((h, w, 3), np.float32)
    img[:] = (125, 100, 75)
    img *= 1 + 0.08 * rng.standard_normal((h, w, 1))
    truth = np.zeros((h, w), np.uint8)
    # plants: 2x2 px leaves of random green brightness, some darker green shadow between
    ys, xs = slice(20, 120), slice(20, 140)
    leaves = rng.uniform(0.35, 1.0, size=(50, 60)).repeat(2, 0).repeat(2, 1)
    img[ys, xs] = np.stack([60 * leaves, 170 * leaves, 40 * leaves], -1)
    truth[ys, xs] = 1
    # water: flat blue with a faint gradient
    ys, xs = slice(140, 220), slice(30, 200)
    grad = np.linspace(0.9, 1.05, 170)[None, :, None]
    img[ys, xs] = np.array([40, 90, 190])[None, None, :] * grad
    truth[ys, xs] = 2
    # a flat green block (painted box): the same hue as the leaves but no texture
    img[30:130, 190:290] = (55, 160, 45)
    rgb = np.clip(img, 0, 255).astype(np.uint8)
    return down_looking_frame(rgb, truth)
