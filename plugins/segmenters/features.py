"""The input planes of the ``learned`` segmenter, shared by inference and training.

Besides colour, the network may see depth-derived planes in the spirit of the HHA encoding of
Gupta et al. (2014, "Learning rich features from RGB-D images"): normalised depth, height above
the map's z = 0 and the z component of the surface normal (angle with gravity). They tell flat
ground-level water from a blue wall or box, and a flat green box top from foliage. Each plane is
0 where the camera has no depth return (depth 0 marks those pixels for the network).

Everything is computed at the network's working size: colour is resized with antialiased
bilinear interpolation (torch), depth by nearest neighbour (numpy), and the geometry uses the
intrinsics scaled to that size.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from terraprobe.plugins.segmenters.common import normalised_depth, valid_depth
from terraprobe.types import CameraIntrinsics, RGBDFrame

#: Known input plane names, in the order a weights file lists them.
KNOWN_INPUTS: tuple[str, ...] = ("r", "g", "b", "depth", "height", "normal_z")
#: Heights (m) are clipped to this range and divided by its upper end.
HEIGHT_RANGE: tuple[float, float] = (-1.0, 2.0)


def nearest_resize(img: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Nearest-neighbour resize of an (H, W, ...) array to ``size`` = (width, height)."""
    h, w = img.shape[:2]
    nw, nh = size
    if (nw, nh) == (w, h):
        return img
    ys = np.minimum(((np.arange(nh) + 0.5) * h / nh).astype(np.intp), h - 1)
    xs = np.minimum(((np.arange(nw) + 0.5) * w / nw).astype(np.intp), w - 1)
    return img[ys][:, xs]


def scaled_intrinsics(k: CameraIntrinsics, size: tuple[int, int]) -> CameraIntrinsics:
    """Intrinsics of the same camera at ``size`` = (width, height) px."""
    sx, sy = size[0] / k.width, size[1] / k.height
    return CameraIntrinsics(k.fx * sx, k.fy * sy, (k.cx + 0.5) * sx - 0.5, (k.cy + 0.5) * sy - 0.5,
                            size[0], size[1], k.min_range, k.max_range)


def geometry_planes(depth: np.ndarray, k: CameraIntrinsics, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(height, normal_z) planes (H, W) float32 from a depth image (m) with its intrinsics and
    map <- optical pose: height = map z clipped to :data:`HEIGHT_RANGE` / its upper end;
    normal_z = |n_z| of the local surface normal (1 flat, 0 vertical). 0 where there is no return."""
    d = np.asarray(depth, dtype=np.float32)
    h, w = d.shape
    ok = valid_depth(d, k.min_range, k.max_range)
    d = np.where(ok, d, 0.0).astype(np.float32)
    u = (np.arange(w, dtype=np.float32) - k.cx) / k.fx
    v = (np.arange(h, dtype=np.float32) - k.cy) / k.fy
    pose = np.asarray(pose, dtype=np.float32)
    R, t = pose[:3, :3], pose[:3, 3]
    # map-frame points: t + d * (R[:, 0] u + R[:, 1] v + R[:, 2])
    rays = R[:, 0][:, None, None] * u[None, None, :] + R[:, 1][:, None, None] * v[None, :, None] + R[:, 2][:, None, None]
    P = rays * d[None] + t[:, None, None]  # (3, H, W)
    height = np.clip(P[2], *HEIGHT_RANGE) / np.float32(HEIGHT_RANGE[1])
    height = np.where(ok, height, 0.0).astype(np.float32)
    # normals from central differences (one-sided at the border)
    dx = np.zeros_like(P)
    dy = np.zeros_like(P)
    dx[:, :, 1:-1] = P[:, :, 2:] - P[:, :, :-2]
    dy[:, 1:-1, :] = P[:, 2:, :] - P[:, :-2, :]
    okx = np.zeros_like(ok)
    oky = np.zeros_like(ok)
    okx[:, 1:-1] = ok[:, 2:] & ok[:, :-2]
    oky[1:-1, :] = ok[2:, :] & ok[:-2, :]
    n = np.cross(dx, dy, axis=0)
    norm = np.sqrt((n * n).sum(0))
    with np.errstate(invalid="ignore", divide="ignore"):
        nz = np.abs(n[2]) / norm
    good = ok & okx & oky & (norm > 0)
    nz = np.where(good, nz, 0.0).astype(np.float32)
    return height, nz


def input_planes(frame: RGBDFrame, inputs: Sequence[str], size: tuple[int, int] | None,
                 depth_scale: float = 6.0) -> np.ndarray:
    """(C, h, w) float32 input planes of ``frame`` at ``size`` (width, height; None = as is)."""
    import torch
    import torch.nn.functional as F

    rgb = np.ascontiguousarray(frame.rgb)
    H, W = rgb.shape[:2]
    size = (W, H) if size is None else (int(size[0]), int(size[1]))
    planes: list[np.ndarray] = []
    x = torch.from_numpy(rgb).permute(2, 0, 1).unsqueeze(0).float().mul_(1 / 255.0)
    if size != (W, H):
        x = F.interpolate(x, size=(size[1], size[0]), mode="bilinear", align_corners=False, antialias=True)
    colour = x[0].numpy()
    names = list(inputs)
    want_geo = "height" in names or "normal_z" in names
    depth = None
    if any(n in names for n in ("depth", "height", "normal_z")):
        d = frame.depth if frame.depth is not None else np.zeros((H, W), np.float32)
        depth = nearest_resize(np.asarray(d, dtype=np.float32), size)
    height = nz = None
    if want_geo:
        height, nz = geometry_planes(depth, scaled_intrinsics(frame.intrinsics, size), frame.camera_pose)
    for name in names:
        if name in ("r", "g", "b"):
            planes.append(colour["rgb".index(name)])
        elif name == "depth":
            planes.append(normalised_depth(depth, depth_scale))
        elif name == "height":
            planes.append(height)
        elif name == "normal_z":
            planes.append(nz)
        else:
            raise ValueError(f"unknown input plane {name!r} (known: {', '.join(KNOWN_INPUTS)})")
    return np.stack(planes).astype(np.float32, copy=False)
