"""The map frame kept continuous across odometry jumps (REP 105: ``odom`` must not jump; a
correction belongs in ``map -> odom``).

:class:`MapFrameRig` wraps the mission's rig; the behaviours, the plugins and the runner all
see the robot through it. Until a jump it changes nothing. When the runner's safety monitor
finds the base moved faster than it can walk (``terraprobe.runner``), it calls
:meth:`MapFrameRig.absorb`: the correction ``map <- odom`` is set so that the robot is where it
was before the jump, and everything built in the map frame (the terrain maps, the probed
regions, the goal) stays where it was relative to the robot. Frames captured up to the jump
are withheld, since their camera pose may be on either side of it.
"""

from __future__ import annotations

import dataclasses
import math
import numpy as np

from terraprobe.rig import ArmStatus, GroundTruth, Rig, RigWrapper
from terraprobe.types import Pose2D, RGBDFrame, RobotState


@dataclasses.dataclass(frozen=True)
class Planar:
    """A planar rigid transform: rotate by ``yaw`` (rad), then translate by (``x``, ``y``) (m)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    @property
    def identity(self) -> bool:
        return self.x == 0.0 and self.y == 0.0 and self.yaw == 0.0

    def apply(self, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return self.x + c * x - s * y, self.y + s * x + c * y

    def inverse(self) -> Planar:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Planar(-(c * self.x + s * self.y), s * self.x - c * self.y, -self.yaw)

    def then(self, other: Planar) -> Planar:
        """``other`` after ``self`` (``other.apply(self.apply(p))``)."""
        x, y = other.apply(self.x, self.y)
        return Planar(x, y, self.yaw + other.yaw)

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous transform (about the z axis)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        m = np.eye(4)
        m[:2, :2] = [[c, -s], [s, c]]
        m[:2, 3] = [self.x, self.y]
        return m

    @staticmethod
    def of(pose: Pose2D) -> Planar:
        return Planar(float(pose.x), float(pose.y), float(pose.yaw))


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


class MapFrameRig(RigWrapper):
    """``rig`` seen in the map frame: its odometry composed with the correction ``map <- odom``
    (identity until :meth:`absorb`). Rig extras (``press_force_limit``, ...) pass through."""

    def __init__(self, rig: Rig):
        super().__init__(rig)
        self.correction = Planar()
        #: Frames captured at or before this mission time (s) are withheld (see :meth:`absorb`).
        self.withhold_until: float | None = None
        self._last_frame: RGBDFrame | None = None

    def absorb(self, position: tuple[float, float], now: float) -> tuple[float, float]:
        """Odometry jumped: move the correction so the robot's map-frame position is
        ``position`` (m; where it would be had odometry not jumped) and withhold frames captured
        up to ``now`` (s). Heading is left as odometry says (a jump in position says nothing of
        heading). Returns the correction's move (dx, dy), m."""
        seen = self._to_map(self.inner.state().pose)
        move = (float(position[0] - seen.x), float(position[1] - seen.y))
        self.correction = self.correction.then(Planar(*move))
        self.withhold_until = now
        return move

    def _to_map(self, pose: Pose2D) -> Pose2D:
        if self.correction.identity:
            return pose
        x, y = self.correction.apply(pose.x, pose.y)
        return Pose2D(x, y, _wrap(pose.yaw + self.correction.yaw))

    # --- what is measured: odometry, camera, arm tip ----------------------------------------
    def state(self) -> RobotState:
        s = self.inner.state()
        return s if self.correction.identity else dataclasses.replace(s, pose=self._to_map(s.pose))

    def frame(self) -> RGBDFrame:
        frame = self.inner.frame()
        if self.withhold_until is not None and frame.stamp <= self.withhold_until:
            if self._last_frame is not None:
                return self._last_frame  # no new stamp: to the robot, no new frame yet
        elif not self.correction.identity:
            frame = dataclasses.replace(frame, camera_pose=self.correction.matrix() @ np.asarray(frame.camera_pose))
        self._last_frame = frame
        return frame

    def arm_status(self) -> ArmStatus:
        s = self.inner.arm_status()
        if self.correction.identity:
            return s
        x, y = self.correction.apply(s.tip[0], s.tip[1])
        return dataclasses.replace(s, tip=(x, y, s.tip[2]))

    # --- what is commanded or asked in the map frame -------------------------------------------
    def arm_probe(self, target: tuple[float, float]) -> None:
        self.inner.arm_probe(target if self.correction.identity else self.correction.inverse().apply(*target))

    def ground_truth(self, x: float, y: float) -> GroundTruth | None:
        if not self.correction.identity:
            x, y = self.correction.inverse().apply(x, y)
        return self.inner.ground_truth(x, y)
