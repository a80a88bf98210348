"""Training and evaluation of the ``learned`` segmenter (behind ``terraprobe train-segmenter``).

Training data are frames the simulated rig renders: :func:`random_scene_mission` draws a varied
world (plant patches, water patches, and distractors that colour alone cannot tell apart: green
rocks and blocks, blue blocks, via relief ``color``), the rig's ``render_view`` takes pictures of
it from random viewpoints under random light directions, and the rig's segmentation ids give the
label image. :func:`train` fits :class:`terraprobe.plugins.segmenters._net.TinyFCN` on them and
writes a weights file the ``learned`` segmenter loads; :func:`evaluate` scores any segmenter by
per-class IoU on held-out frames.

``source="synthetic"`` swaps the rig for :func:`synthetic_frames`, a numpy stand-in with a
perspective ground plane, textured foliage, flat water and flat coloured blocks. It exists for
the unit tests and for machines without pybullet; it is **not** the data the shipped weights
were trained on.

The rig comes from the plugin registry (``rig: pybullet``), never by import, and is used only if
it offers ``render_view``; the ``learned`` segmenter's ``train`` is this module's entry point.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, RGBDFrame

Progress = Callable[[str], None] | None

#: Classes whose IoU makes the mIoU (the questionable ones).
MIOU_CLASSES: tuple[str, ...] = ("plants", "water")

#: Default working size (width, height) of the network, px, and the training crop.
DEFAULT_SIZE: tuple[int, int] = (160, 120)
DEFAULT_CROP: tuple[int, int] | None = None


def _say(progress: Progress, msg: str) -> None:
    if progress is not None:
        progress(msg)


# ------------------------------------------------------------------------------------------
# evaluation
# ------------------------------------------------------------------------------------------


def confusion(pred: np.ndarray, truth: np.ndarray, n_classes: int = len(SEMANTIC_CLASSES)) -> np.ndarray:
    """(n, n) int64 confusion matrix, rows = truth class, columns = predicted class."""
    pred = np.asarray(pred, dtype=np.int64).ravel()
    truth = np.asarray(truth, dtype=np.int64).ravel()
    if pred.shape != truth.shape:
        raise ValueError(f"prediction and truth differ in size: {pred.size} vs {truth.size}")
    keep = (truth >= 0) & (truth < n_classes) & (pred >= 0) & (pred < n_classes)
    return np.bincount(truth[keep] * n_classes + pred[keep], minlength=n_classes * n_classes).reshape(n_classes, n_classes)


def iou_from_confusion(cm: np.ndarray, classes: Sequence[str] = SEMANTIC_CLASSES) -> dict[str, float]:
    """Per-class IoU = TP / (TP + FP + FN) (NaN for a class absent from truth and prediction), and
    ``miou``, the mean over :data:`MIOU_CLASSES` that are not NaN."""
    cm = np.asarray(cm, dtype=np.float64)
    tp = np.diag(cm)
    union = cm.sum(0) + cm.sum(1) - tp
    out: dict[str, float] = {}
    for i, c in enumerate(classes):
        out[c] = float(tp[i] / union[i]) if union[i] > 0 else float("nan")
    vals = [out[c] for c in MIOU_CLASSES if c in out and not math.isnan(out[c])]
    out["miou"] = float(np.mean(vals)) if vals else float("nan")
    return out


def evaluate(segmenter: Any, frames: Iterable[RGBDFrame]) -> dict[str, float]:
    """Per-class IoU of ``segmenter`` over held-out ``frames`` (each with ``truth``).

    IoU is accumulated over all pixels of all frames (one confusion matrix), per class of
    :data:`SEMANTIC_CLASSES`; ``miou`` is the mean over plants and water. Also returns
    ``pixel_accuracy`` and ``frames``.
    """
    n = len(SEMANTIC_CLASSES)
    cm = np.zeros((n, n), dtype=np.int64)
    count = 0
    for frame in frames:
        if frame.truth is None:
            raise ValueError("evaluate() needs frames with ground truth (frame.truth)")
        from terraprobe.plugins.segmenters.common import remap_classes

        seg = segmenter.segment(frame)
        truth = remap_classes(frame.truth, tuple(frame.classes), SEMANTIC_CLASSES)
        pred = remap_classes(seg.labels, tuple(seg.classes), SEMANTIC_CLASSES)
        cm += confusion(pred, truth, n)
        count += 1
    out = iou_from_confusion(cm)
    out["pixel_accuracy"] = float(np.trace(cm) / max(cm.sum(), 1))
    out["frames"] = count
    return out


# ------------------------------------------------------------------------------------------
# scenes and the rig
# ------------------------------------------------------------------------------------------

#: Size of the random scenes (m): x from -1 to SCENE_X, |y| up to SCENE_Y.
SCENE_X, SCENE_Y = 9.0, 4.0


def _area(rng: np.random.Generator, lo: float, hi: float, rmin: float, rmax: float) -> dict:
    """A random circle or box of half-size rmin..rmax (m), centre x in [lo, hi], inside the world."""
    if rng.random() < 0.5:
        r = float(rng.uniform(rmin, rmax))
        cx = float(rng.uniform(max(lo, -1.0 + r + 0.05), min(hi, SCENE_X - r - 0.05)))
        cy = float(rng.uniform(-SCENE_Y + r + 0.05, SCENE_Y - r - 0.05))
        return {"circle": [round(cx, 3), round(cy, 3), round(r, 3)]}
    hx, hy = (float(v) for v in rng.uniform(rmin, rmax, size=2))
    cx = float(rng.uniform(max(lo, -1.0 + hx + 0.05), min(hi, SCENE_X - hx - 0.05)))
    cy = float(rng.uniform(-SCENE_Y + hy + 0.05, SCENE_Y - hy - 0.05))
    return {"box": [round(cx - hx, 3), round(cy - hy, 3), round(cx + hx, 3), round(cy + hy, 3)]}


def _colour(rng: np.random.Generator, kind: str) -> list[float]:
    if kind == "green":  # a painted / mossy green, close to foliage hues
        c = [rng.uniform(0.05, 0.35), rng.uniform(0.35, 0.75), rng.uniform(0.05, 0.3)]
    elif kind == "blue":  # close to water hues
        c = [rng.uniform(0.05, 0.3), rng.uniform(0.2, 0.5), rng.uniform(0.5, 0.9)]
    else:  # grey / brown rock
        g = rng.uniform(0.3, 0.6)
        c = [g + rng.uniform(0, 0.1), g, g - rng.uniform(0, 0.1)]
    return [round(float(min(max(v, 0.0), 1.0)), 3) for v in c]


def random_scene_mission(rng: np.random.Generator, name: str = "segmenter-scene") -> Any:
    """A random mission for the simulated rig (:func:`terraprobe.sim.mission_schema.sim_mission`)
    for rendering training / evaluation frames.

    1-3 plant patches, 1-2 water patches, and 1-4 relief distractors (green rocks, green blocks,
    blue blocks, grey rocks, a ramp) spread over a 10 m x 8 m world.
    """
    from terraprobe.sim.mission_schema import sim_mission

    patches = []
    for i in range(int(rng.integers(1, 4))):
        patches.append({"name": f"plants{i}", "area": _area(rng, 0.5, SCENE_X - 1.0, 0.4, 1.4), "cover": "plants",
                        "ground": str(rng.choice(["hard", "soft", "collapsible"], p=[0.5, 0.35, 0.15]))})
    for i in range(int(rng.integers(1, 3))):
        patches.append({"name": f"water{i}", "area": _area(rng, 0.5, SCENE_X - 1.0, 0.4, 1.5), "cover": "water",
                        "ground": str(rng.choice(["hard", "pit"])), "depth": round(float(rng.uniform(0.05, 0.6)), 2)})
    order = rng.permutation(len(patches))
    patches = [patches[i] for i in order]
    relief = []
    for _ in range(int(rng.integers(1, 5))):
        kind = str(rng.choice(["green-block", "blue-block", "green-rocks", "grey-rocks", "grey-block"], p=[0.3, 0.3, 0.2, 0.1, 0.1]))
        colour = _colour(rng, kind.split("-")[0])
        what = kind.split("-")[1]
        if what == "block":
            area = _area(rng, 0.5, SCENE_X - 1.0, 0.15, 0.6)
            relief.append({"area": area, "kind": "block", "height": round(float(rng.uniform(0.1, 0.8)), 2), "color": colour})
        else:
            area = _area(rng, 0.5, SCENE_X - 1.0, 0.3, 0.9)
            if "box" in area:  # rock fields are round
                b = area["box"]
                area = {"circle": [round((b[0] + b[2]) / 2, 3), round((b[1] + b[3]) / 2, 3),
                                   round(min(b[2] - b[0], b[3] - b[1]) / 2, 3)]}
            relief.append({"area": area, "kind": "rocks", "height": round(float(rng.uniform(0.05, 0.2)), 2), "color": colour})
    doc = {
        "terraprobe": 1, "name": name, "seed": int(rng.integers(0, 2**31)),
        "world": {"bounds": [-1.0, -SCENE_Y, SCENE_X, SCENE_Y], "ground": "hard", "patches": patches, "relief": relief},
        "robot": {"start": [-0.5, 0.0, 0.0]},
        "goal": {"position": [SCENE_X - 0.5, 0.0]},
        # rendering only: a probe force above the robot's foot load keeps the rig from warning
        # that ground carrying the probe might not carry a foot (irrelevant to pictures)
        "probing": {"f_hard": 200.0},
    }
    return sim_mission(doc, strict=False)


def _rig_factory() -> Callable[[Any], Any] | None:
    """A callable mission -> rig with ``render_view``, or None when no such rig is installed.

    The rig comes from the plugin registry (``rig: pybullet``); whether the rig it builds can
    ``render_view`` is read from the factory or, for the built-in factory, from
    ``terraprobe.sim.rig.PybulletRig`` (imported by name here only, never by the core).
    """
    import importlib
    import importlib.util

    try:
        from terraprobe.plugin_manager import load_registry

        comp = load_registry(autoload=False).components["rig"].get("pybullet")
    except Exception:
        comp = None
    if comp is None:
        return None
    factory = comp.factory
    if not hasattr(factory, "render_view"):
        try:
            if importlib.util.find_spec("pybullet") is None:
                return None
            built = importlib.import_module("terraprobe.sim.rig").PybulletRig
        except Exception:
            return None
        if not hasattr(built, "render_view"):
            return None

    def make(mission: Any) -> Any:
        from terraprobe.plugins_api import PluginContext

        params_model = getattr(factory, "Params", None)
        params = params_model() if params_model is not None else {}
        return factory(params, PluginContext(mission=mission, seed=mission.seed, rng=np.random.default_rng(mission.seed)))

    return make


def rig_available() -> bool:
    """Whether a rig that can ``render_view`` is installed (the pybullet one)."""
    return _rig_factory() is not None


def _random_view(rng: np.random.Generator, mission: Any = None) -> tuple[list[float], list[float], list[float]]:
    """Eye (m), target (m) and light direction (unit vector towards the light) of one random view.

    The target is, with probability 0.75, near the centre of one of the mission's patches or
    relief items (so most frames hold plants, water or a distractor), else anywhere in the
    world; the eye stands 1.2-4.5 m away in a random direction, 0.35-1.2 m high (robot-mounted
    to raised viewpoints), inside the world.
    """
    world = None
    if mission is not None:
        from terraprobe.sim.mission_schema import sim_world

        world = sim_world(mission)
    x0, y0, x1, y1 = (world.bounds if world is not None else (-1.0, -SCENE_Y, SCENE_X, SCENE_Y))
    items = [] if world is None else [p.area for p in world.patches] + [r.area for r in world.relief]
    if items and rng.random() < 0.75:
        ax0, ay0, ax1, ay1 = items[int(rng.integers(len(items)))].bounds()
        tx = float(rng.uniform(ax0, ax1))
        ty = float(rng.uniform(ay0, ay1))
    else:
        tx, ty = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
    for _ in range(20):
        dist, az = float(rng.uniform(1.2, 4.5)), float(rng.uniform(0, 2 * math.pi))
        ex, ey = tx - dist * math.cos(az), ty - dist * math.sin(az)
        if x0 <= ex <= x1 and y0 <= ey <= y1:
            break
    else:
        ex, ey = float(np.clip(ex, x0, x1)), float(np.clip(ey, y0, y1))
    eye = [ex, ey, float(rng.uniform(0.35, 1.2))]
    target = [tx, ty, float(rng.uniform(-0.1, 0.15))]
    az, el = float(rng.uniform(0, 2 * math.pi)), float(rng.uniform(0.35, 1.45))
    light = [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
    return eye, target, light


def render_frames(n_frames: int, seed: int, *, views_per_scene: int = 12, source: str = "rig",
                  progress: Progress = None) -> list[RGBDFrame]:
    """``n_frames`` labelled frames: random scenes (:func:`random_scene_mission`), each seen from
    ``views_per_scene`` random viewpoints and light directions through the rig's ``render_view``.

    ``source="synthetic"`` returns :func:`synthetic_frames` instead (tests / no pybullet).
    """
    if source == "synthetic":
        return synthetic_frames(n_frames, seed)
    if source != "rig":
        raise ValueError(f"source must be 'rig' or 'synthetic', not {source!r}")
    make = _rig_factory()
    if make is None:
        raise RuntimeError(
            "no rig with render_view is installed (the pybullet rig, terraprobe[sim]); "
            "pass source='synthetic' for the numpy stand-in"
        )
    rng = np.random.default_rng(seed)
    frames: list[RGBDFrame] = []
    scene = 0
    t0 = time.perf_counter()
    while len(frames) < n_frames:
        mission = random_scene_mission(rng, name=f"segmenter-scene-{scene}")
        rig = make(mission)
        try:
            for _ in range(min(views_per_scene, n_frames - len(frames))):
                eye, target, light = _random_view(rng, mission)
                frame = rig.render_view(eye, target, light_direction=light)
                if frame.truth is None:
                    raise RuntimeError("the rig's render_view gave no truth image")
                frames.append(frame)
        finally:
            close = getattr(rig, "close", None)
            if close is not None:
                close()
        scene += 1
        if len(frames) == n_frames or scene % 10 == 0:
            _say(progress, f"rendered {len(frames)}/{n_frames} frames ({scene} scenes, {time.perf_counter() - t0:.0f} s)")
    return frames


def frames_to_arrays(frames: Sequence[RGBDFrame], size: tuple[int, int] | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack frames into (images (N,H,W,3) uint8, depths (N,H,W) float32 m, labels (N,H,W) uint8),
    resized to ``size`` = (width, height) when given (area for colour, nearest for depth/labels)."""
    from terraprobe.plugins.segmenters.common import remap_classes

    imgs, deps, labs = [], [], []
    for f in frames:
        rgb, depth = np.asarray(f.rgb), np.asarray(f.depth, dtype=np.float32)
        lab = remap_classes(f.truth, tuple(f.classes), SEMANTIC_CLASSES)
        if size is not None and (rgb.shape[1], rgb.shape[0]) != tuple(size):
            import cv2

            rgb = cv2.resize(rgb, tuple(size), interpolation=cv2.INTER_AREA)
            depth = cv2.resize(np.nan_to_num(depth, nan=0.0, posinf=0.0, neginf=0.0), tuple(size), interpolation=cv2.INTER_NEAREST)
            lab = cv2.resize(lab, tuple(size), interpolation=cv2.INTER_NEAREST)
        imgs.append(rgb)
        deps.append(depth)
        labs.append(lab)
    return np.stack(imgs), np.stack(deps), np.stack(labs).astype(np.uint8)


