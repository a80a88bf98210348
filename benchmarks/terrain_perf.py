"""Terrain pipeline timing: one labelled 320x240 depth frame through integrate + costmap.

Synthetic scene: a D435-like camera (320 x 240, fx = fy = 277 px, see ``INTRINSICS``) 0.5 m above
flat ground with Gaussian bumps, pitched 30 deg down, and a plants blob in the label image.

* ``terrain_update_ms`` / ``terrain_update_ms_100m``: fixed maps of 20 m x 20 m and 100 m x 100 m,
  both at 0.05 m. The frame is integrated repeatedly (the same pose: the worst case for the
  fusion arithmetic, every cell already has a prior), each call followed by ``costmap(0.35)``.
* ``terrain_update_ms_growing``: a growing map (:mod:`terraprobe.terrain.growth`) on a walk
  across a 200 m x 200 m square, corner to corner (283 m, heading 45 deg, one frame every
  ``WALK_STEP_M``: synthetic odometry; the scene moves with the camera, so every frame is the same
  depth and label image at a new pose). Median ms of integrate + costmap per frame, as above;
  ``terrain_update_ms_growing_mean`` and ``_max`` count the window's moves too.
  ``terrain_update_ms_walk_fixed`` is the like-for-like figure: the same kind of walk, corner to
  corner, on a fixed 40 m x 40 m map (a walk meets new ground every frame, which the same-pose
  ``terrain_update_ms`` never does).
* ``terrain_map_mb_200m_walk``: MB the growing map holds at the end of that walk (window, archived
  tiles and costmap), against ``terrain_map_mb_200m_bbox``, what a fixed map over the walk's
  bounding box holds (the same layers, bytes per cell times cells), and the cells of each.

Run: ``.venv/bin/python -m terraprobe.benchmarks.terrain_perf`` (prints the JSON figures).
"""

from __future__ import annotations

import json
import math
import statistics
import time
from collections.abc import Iterator
from dataclasses import replace

import numpy as np

from terraprobe.terrain.config import MapperConfig
from terraprobe.terrain import GridGeometry, TerrainMapper, optical_pose
from terraprobe.mapping import growing_mapper
from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, RGBDFrame, Segmentation

#: D435-like 320 x 240 depth. Note fx = fy = 277 px gives a 60 deg HFOV (2 atan(160 / 277)); a true
#: 69 deg HFOV would be fx = 160 / tan(34.5 deg) = 233 px. 277 px is kept, as specified.
INTRINSICS = CameraIntrinsics(fx=277.0, fy=277.0, cx=159.5, cy=119.5, width=320, height=240)

#: The growing-map walk: corner to corner across a WALK_SIDE_M square (m), a frame every
#: WALK_STEP_M (m; 2.5 m/s at 5 Hz keeps the benchmark short, each frame still overlaps the last).
WALK_SIDE_M = 200.0
WALK_STEP_M = 0.5
#: The same kind of walk on a fixed map of this side (m), for the like-for-like figure.
FIXED_WALK_SIDE_M = 40.0

_BUMPS = np.array([[1.5, 0.3, 0.06, 0.15], [2.5, -0.6, 0.08, 0.2], [3.2, 0.8, 0.05, 0.25]])  # x, y, h, sigma


def ground_height(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Flat ground at z = 0 with a few Gaussian bumps (m), camera at the origin."""
    z = np.zeros(np.broadcast(x, y).shape)
    for bx, by, h, s in _BUMPS:
        z += h * np.exp(-((x - bx) ** 2 + (y - by) ** 2) / (2 * s * s))
    return z


def synthetic_frame(origin_xy: tuple[float, float] = (0.0, 0.0), yaw: float = 0.0) -> tuple[RGBDFrame, Segmentation]:
    """The benchmark's labelled frame, camera at ``origin_xy`` (m), 0.5 m up, heading ``yaw``
    (rad), pitched 30 deg down; the bumps and the blob turn with the heading."""
    intr = INTRINSICS
    pose = optical_pose(np.array([origin_xy[0], origin_xy[1], 0.5]), yaw=yaw, pitch_down=math.radians(30))
    c, s = math.cos(yaw), math.sin(yaw)

    def local(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera-centred, heading-aligned ground coordinates (m) of map points ``p``."""
        dx, dy = p[..., 0] - origin_xy[0], p[..., 1] - origin_xy[1]
        return c * dx + s * dy, -s * dx + c * dy

    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u, dtype=float)], -1)
    d = rays @ pose[:3, :3].T  # map-frame ray per unit depth
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(d[..., 2] < 0, -0.5 / d[..., 2], np.inf)  # flat ground
        for _ in range(4):  # fixed point onto the bumps
            p = pose[:3, 3] + depth[..., None] * d
            h = ground_height(*local(p))
            depth = np.where(d[..., 2] < 0, (h - 0.5) / d[..., 2], np.inf)
    p = pose[:3, 3] + np.nan_to_num(depth)[..., None] * d
    labels = np.zeros((intr.height, intr.width), dtype=np.uint8)
    lx, ly = local(p)
    blob = (lx - 2.0) ** 2 + (ly + 0.2) ** 2 < 0.5**2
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


