"""Depth image -> points in the map frame, and the depth sensor's error model.

Sensor model (public: the simulated rig draws its depth noise from the same function). The Intel
RealSense D400 stereo RMS depth error (Intel, "Tuning depth cameras for best performance",
white paper rev. 2.x, section "depth RMS error") is::

    sigma_z(z) = z^2 * subpixel / (focal_px * baseline)

with ``z`` the depth (m) along the optical axis, ``baseline`` the stereo baseline (D435: 0.050 m),
``subpixel`` the RMS disparity error (0.08 px for a well textured scene) and ``focal_px`` the
depth imager's focal length in pixels at its native resolution (D435 at 848 x 480, 87 deg HFOV:
``0.5 * 848 / tan(43.5 deg) = 447 px``). It grows quadratically with range (paper 4.2: "both the
ray lengths and measurement variance have positive correlation"). At 1 m sigma_z = 3.6 mm, at
4 m 57 mm.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from terraprobe.types import CameraIntrinsics, RGBDFrame

#: D435 stereo baseline (m).
D435_BASELINE_M: float = 0.050
#: RMS sub-pixel disparity error (px), Intel's figure for a textured scene.
D435_SUBPIXEL_PX: float = 0.08
#: Focal length (px) of the D435 depth imager at its native 848 x 480, 87 deg HFOV.
D435_DEPTH_FOCAL_PX: float = 447.0


def depth_sigma(
    range_m: np.ndarray | float,
    focal_px: float = D435_DEPTH_FOCAL_PX,
    baseline_m: float = D435_BASELINE_M,
    subpixel_px: float = D435_SUBPIXEL_PX,
) -> np.ndarray:
    """RMS depth error (m) at depth ``range_m`` (m along the optical axis), D435 model."""
    z = np.asarray(range_m)
    return z * z * (subpixel_px / (focal_px * baseline_m))


def depth_variance(
    range_m: np.ndarray | float,
    focal_px: float = D435_DEPTH_FOCAL_PX,
    baseline_m: float = D435_BASELINE_M,
    subpixel_px: float = D435_SUBPIXEL_PX,
) -> np.ndarray:
    """Depth variance (m^2) at depth ``range_m`` (m along the optical axis): ``depth_sigma**2``."""
    s = depth_sigma(range_m, focal_px, baseline_m, subpixel_px)
    return s * s


def optical_pose(position: np.ndarray, yaw: float = 0.0, pitch_down: float = 0.0) -> np.ndarray:
    """4x4 map <- optical pose of a camera at ``position`` (m) looking along ``yaw`` (rad, CCW from
    +x), tilted ``pitch_down`` (rad) below the horizon, no roll. Optical: z forward, x right, y down.
    """
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch_down), np.sin(pitch_down)
    z_axis = np.array([cp * cy, cp * sy, -sp])  # view direction
    x_axis = np.array([sy, -cy, 0.0])  # image right = robot's right
    y_axis = np.cross(z_axis, x_axis)  # image down
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = x_axis, y_axis, z_axis
    pose[:3, 3] = np.asarray(position, dtype=float)
    return pose


@lru_cache(maxsize=8)
def _normalised(intr: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
    """(W,) and (H,) float32: ``(u - cx) / fx`` and ``(v - cy) / fy`` of every pixel column / row."""
    u = ((np.arange(intr.width, dtype=np.float64) - intr.cx) / intr.fx).astype(np.float32)
    v = ((np.arange(intr.height, dtype=np.float64) - intr.cy) / intr.fy).astype(np.float32)
    u.setflags(write=False)
    v.setflags(write=False)
    return u, v


def depth_to_points(frame: RGBDFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Back-project the valid depth pixels of ``frame`` into the map frame.

    Pixel (u, v) with depth z (m along the optical axis) is the optical-frame point
    ``z ((u - cx) / fx, (v - cy) / fy, 1)``, moved to the map by ``frame.camera_pose``
    (map <- optical). Depth that is 0, NaN, inf or outside ``[min_range, max_range]`` is dropped.

    Returns ``points_map`` (N, 3) float32 (m), ``range_m`` (N,) float32, the depth along the
    optical axis (m, the quantity :func:`depth_variance` takes), and ``pixel_index`` (N,) int64,
    the flat row-major index ``v * width + u`` of each point's pixel.
    """
    intr = frame.intrinsics
    depth = np.asarray(frame.depth)
    if depth.shape != (intr.height, intr.width):
        raise ValueError(f"depth image is {depth.shape}, intrinsics say {(intr.height, intr.width)}")
    flat = depth.reshape(-1)
    with np.errstate(invalid="ignore"):
        valid = (flat >= intr.min_range) & (flat <= intr.max_range)  # False on NaN; inf > max
    pixel_index = np.flatnonzero(valid)
    z = flat[pixel_index].astype(np.float32, copy=False)
    pose = np.asarray(frame.camera_pose, dtype=np.float64)
    un, vn = _normalised(intr)
    # map-frame direction per unit depth, R (x_n, y_n, 1), per pixel: a column term plus a row
    # term (no BLAS: tiny 3x3 products over many rows are slow and thread-hungry there)
    out = np.empty((3, len(z)), dtype=np.float32)
    for axis in range(3):
        r0, r1, r2 = (np.float32(c) for c in pose[axis, :3])
        d = (r1 * vn + r2)[:, None] + (r0 * un)[None, :]  # (H, W)
        np.multiply(d.reshape(-1)[pixel_index], z, out=out[axis])
        out[axis] += np.float32(pose[axis, 3])
    return out.T, z, pixel_index
