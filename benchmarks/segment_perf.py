"""Segmenter speed and quality: fps at 320x240 on one CPU thread, mIoU on held-out frames.

* ``segment_hsv_fps``, ``segment_learned_fps``: frames per second (median over ``repeats``
  runs of ``FRAMES_PER_RUN`` calls), 320 x 240, ``torch.set_num_threads(1)`` and
  ``cv2.setNumThreads(1)`` (restored afterwards).
* ``segment_<name>_miou`` (oracle, hsv, learned) and ``segment_<name>_<class>_iou``: per-class
  IoU over ``HELD_OUT_FRAMES`` frames the rig renders with seed ``HELD_OUT_SEED`` (the shipped
  weights were trained on seed 0; validation used seed 1000003). The frames are cached under the
  temp dir (``terraprobe-segment-heldout-*.npz``, keyed by the rig's rendering modules) since
  rendering takes a while.
* ``segment_eval_rendered``: 1.0 when those frames came from the rig, 0.0 when no rig with
  ``render_view`` is installed and the numpy stand-in (``synthetic_frames``) was used instead.

Run: ``.venv/bin/python -m terraprobe.benchmarks.segment_perf``.
"""

from __future__ import annotations

import hashlib
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from terraprobe.types import CameraIntrinsics, RGBDFrame

HELD_OUT_SEED = 20_221_118
HELD_OUT_FRAMES = 96
FRAMES_PER_RUN = 30
CACHE_VERSION = 1


def _renderer_fingerprint(source: str) -> str:
    """A hash of the rig modules that shape the picture, so a change to them renders anew."""
    if source != "rig":
        return ""
    import importlib

    h = hashlib.sha1()
    for name in ("camera", "ground_caster", "visuals", "world", "rig"):
        mod = importlib.import_module(f"terraprobe.sim.{name}")
        h.update(Path(mod.__file__).read_bytes())
    return h.hexdigest()


def _cache_path(source: str) -> Path:
    tag = f"{CACHE_VERSION}-{source}-{HELD_OUT_SEED}-{HELD_OUT_FRAMES}-{_renderer_fingerprint(source)}"
    key = hashlib.sha1(tag.encode()).hexdigest()[:12]
    return Path(tempfile.gettempdir()) / f"terraprobe-segment-heldout-{key}.npz"


def held_out_frames(n: int = HELD_OUT_FRAMES, seed: int = HELD_OUT_SEED) -> tuple[list[RGBDFrame], bool]:
    """The held-out frames (cached) and whether they were rendered by the rig."""
    from terraprobe.plugins.segmenters import training as st

    source = "rig" if st.rig_available() else "synthetic"
    path = _cache_path(source) if (n, seed) == (HELD_OUT_FRAMES, HELD_OUT_SEED) else None
    if path is not None and path.is_file():
        try:
            z = np.load(path)
            frames = [
                RGBDFrame(rgb=z["rgb"][i], depth=z["depth"][i], camera_pose=z["pose"][i], stamp=float(i), truth=z["truth"][i],
                          intrinsics=CameraIntrinsics(*[float(v) for v in z["k"][i][:4]], int(z["k"][i][4]), int(z["k"][i][5]),
                                                      float(z["k"][i][6]), float(z["k"][i][7])))
                for i in range(len(z["rgb"]))
            ]
            return frames, source == "rig"
        except Exception:
            pass  # a stale or broken cache: render again
    frames = st.render_frames(n, seed, source=source)
    if path is not None:
        try:
            k = [[f.intrinsics.fx, f.intrinsics.fy, f.intrinsics.cx, f.intrinsics.cy, f.intrinsics.width,
                  f.intrinsics.height, f.intrinsics.min_range, f.intrinsics.max_range] for f in frames]
            tmp = path.with_suffix(".tmp.npz")
            np.savez_compressed(tmp, rgb=np.stack([f.rgb for f in frames]), depth=np.stack([f.depth for f in frames]),
                                truth=np.stack([f.truth for f in frames]), pose=np.stack([f.camera_pose for f in frames]),
                                k=np.asarray(k, dtype=np.float64))
            tmp.replace(path)
        except (OSError, ValueError):
            pass
    return frames, source == "rig"


def _at_320x240(frame: RGBDFrame) -> RGBDFrame:
    if frame.rgb.shape[:2] == (240, 320):
        return frame
    import cv2

    k = frame.intrinsics
    sx, sy = 320 / frame.rgb.shape[1], 240 / frame.rgb.shape[0]
    return RGBDFrame(rgb=cv2.resize(frame.rgb, (320, 240), interpolation=cv2.INTER_AREA),
                     depth=cv2.resize(frame.depth, (320, 240), interpolation=cv2.INTER_NEAREST),
                     intrinsics=CameraIntrinsics(k.fx * sx, k.fy * sy, k.cx * sx, k.cy * sy, 320, 240, k.min_range, k.max_range),
                     camera_pose=frame.camera_pose, stamp=frame.stamp)


def _fps(segmenter, frames: list[RGBDFrame], repeats: int) -> float:
    for f in frames[:3]:
        segmenter.segment(f)  # warm-up
    rates = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        for i in range(FRAMES_PER_RUN):
            segmenter.segment(frames[i % len(frames)])
        rates.append(FRAMES_PER_RUN / (time.perf_counter() - t0))
    return statistics.median(rates)


def run(repeats: int = 5) -> dict[str, float]:
    """fps of hsv and learned (320x240, one thread) and per-class IoU of every segmenter."""
    import cv2
    import torch

    from terraprobe.plugins.segmenters import HsvSegmenter, LearnedSegmenter, OracleSegmenter
    from terraprobe.plugins.segmenters.training import evaluate

    frames, rendered = held_out_frames()
    out: dict[str, float] = {"segment_eval_rendered": 1.0 if rendered else 0.0, "segment_eval_frames": float(len(frames))}
    segs = {"oracle": OracleSegmenter(), "hsv": HsvSegmenter(), "learned": LearnedSegmenter()}
    torch_threads, cv2_threads = torch.get_num_threads(), cv2.getNumThreads()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    try:
        timing = [_at_320x240(f) for f in frames[:8]]
        out["segment_hsv_fps"] = round(_fps(segs["hsv"], timing, repeats), 1)
        out["segment_learned_fps"] = round(_fps(segs["learned"], timing, repeats), 1)
    finally:
        torch.set_num_threads(torch_threads)
        cv2.setNumThreads(cv2_threads)
    for name, seg in segs.items():
        scores = evaluate(seg, frames)
        out[f"segment_{name}_miou"] = round(scores["miou"], 4)
        for cls in ("none", "plants", "water"):
            out[f"segment_{name}_{cls}_iou"] = round(scores[cls], 4)
    return out


if __name__ == "__main__":
    print(json.dumps(run()))