def walk_frames(start_xy: tuple[float, float], end_xy: tuple[float, float], step_m: float = WALK_STEP_M,
                dt_s: float = 0.2) -> Iterator[tuple[RGBDFrame, Segmentation]]:
    """Synthetic odometry and depth stream: the benchmark frame, rendered once, at poses every
    ``step_m`` (m) along the straight line from ``start_xy`` to ``end_xy`` (m), heading along it,
    stamped every ``dt_s`` (s). The scene moves with the camera (see the module doc)."""
    start, end = np.asarray(start_xy, dtype=float), np.asarray(end_xy, dtype=float)
    length = float(np.linalg.norm(end - start))
    frame, seg = synthetic_frame(tuple(start), math.atan2(end[1] - start[1], end[0] - start[0]))
    for k in range(int(length // step_m) + 1):
        pose = np.array(frame.camera_pose, dtype=np.float64, copy=True)
        pose[:2, 3] += (end - start) * (k * step_m / length)
        yield replace(frame, camera_pose=pose, stamp=k * dt_s), seg


def costmap_bytes(mapper: TerrainMapper, radius_m: float = 0.35) -> int:
    """Bytes of the mapper's costmap arrays (cost, lethal, unknown, questionable)."""
    cm = mapper.costmap(radius_m)
    return sum(a.nbytes for a in (cm.cost, cm.lethal, cm.unknown, cm.questionable))


def _walk_times(mapper: TerrainMapper, start_xy: tuple[float, float], end_xy: tuple[float, float]) -> list[float]:
    """ms of integrate + costmap(0.35) for each frame of the walk."""
    times = []
    for frame, seg in walk_frames(start_xy, end_xy):
        t0 = time.perf_counter()
        mapper.integrate(frame, seg)
        mapper.costmap(0.35)
        times.append((time.perf_counter() - t0) * 1e3)
    return times


def _time_fixed_walk(side_m: float = FIXED_WALK_SIDE_M) -> float:
    """Median ms per frame of the same kind of walk on a fixed map that holds it."""
    half = side_m / 2
    mapper = TerrainMapper(GridGeometry.from_bounds((-half, -half, half, half), 0.05), MapperConfig())
    edge = half - 6.0  # the camera sees 6 m ahead
    return statistics.median(_walk_times(mapper, (-edge, -edge), (edge, edge))[10:])


def _time_growing_walk(side_m: float = WALK_SIDE_M) -> dict[str, float]:
    mapper = growing_mapper((0.0, 0.0), 0.05, MapperConfig())  # no limits: a real robot's map
    times = _walk_times(mapper, (0.0, 0.0), (side_m, side_m))
    mem = mapper.memory()
    window_cells = mem.window_cells
    held = mem.nbytes + costmap_bytes(mapper)
    per_cell = (mem.window_bytes + costmap_bytes(mapper)) / window_cells  # bytes a fixed map spends a cell
    reach = 6.0  # m the camera sees beyond the walk (its range)
    bbox_cells = int(math.ceil((side_m + 2 * reach) / mapper.geometry.resolution)) ** 2
    return {
        "terrain_update_ms_growing": statistics.median(times[10:]),
        "terrain_update_ms_growing_mean": statistics.fmean(times[10:]),
        "terrain_update_ms_growing_max": max(times[10:]),
        "terrain_map_mb_200m_walk": held / 2**20,
        "terrain_map_mb_200m_bbox": bbox_cells * per_cell / 2**20,
        "terrain_map_cells_200m_walk": float(mem.cells),
        "terrain_map_cells_200m_bbox": float(bbox_cells),
    }


def run(repeats: int = 20) -> dict[str, float]:
    """Median ms of integrate + costmap on a 20 m and a 100 m square map at 0.05 m, and on a
    growing map over a 200 m x 200 m walk (with its memory; see the module doc)."""
    _time_map(20.0, 10)  # process warm-up: the first map timed in a fresh process runs ~40 % slower
    out = {"terrain_update_ms": _time_map(20.0, repeats), "terrain_update_ms_100m": _time_map(100.0, repeats)}
    out["terrain_update_ms_walk_fixed"] = _time_fixed_walk()
    out.update(_time_growing_walk())
    return out


if __name__ == "__main__":
    print(json.dumps(run()))
