"""The robot as the mission sees it: sensors, locomotion, probing arm, clock.

The core never imports ``terraprobe.sim``; it talks to a :class:`Rig`, which the pybullet rig
implements and a real robot can implement too (register it with the ``terraprobe_rigs`` hook).
Every time is on the mission clock (simulated time in simulation), in seconds.
"""

from __future__ import annotations

import enum
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from terraprobe.types import Fall, ForceSample, RGBDFrame, RobotState


class ArmPhase(enum.Enum):
    """Where the probing arm is in its motion (paper 5.3: yaw, pitch down, hold, retract)."""

    STOWED = "stowed"
    AIMING = "aiming"  # yawing to the target
    PRESSING = "pressing"  # pitching down the pre-defined motion
    HOLDING = "holding"  # holding the pressed pose while the force window fills
    RETRACTING = "retracting"
    FAULT = "fault"  # the target is out of reach or the arm failed


@dataclass(frozen=True)
class ArmStatus:
    """Arm phase plus the tip position in the map frame (m) and a human-readable detail.

    ``travel`` is how far (m, downwards) the tip has moved past its first contact with the
    ground in this press, from the arm's joint angles and motor, not from the force sensor; it is
    ``inf`` when the press ended without finding ground, None while no press is under way (or
    on a rig that cannot tell). It is what a force reading is checked against: a tip that met
    the ground and stopped was held up by it; one that went on met little or nothing."""

    phase: ArmPhase
    tip: tuple[float, float, float]
    detail: str = ""
    travel: float | None = None


@dataclass(frozen=True)
class GroundTruth:
    """What lies under a point, for evaluation only (simulated rigs): patch name and material."""

    patch: str | None  # None: plain ground outside every patch
    cover: str  # none | plants | water
    ground: str  # hard | soft | collapsible | pit


class Rig(ABC):
    """A robot with an RGB-D camera, planar locomotion and a 2-DoF force-sensing probe arm."""

    #: The rig's control period is free; the runner steps it by the mission's tick period.

    @property
    @abstractmethod
    def time(self) -> float:
        """Mission clock (s)."""

    @abstractmethod
    def step(self, duration: float) -> None:
        """Advance the rig by ``duration`` seconds, executing the current commands."""

    @abstractmethod
    def state(self) -> RobotState:
        """The base's current pose and motion."""

    @abstractmethod
    def frame(self) -> RGBDFrame:
        """The newest RGB-D frame. Its ``stamp`` and ``camera_pose`` are those of its capture,
        which may lie before :attr:`time` (a camera delivers frames with some latency); asked
        again before a newer frame arrives, a rig may return the same frame."""

    @abstractmethod
    def set_velocity(self, forward: float, yaw_rate: float) -> None:
        """Command planar motion in the base frame: forward speed (m/s), yaw rate (rad/s)."""

    @abstractmethod
    def stop(self) -> None:
        """Stand still (zero velocity), legs keep carrying the robot."""

    @property
    @abstractmethod
    def peak_foot_load(self) -> float:
        """The largest sustained normal load one foot puts on the ground while walking (N)."""

    # --- probing arm -----------------------------------------------------------------------
    @abstractmethod
    def arm_probe(self, target: tuple[float, float]) -> None:
        """Start the probing motion at ``target`` (map frame, m): yaw, pitch down, hold."""

    @abstractmethod
    def arm_retract(self) -> None:
        """Retract and stow the arm (safe to call in any phase, idempotent)."""

    @abstractmethod
    def arm_status(self) -> ArmStatus:
        """The arm's current phase and tip position."""

    @abstractmethod
    def arm_reach(self) -> tuple[float, float]:
        """The band of horizontal distances from the base centre the tip can press (m)."""

    @abstractmethod
    def tip_samples(self, since: float) -> list[ForceSample]:
        """Raw tip normal-force samples (N) with stamps strictly after ``since`` (s)."""

    # --- safety and evaluation -------------------------------------------------------------
    @abstractmethod
    def fall(self) -> Fall | None:
        """The fall, once the robot has fallen (trunk drop, tilt, trunk contact); else None."""

    def ground_truth(self, x: float, y: float) -> GroundTruth | None:
        """What lies under (x, y) in the map frame; None when the rig cannot know (real robot)."""
        return None

    def close(self) -> None:
        """Release the rig's resources. Idempotent."""


class RigWrapper(Rig):
    """A rig that passes every call to ``inner``, the rig it wraps: subclasses override what
    they change (a faulted camera, a corrected pose). Rig extras the wrapped rig has
    (``press_force_limit``, ...) pass through as attributes."""

    def __init__(self, inner: Rig):
        self.inner = inner

    @property
    def time(self) -> float:
        return self.inner.time

    def step(self, duration: float) -> None:
        self.inner.step(duration)

    def state(self) -> RobotState:
        return self.inner.state()

    def frame(self) -> RGBDFrame:
        return self.inner.frame()

    def set_velocity(self, forward: float, yaw_rate: float) -> None:
        self.inner.set_velocity(forward, yaw_rate)

    def stop(self) -> None:
        self.inner.stop()

    @property
    def peak_foot_load(self) -> float:
        return self.inner.peak_foot_load

    def arm_probe(self, target: tuple[float, float]) -> None:
        self.inner.arm_probe(target)

    def arm_retract(self) -> None:
        self.inner.arm_retract()

    def arm_status(self) -> ArmStatus:
        return self.inner.arm_status()

    def arm_reach(self) -> tuple[float, float]:
        return self.inner.arm_reach()

    def tip_samples(self, since: float) -> list[ForceSample]:
        return self.inner.tip_samples(since)

    def fall(self) -> Fall | None:
        return self.inner.fall()

    def ground_truth(self, x: float, y: float) -> GroundTruth | None:
        return self.inner.ground_truth(x, y)

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (during __init__): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)
