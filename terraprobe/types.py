"""Plain data passed between the rig, the segmenters and the terrain pipeline.

Frames follow REP 103/105: ``map`` is fixed with z up, ``base`` has x forward and y left. The
camera pose is the pose of the *optical* frame (z forward along the view axis, x right, y down).
All units are SI: metres, radians, seconds, newtons.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Semantic classes every built-in component knows. Index 0 is "no class".
SEMANTIC_CLASSES: tuple[str, ...] = ("none", "plants", "water")


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a ``width`` x ``height`` image (focal lengths and centre in px)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    min_range: float = 0.2  # m, nearest valid depth
    max_range: float = 6.0  # m, farthest valid depth


@dataclass(frozen=True)
class RGBDFrame:
    """One synchronised colour + depth image.

    ``depth`` is the z-distance along the optical axis in metres (float32); 0, NaN, inf and values
    outside ``[min_range, max_range]`` mean "no return". ``camera_pose`` is the 4x4 homogeneous
    transform map <- camera optical frame. ``truth`` is an optional ground-truth class-index image
    (indices into ``classes``) that simulated rigs provide for the oracle segmenter and for
    evaluation; a real camera leaves it ``None``.
    """

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, m
    intrinsics: CameraIntrinsics
    camera_pose: np.ndarray  # (4, 4) float64, map <- optical
    stamp: float  # s, mission clock
    truth: np.ndarray | None = None  # (H, W) uint8 class indices
    classes: tuple[str, ...] = SEMANTIC_CLASSES


@dataclass(frozen=True)
class Segmentation:
    """A label image: ``labels[v, u]`` indexes ``classes`` (0 = no questionable class).

    ``sure`` (optional, (H, W) bool) marks the pixels whose label the segmenter stands behind;
    the terrain maps read the others as class 0 (None: every pixel is sure). A questionable
    class is a claim the robot must pay for with a press: only sure pixels make it."""

    labels: np.ndarray  # (H, W) uint8
    classes: tuple[str, ...] = SEMANTIC_CLASSES
    sure: np.ndarray | None = None  # (H, W) bool


@dataclass(frozen=True)
class Pose2D:
    """Planar pose in the map frame: position (m) and yaw (rad, counter-clockwise from +x)."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class RobotState:
    """What the rig reports about the robot base each tick."""

    pose: Pose2D
    z: float  # m, trunk height above the map origin
    roll: float  # rad
    pitch: float  # rad
    speed: float  # m/s, planar speed of the base
    stamp: float  # s, mission clock


@dataclass(frozen=True)
class ForceSample:
    """One reading of the probe's force sensor: normal force (N) at ``stamp`` (s)."""

    stamp: float
    force_n: float
    valid: bool = True


@dataclass(frozen=True)
class Fall:
    """Why the rig considers the robot fallen (trunk drop, tilt or trunk contact)."""

    stamp: float  # s
    reason: str
    position: tuple[float, float] = (0.0, 0.0)  # m, map frame


@dataclass
class Path:
    """A planned path: ``points`` (N, 2) in the map frame (m), ``cost`` in the planner's units."""

    points: np.ndarray
    cost: float
    meta: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Path length in metres."""
        if len(self.points) < 2:
            return 0.0
        return float(np.sum(np.linalg.norm(np.diff(self.points, axis=0), axis=1)))
