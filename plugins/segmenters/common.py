"""Helpers shared by the built-in segmenters (numpy only: no torch, no cv2 at import)."""

from __future__ import annotations

import numpy as np

from terraprobe.errors import PluginError
from terraprobe.types import SEMANTIC_CLASSES, RGBDFrame


class SegmenterError(PluginError):
    """A built-in segmenter cannot do its job (no ground truth, unusable weights file, bad frame).

    The message names the segmenter (``plugin``) and what to do about it.
    """


def check_frame(name: str, frame: RGBDFrame) -> tuple[int, int]:
    """Validate ``frame.rgb`` (H, W, 3) uint8 and return (H, W); raise SegmenterError otherwise."""
    rgb = np.asarray(frame.rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise SegmenterError(name, "segment", f"expected an (H, W, 3) RGB image, got shape {rgb.shape}")
    if rgb.dtype != np.uint8:
        raise SegmenterError(name, "segment", f"expected a uint8 RGB image, got {rgb.dtype}")
    return rgb.shape[0], rgb.shape[1]


def remap_classes(labels: np.ndarray, source: tuple[str, ...], target: tuple[str, ...] = SEMANTIC_CLASSES) -> np.ndarray:
    """Re-index a class-index image from ``source`` class names to ``target`` (unknown -> 0)."""
    labels = np.asarray(labels)
    if tuple(source) == tuple(target):
        return labels.astype(np.uint8, copy=False)
    lut = np.zeros(max(256, len(source)), dtype=np.uint8)
    for i, name in enumerate(source):
        if name in target:
            lut[i] = target.index(name)
    return lut[labels.astype(np.intp)]


def valid_depth(depth: np.ndarray, min_range: float, max_range: float) -> np.ndarray:
    """Boolean mask of pixels with a depth return inside [min_range, max_range] (m)."""
    d = np.asarray(depth, dtype=np.float32)
    with np.errstate(invalid="ignore"):
        return np.isfinite(d) & (d >= min_range) & (d <= max_range)


def normalised_depth(depth: np.ndarray, scale: float = 6.0) -> np.ndarray:
    """Depth (m) divided by ``scale`` and clipped to [0, 1]; no return (0, NaN, inf, <0) -> 0.

    This is the depth channel the ``learned`` segmenter sees.
    """
    d = np.asarray(depth, dtype=np.float32)
    out = np.nan_to_num(d, nan=0.0, posinf=0.0, neginf=0.0) / np.float32(scale)
    np.clip(out, 0.0, 1.0, out=out)
    return out


class HeightMap:
    """Back-projects a depth image into the map frame and returns each pixel's height z (m).

    The ray directions are cached per intrinsics, so the cost per frame is a few vector ops.
    """

    def __init__(self) -> None:
        self._key: tuple | None = None
        self._rays: np.ndarray | None = None  # (3, H*W) optical-frame rays with z = 1

    def heights(self, frame: RGBDFrame, with_rays: bool = False):
        """(H, W) float32 height (m, map z) of every pixel; NaN where there is no depth return.

        With ``with_rays``, also an (H, W) bool image: the pixel's viewing ray points below the
        horizon (map z component < 0)."""
        k = frame.intrinsics
        h, w = np.asarray(frame.depth).shape
        key = (k.fx, k.fy, k.cx, k.cy, h, w)
        if key != self._key:
            # pixel (u, v) (integer column, row) sees the optical ray ((u - cx) / fx, (v - cy) / fy, 1)
            u = (np.arange(w, dtype=np.float32) - k.cx) / k.fx
            v = (np.arange(h, dtype=np.float32) - k.cy) / k.fy
            uu, vv = np.meshgrid(u, v)
            self._rays = np.stack([uu.ravel(), vv.ravel()]).astype(np.float32)
            self._key = key
        pose = np.asarray(frame.camera_pose, dtype=np.float32)
        r = pose[2, :3]  # third row of the rotation: map z of each optical axis
        d = np.asarray(frame.depth, dtype=np.float32).ravel()
        rz = r[0] * self._rays[0] + r[1] * self._rays[1] + r[2]
        z = rz * d + pose[2, 3]
        ok = valid_depth(d, k.min_range, k.max_range)
        z = np.where(ok, z, np.float32(np.nan)).reshape(h, w)
        if with_rays:
            return z, (rz < 0).reshape(h, w)
        return z
