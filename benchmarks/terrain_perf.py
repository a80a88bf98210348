"""Terrain pipeline timing: one labelled 320x240 depth frame through integrate + costmap.

Synthetic scene: a D435-like camera (320 x 240, fx = fy = 277 px, see ``INTRINSICS``) 0.5 m above
flat ground with Gaussian bumps, pitched 30 deg down, and a plants blob in the label image. Two maps: 20 m x 20 m and 100 m x 100 m, both at 0.05 m. The
frame is integrated repeatedly (the same pose: the worst case for the fusion arithmetic, every
cell already has a prior), each call followed by ``costmap(0.35)``.

Run: ``.venv/bin/python -m terraprobe.benchmarks.terrain_perf`` (prints the JSON figures).
"""

from __future__ import annotations

import json
import math
import statistics
import time

import numpy as np

from terraprobe.terrain.config import MapperConfig
from terraprobe.terrain import GridGeometry, TerrainMapper, optical_pose
from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, RGBDFrame, Segmentation

#: D435-like 320 x 240 depth. Note fx = fy = 277 px gives a 60 deg HFOV (2 atan(160 / 277)); a true
#: 69 deg HFOV would be fx = 160 / tan(34.5 deg) = 233 px. 277 px is kept, as specified.
INTRINSICS = CameraIntrinsics(fx=277.0, fy=277.0, cx=159.5, cy=119.5, width=320, height=240)

_BUMPS = np.array([[1.5, 0.3, 0.06, 0.15], [2.5, -0.6, 0.08, 0.2], [3.2, 0.8, 0.05, 0.25]])  # x, y, h, sigma


def ground_height(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Flat ground at z = 0 with a few Gaussian bumps (m), camera at the origin."""
    z = np.zeros(np.broadcast(x, y).shape)
    for bx, by, h, s in _BUMPS:
        z += h * np.exp(-((x - bx) ** 2 + (y - by) ** 2) / (2 * s * s))
    return z


def synthetic_frame(origin_xy: tuple[float, float] = (0.0, 0.0)) -> tuple[RGBDFrame, Segmentation]:
    """The benchmark's labelled frame, camera at ``origin_xy`` (m), 0.5 m up, pitched 30 deg down."""
    intr = INTRINSICS
    pose = optical_pose(np.array([origin_xy[0], origin_xy[1], 0.5]), yaw=0.0, pitch_down=math.radians(30))
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u, dtype=float)], -1)
    d = rays @ pose[:3, :3].T  # map-frame ray per unit depth
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(d[..., 2] < 0, -0.5 / d[..., 2], np.inf)  # flat ground
        for _ in range(4):  # fixed point onto the bumps
            p = pose[:3, 3] + depth[..., None] * d
            h = ground_height(p[..., 0] - origin_xy[0], p[..., 1] - origin_xy[1])
            depth = np.where(d[..., 2] < 0, (h - 0.5) / d[..., 2], np.inf)
    p = pose[:3, 3] + np.nan_to_num(depth)[..., None] * d
    labels = np.zeros((intr.height, intr.width), dtype=np.uint8)
    blob = (p[..., 0] - origin_xy[0] - 2.0) ** 2 + (p[..., 1] - origin_xy[1] + 0.2) ** 2 < 0.5**2
    labels[blob & np.isfinite(depth)] = SEMANTIC_CLASSES.index("plants")
    depth = depth.astype(np.float32)
    frame = RGBDFrame(rgb=np.zeros((intr.height, intr.width, 3), np.uint8), depth=depth, intrinsics=intr,
                      camera_pose=pose, stamp=0.0)
    return frame, Segmentation(labels)


def _time_map(size_m: float, repeats: int) -> float:
    geometry = GridGeometry.from_bounds((-size_m / 2, -size_m / 2, size_m / 2, size_m / 2), 0.05)
    mapper = TerrainMapper(geometry, MapperConfig())
    frame, seg = synthetic_frame()
    for _ in range(10):  # warm up (the first costmap builds the whole map once)
        mapper.integrate(frame, seg)
        mapper.costmap(0.35)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        mapper.integrate(frame, seg)
        mapper.costmap(0.35)
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def run(repeats: int = 20) -> dict[str, float]:
    """Median ms of integrate + costmap on a 20 m and a 100 m square map at 0.05 m."""
    _time_map(20.0, 10)  # process warm-up: the first map timed in a fresh process runs ~40 % slower
    return {"terrain_update_ms": _time_map(20.0, repeats), "terrain_update_ms_100m": _time_map(100.0, repeats)}


if __name__ == "__main__":
    print(json.dumps(run()))
