"""The simulated RGB-D camera: a RealSense D435-like pinhole rendered by pybullet's TinyRenderer.

Intrinsics come from the D435 colour field of view, 69 x 42 deg (``HFOV_DEG``, ``VFOV_DEG``):
``fx = W / 2 / tan(HFOV / 2)``, ``fy = H / 2 / tan(VFOV / 2)``, principal point at the image
centre in pixel-index coordinates (``cx = (W - 1) / 2``), so pixel (u, v) (column, row, integer
index) sees the ray ``((u - cx) / fx, (v - cy) / fy, 1)`` in the optical frame (z forward,
x right, y down). The OpenGL projection matrix is built from exactly these numbers.

Depth noise is the terrain mapper's own sensor model (its constants are imported from
:mod:`terraprobe.terrain.projection`, so simulation and mapping agree): the D435 RMS depth error
grows with the square of range, ``sigma_z = z^2 * SUBPIXEL / (FX_848 * BASELINE)`` with subpixel
accuracy 0.08 px, a 447 px focal length at the 848 px depth mode (87 degree field of view) and a
50 mm stereo baseline (about 3.6 mm at 1 m, 14 mm at 2 m). Depth outside ``[MIN_RANGE, MAX_RANGE]`` reads 0 ("no return", as the D435 reports it).
"""

from __future__ import annotations

import math

import numpy as np

from terraprobe.terrain.projection import D435_BASELINE_M, D435_DEPTH_FOCAL_PX, D435_SUBPIXEL_PX
from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, RGBDFrame

HFOV_DEG = 69.0
VFOV_DEG = 42.0
MIN_RANGE = 0.2  # m
MAX_RANGE = 6.0  # m
SUBPIXEL = D435_SUBPIXEL_PX  # px, D435 subpixel disparity accuracy
FX_848 = D435_DEPTH_FOCAL_PX  # px, D435 depth focal length at 848 x 480
BASELINE = D435_BASELINE_M  # m, D435 stereo baseline
NEAR, FAR = 0.05, 12.0  # m, GL clip planes (outside the valid range)

#: Rotation base <- optical for a camera looking along base +x (columns: optical x, y, z).
BASE_R_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def depth_sigma(z: np.ndarray | float) -> np.ndarray | float:
    """D435 RMS depth noise (m) at depth ``z`` (m)."""
    return np.asarray(z) ** 2 * SUBPIXEL / (FX_848 * BASELINE)


def intrinsics(width: int, height: int) -> CameraIntrinsics:
    fx = width / 2.0 / math.tan(math.radians(HFOV_DEG) / 2.0)
    fy = height / 2.0 / math.tan(math.radians(VFOV_DEG) / 2.0)
    return CameraIntrinsics(fx, fy, (width - 1) / 2.0, (height - 1) / 2.0, width, height, MIN_RANGE, MAX_RANGE)


def projection_matrix(k: CameraIntrinsics) -> list[float]:
    """Column-major OpenGL projection for intrinsics ``k`` (principal point at the centre)."""
    n, f = NEAR, FAR
    P = np.array(
        [
            [2 * k.fx / k.width, 0, 0, 0],
            [0, 2 * k.fy / k.height, 0, 0],
            [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
            [0, 0, -1, 0],
        ]
    )
    return P.T.reshape(-1).tolist()


def view_matrix(map_T_optical: np.ndarray) -> list[float]:
    """Column-major OpenGL view matrix for the optical-frame pose (GL camera: y up, -z forward)."""
    gl = map_T_optical.copy()
    gl[:3, 1] *= -1.0
    gl[:3, 2] *= -1.0
    return np.linalg.inv(gl).T.reshape(-1).tolist()


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose map <- optical of a camera at ``eye`` looking at ``target`` (m)."""
    eye = np.asarray(eye, float)
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    if np.linalg.norm(x) < 1e-6:  # looking straight up or down
        x = np.cross(z, np.array([1.0, 0.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def render(p, cid: int, k: CameraIntrinsics, map_T_optical: np.ndarray, stamp: float,
           rng: np.random.Generator | None, class_lut: np.ndarray, light_direction=None) -> RGBDFrame:
    """Render one frame; ``rng`` None gives noise-free depth."""
    kw = {}
    if light_direction is not None:
        kw["lightDirection"] = list(light_direction)
    out = p.getCameraImage(
        k.width, k.height, view_matrix(map_T_optical), projection_matrix(k),
        renderer=p.ER_TINY_RENDERER, shadow=0, physicsClientId=cid, **kw,
    )
    w, h = out[0], out[1]
    rgb = np.asarray(out[2], dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
    buf = np.asarray(out[3], dtype=np.float64).reshape(h, w)
    z = FAR * NEAR / (FAR - (FAR - NEAR) * buf)
    if rng is not None:
        z = z + rng.standard_normal(z.shape) * depth_sigma(z)
    z[(z < MIN_RANGE) | (z > MAX_RANGE) | (buf >= 1.0)] = 0.0
    seg = np.asarray(out[4], dtype=np.int64).reshape(h, w)
    idx = seg + 1
    ok = (idx >= 0) & (idx < len(class_lut))
    truth = np.where(ok, class_lut[np.where(ok, idx, 0)], 0).astype(np.uint8)
    return RGBDFrame(rgb=rgb, depth=z.astype(np.float32), intrinsics=k, camera_pose=map_T_optical,
                     stamp=stamp, truth=truth, classes=SEMANTIC_CLASSES)