def render_dataset(n_frames: int, seed: int, *, size: tuple[int, int] | None = None, source: str = "rig",
                   views_per_scene: int = 12, progress: Progress = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(images, depths, labels) of ``n_frames`` rendered frames; see :func:`render_frames`."""
    frames = render_frames(n_frames, seed, views_per_scene=views_per_scene, source=source, progress=progress)
    return frames_to_arrays(frames, size)


# ------------------------------------------------------------------------------------------
# synthetic stand-in (tests, development; NOT the training data of the shipped weights)
# ------------------------------------------------------------------------------------------


def _look_at_pose(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """4x4 map <- optical frame (z forward, x right, y down) looking from eye at target."""
    z = target - eye
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye
    return pose


def _value_noise(rng: np.random.Generator, shape: tuple[int, int], cell: float) -> np.ndarray:
    import cv2

    h, w = shape
    small = rng.random((max(2, int(h / cell) + 2), max(2, int(w / cell) + 2))).astype(np.float32)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)


def synthetic_frames(n_frames: int, seed: int, width: int = 320, height: int = 240) -> list[RGBDFrame]:
    """Synthetic labelled RGB-D frames (numpy + OpenCV drawing; no physics engine).

    A camera 0.4-1.1 m above a flat ground plane looks down 10-40 degrees; the ground is brown or
    grey noise. Plant patches are ellipses on the ground packed with small green leaves (shaded,
    labelled plants leaf by leaf); water patches are flat blue ellipses with a soft reflection
    gradient; distractors are flat green and blue blocks standing on the ground (their depth is
    that of a vertical face) and smooth green rocks. **For tests and development only.**
    """
    import cv2

    rng = np.random.default_rng(seed)
    f = 277.0 * width / 320  # 60 degrees horizontal FOV, as the terrain benchmark
    k = CameraIntrinsics(fx=f, fy=f, cx=width / 2, cy=height / 2, width=width, height=height)
    u = (np.arange(width) + 0.5 - k.cx) / k.fx
    v = (np.arange(height) + 0.5 - k.cy) / k.fy
    uu, vv = np.meshgrid(u, v)
    frames = []
    for i in range(n_frames):
        cam_h = rng.uniform(0.4, 1.1)
        pitch = math.radians(rng.uniform(10, 40))
        eye = np.array([0.0, 0.0, cam_h])
        target = eye + np.array([math.cos(pitch), 0.0, -math.sin(pitch)])
        pose = _look_at_pose(eye, target)
        rays = pose[:3, :3] @ np.stack([uu.ravel(), vv.ravel(), np.ones(uu.size)])  # map-frame, depth-1 rays
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -cam_h / rays[2]  # depth at which each ray meets z = 0
        hit = t > 0  # the ray meets the ground (beyond max_range: seen, but no depth return)
        depth = np.where(hit & (t < k.max_range), t, 0.0).reshape(height, width).astype(np.float32)
        t = np.where(hit, np.minimum(t, 1e3), 0.0)
        gx = (eye[0] + t * rays[0]).reshape(height, width)
        gy = (eye[1] + t * rays[1]).reshape(height, width)
        ground_mask = hit.reshape(height, width)

        # ground colour: brown / grey with two octaves of noise; sky above the horizon
        base = rng.choice([np.array([120, 95, 70]), np.array([110, 110, 105]), np.array([140, 120, 90])]) * rng.uniform(0.7, 1.2)
        n1 = _value_noise(rng, (height, width), 6) - 0.5
        n2 = _value_noise(rng, (height, width), 2) - 0.5
        img = base[None, None, :] * (1 + 0.35 * n1[..., None] + 0.2 * n2[..., None])
        sky = np.array([170, 190, 215]) * rng.uniform(0.8, 1.1)
        img[~ground_mask] = sky
        labels = np.zeros((height, width), np.uint8)

        def ground_ellipse() -> np.ndarray:
            cx, cy = rng.uniform(1.0, 4.5), rng.uniform(-1.5, 1.5)
            a, b = rng.uniform(0.3, 1.0), rng.uniform(0.3, 1.0)
            th = rng.uniform(0, math.pi)
            dx, dy = gx - cx, gy - cy
            xr, yr = dx * math.cos(th) + dy * math.sin(th), -dx * math.sin(th) + dy * math.cos(th)
            return ground_mask & ((xr / a) ** 2 + (yr / b) ** 2 <= 1)

        for _ in range(int(rng.integers(0, 3))):  # water
            m = ground_ellipse()
            col = np.array([rng.uniform(20, 70), rng.uniform(60, 120), rng.uniform(140, 220)])
            grad = (1 + 0.25 * (np.arange(height)[:, None] / height - 0.5)) * np.ones((1, width))
            img[m] = (col[None, :] * grad[m][:, None]) * rng.uniform(0.8, 1.1)
            labels[m] = 2
        for _ in range(int(rng.integers(0, 3))):  # plants: leaves packed inside a ground ellipse
            m = ground_ellipse()
            ys, xs = np.nonzero(m)
            if len(ys) == 0:
                continue
            leaf = np.zeros((height, width), np.uint8)
            shade = np.zeros((height, width), np.float32)
            for _ in range(min(len(ys) // 12 + 5, 600)):
                j = rng.integers(len(ys))
                scale = 1.0 / max(depth[ys[j], xs[j]], 0.5)
                ax = (int(max(1, rng.uniform(2, 6) * scale * width / 320)), int(max(1, rng.uniform(1, 3) * scale * width / 320)))
                s = float(rng.uniform(0.4, 1.0))
                cv2.ellipse(leaf, (int(xs[j]), int(ys[j])), ax, float(rng.uniform(0, 180)), 0, 360, 255, -1)
                cv2.ellipse(shade, (int(xs[j]), int(ys[j])), ax, float(rng.uniform(0, 180)), 0, 360, s, -1)
            lm = (leaf > 0) & m
            green = np.array([rng.uniform(30, 80), rng.uniform(110, 190), rng.uniform(20, 60)])
            img[lm] = green[None, :] * shade[lm][:, None] * (1 + 0.2 * n2[lm][:, None])
            labels[lm] = 1
        for _ in range(int(rng.integers(0, 4))):  # distractors: flat blocks / smooth green rocks
            kind = rng.choice(["green-block", "blue-block", "green-rock"])
            cx, cy = int(rng.integers(0, width)), int(rng.integers(height // 3, height))
            d = float(depth[cy, cx]) if depth[cy, cx] > 0 else 3.0
            col = (np.array([rng.uniform(30, 90), rng.uniform(110, 200), rng.uniform(20, 70)]) if "green" in kind
                   else np.array([rng.uniform(20, 70), rng.uniform(60, 120), rng.uniform(140, 220)]))
            mask = np.zeros((height, width), np.uint8)
            size = rng.uniform(0.2, 0.7) * f / d
            if kind.endswith("block"):
                hh = rng.uniform(0.2, 0.8) * f / d
                cv2.rectangle(mask, (int(cx - size / 2), int(cy - hh)), (int(cx + size / 2), cy), 1, -1)
                shade = 1.0 + 0.1 * (np.arange(width)[None, :] - cx) / max(size, 1)
                zface = d
            else:
                cv2.ellipse(mask, (cx, cy), (int(size / 2) + 1, int(size / 4) + 1), 0, 180, 360, 1, -1)
                shade = 1.0 - 0.3 * (np.arange(height)[:, None] - cy) / max(size, 1) + 0 * np.arange(width)[None, :]
                zface = d
            mb = mask.astype(bool)
            img[mb] = col[None, :] * np.broadcast_to(shade, (height, width))[mb][:, None]
            depth[mb] = np.minimum(np.where(depth[mb] > 0, depth[mb], np.inf), zface)
            labels[mb] = 0
        rgb = np.clip(img + rng.normal(0, 2.0, img.shape), 0, 255).astype(np.uint8)
        frames.append(RGBDFrame(rgb=rgb, depth=depth, intrinsics=k, camera_pose=pose, stamp=float(i), truth=labels))
    return frames


# ------------------------------------------------------------------------------------------
# training
# ------------------------------------------------------------------------------------------


def frames_to_planes(frames: Sequence[RGBDFrame], inputs: Sequence[str], size: tuple[int, int],
                     depth_scale: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """Network inputs (N, C, h, w) float16 and soft labels (N, n_classes, h, w) float16 of
    ``frames`` at ``size``: the inputs computed exactly as the ``learned`` segmenter computes
    them at inference, the labels the area-averaged one-hot truth (the fraction of each class
    under every working pixel; the segmenter upsamples its logits bilinearly to the frame)."""
    import torch
    import torch.nn.functional as F

    from terraprobe.plugins.segmenters.common import remap_classes
    from terraprobe.plugins.segmenters.features import input_planes

    n_cls = len(SEMANTIC_CLASSES)
    xs = np.empty((len(frames), len(inputs), size[1], size[0]), np.float16)
    ys = np.empty((len(frames), n_cls, size[1], size[0]), np.float16)
    for i, f in enumerate(frames):
        if f.truth is None:
            raise ValueError(f"training frame {i} has no truth")
        xs[i] = input_planes(f, inputs, size, depth_scale)
        t = torch.from_numpy(remap_classes(f.truth, tuple(f.classes), SEMANTIC_CLASSES).astype(np.int64))
        onehot = F.one_hot(t, n_cls).permute(2, 0, 1)[None].float()
        ys[i] = F.adaptive_avg_pool2d(onehot, (size[1], size[0]))[0].numpy() if tuple(t.shape) != (size[1], size[0]) \
            else onehot[0].numpy()
    return xs, ys


def train(out_path: str | Path, n_frames: int = 1800, epochs: int = 36, seed: int = 0, *,
          size: tuple[int, int] = DEFAULT_SIZE, crop: tuple[int, int] | None = DEFAULT_CROP, source: str = "rig",
          batch_size: int = 16, lr: float = 4e-3,
          width: int = 16, inputs: Sequence[str] | None = None, val_frames: int = 48, max_steps: int | None = None,
          views_per_scene: int = 12, frames: Sequence[RGBDFrame] | None = None,
          progress: Progress = None, segmenter: Callable[[dict], Any] | None = None) -> dict[str, Any]:
    """Render ``n_frames`` training frames (seed ``seed``), train the FCN for ``epochs`` epochs
    and write the weights to ``out_path``; returns metrics.

    CLI mapping: ``--out`` -> ``out_path``, ``--frames`` -> ``n_frames``, ``--epochs`` ->
    ``epochs``, ``--seed`` -> ``seed``; ``progress`` receives one line of text per step of
    interest (pass ``print``). Deterministic: the same arguments (and torch thread count) give
    the same weights and losses. Validation frames are rendered with seed ``seed + 1_000_003``.

    ``size`` is the (width, height) the network works at (frames are resized to it, in training
    and at inference); ``crop`` = (width, height) trains on one random window of that size per
    batch, which keeps a step cheap while the network learns at the finer ``size`` (None: whole
    frames).

    ``inputs``: the input planes (default
    :data:`terraprobe.plugins.segmenters.weights.DEFAULT_INPUTS`: colour, depth, height,
    normal z). ``frames`` supplies labelled frames directly (e.g. from your own robot; skips
    rendering and validation); ``max_steps`` stops after that many optimiser steps (tests).

    Returned metrics: ``losses`` (mean loss per epoch), ``final_loss``, ``steps``,
    ``train_seconds``, ``render_seconds``, ``val`` (per-class IoU on the validation frames, scored
    by ``segmenter({"weights": out})``, by default the registry's ``learned``; absent when
    ``val_frames`` is 0 or ``frames`` was given), ``out`` (path).
    """
    import torch
    import torch.nn.functional as F

    from terraprobe.plugins.segmenters import _net
    from terraprobe.plugins.segmenters.weights import DEFAULT_INPUTS, save_weights

    inputs = tuple(DEFAULT_INPUTS if inputs is None else inputs)
    size = (int(size[0]), int(size[1]))
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    given = frames is not None
    if frames is None:
        _say(progress, f"rendering {n_frames} training frames (seed {seed}, source {source})")
        frames = render_frames(n_frames, seed, source=source, views_per_scene=views_per_scene, progress=progress)
    depth_scale = 6.0
    x_np, y_np = frames_to_planes(frames, inputs, size, depth_scale)
    render_s = time.perf_counter() - t0
    x_all, y_all = torch.from_numpy(x_np), torch.from_numpy(y_np)
    colour = [i for i, name in enumerate(inputs) if name in ("r", "g", "b")]
    n = x_all.shape[0]
    freq = y_np.astype(np.float64).sum(axis=(0, 2, 3)) + 1.0
    weights = torch.tensor((freq.sum() / freq) ** 0.5, dtype=torch.float32)
    weights = weights / weights.mean()
    model = _net.TinyFCN(in_channels=len(inputs), n_classes=len(SEMANTIC_CLASSES), width=width)
    opt = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=1e-4)
    steps_per_epoch = max(1, math.ceil(n / batch_size))
    total = steps_per_epoch * epochs if max_steps is None else min(max_steps, steps_per_epoch * epochs)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=max(total, 1), pct_start=0.15)
    losses: list[float] = []
    step = 0
    t1 = time.perf_counter()
    model.train()
    _say(progress, f"training on {n} frames at {size[0]}x{size[1]}, inputs {','.join(inputs)}, {total} steps")
    for epoch in range(epochs):
        order = rng.permutation(n)
        epoch_loss, seen = 0.0, 0
        for b in range(steps_per_epoch):
            if step >= total:
                break
            idx = torch.from_numpy(order[b * batch_size:(b + 1) * batch_size])
            xb, yb = x_all[idx].float(), y_all[idx].float()
            if crop is not None:  # one random window per batch (the network is fully convolutional)
                cw, ch = min(crop[0], size[0]), min(crop[1], size[1])
                ox, oy = int(rng.integers(0, size[0] - cw + 1)), int(rng.integers(0, size[1] - ch + 1))
                xb, yb = xb[..., oy:oy + ch, ox:ox + cw], yb[..., oy:oy + ch, ox:ox + cw]
            flip = torch.from_numpy(rng.random(len(idx)) < 0.5)
            xb[flip], yb[flip] = xb[flip].flip(-1), yb[flip].flip(-1)
            if colour:
                gain = torch.from_numpy(rng.uniform(0.75, 1.25, size=(len(idx), 1, 1, 1)).astype(np.float32))
                xb[:, colour] = (xb[:, colour] * gain).clamp_(0, 1)
            loss = F.cross_entropy(model(xb), yb, weight=weights)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            step += 1
            epoch_loss += float(loss.detach()) * len(idx)
            seen += len(idx)
        if seen:
            losses.append(epoch_loss / seen)
            _say(progress, f"epoch {epoch + 1}/{epochs}: loss {losses[-1]:.4f} ({step} steps, {time.perf_counter() - t1:.0f} s)")
        if step >= total:
            break
    train_s = time.perf_counter() - t1
    meta = {"seed": seed, "n_frames": n, "epochs": epochs, "steps": step, "source": "frames" if given else source,
            "size": list(size), "crop": list(crop) if crop is not None else None, "inputs": list(inputs), "final_loss": losses[-1] if losses else None}
    out = save_weights(out_path, model.eval(), inputs=inputs, depth_scale=depth_scale, size=size, meta=meta)
    metrics: dict[str, Any] = {"losses": losses, "final_loss": losses[-1] if losses else float("nan"), "steps": step,
                               "train_seconds": train_s, "render_seconds": render_s, "out": str(out)}
    if not given and val_frames > 0:
        val = render_frames(val_frames, seed + 1_000_003, source=source, views_per_scene=views_per_scene)
        if segmenter is None:  # the installed ``learned`` segmenter, found by name like the rig
            from terraprobe.plugin_manager import load_registry

            segmenter = load_registry(autoload=False).get("segmenter", "learned").factory
        metrics["val"] = evaluate(segmenter({"weights": str(out)}), val)
        _say(progress, "validation IoU: " + ", ".join(f"{k} {v:.3f}" for k, v in metrics["val"].items() if k != "frames"))
    return metrics
