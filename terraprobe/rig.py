"""The robot as the mission sees it: a few small capabilities, which a :class:`Rig` sums.

The core never imports ``terraprobe.sim``; it talks to a :class:`Rig`, which the pybullet rig
implements and a real robot can implement too (register it with the ``terraprobe_rigs`` hook).
The capabilities: :class:`Clock`; :class:`Base` (motion commands that hold until a deadline, the
body's :class:`Footprint` and :class:`SpeedLimits`); :class:`Camera`; :class:`Arm` with its
force stream; :class:`GroundTruthSource` (simulated rigs only). Code that needs one capability
takes that one. Every time is on the mission clock (simulated time in simulation), in seconds.
"""

from __future__ import annotations

import enum
import math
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
    #: m from the point to its patch's border (how deep inside it lies); None outside every
    #: patch or when the rig does not know
    edge_m: float | None = None


#: s of mission time a velocity command holds when it names no deadline: two and a half ticks
#: at the paper's 5 Hz, so one late tick does not stop the robot and a stalled one does.
COMMAND_TIMEOUT_S = 0.5


@dataclass(frozen=True)
class Footprint:
    """The robot's body on the ground (m), stated by the rig and used by everything that keeps
    the robot off cells. ``radius``: the disk about the base centre that the feet cover while
    walking; lethal cells are inflated by it and every step is tested with it. ``length`` x
    ``width``: the box that holds the trunk, the legs and the stowed arm as they move (seen from
    above), ``length`` along the base's x axis, its centre ``offset`` m ahead of the base centre
    (negative: behind). Nothing but the feet may touch the world, so no step, and no turn on the
    spot, may sweep this box over relief (:meth:`terraprobe.safety.SafetyMonitor.body_problem`)."""

    radius: float
    length: float
    width: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        for name in ("radius", "length", "width"):
            value = getattr(self, name)
            if not 0 < value < 10:
                raise ValueError(f"footprint {name} must lie in (0, 10) m, got {value!r}")
        if not abs(self.offset) < self.length / 2:
            raise ValueError(f"footprint offset must lie within the box (|offset| < length / 2), got {self.offset!r}")

    @property
    def swept_radius(self) -> float:
        """m: the circle the body box sweeps turning on the spot about the base centre (its
        farthest corner; Nav2's circumscribed radius)."""
        return math.hypot(abs(self.offset) + self.length / 2, self.width / 2)


@dataclass(frozen=True)
class SpeedLimits:
    """The fastest the base may be commanded: forward speed (m/s, either way), yaw rate (rad/s)."""

    forward: float
    yaw_rate: float

    def clip(self, forward: float, yaw_rate: float) -> tuple[float, float]:
        """``(forward, yaw_rate)`` clipped to the limits, signs kept."""
        return (min(self.forward, max(-self.forward, forward)), min(self.yaw_rate, max(-self.yaw_rate, yaw_rate)))


class Clock(ABC):
    """The mission clock, and the one way it advances."""

    @property
    @abstractmethod
    def time(self) -> float:
        """Mission clock (s)."""

    @abstractmethod
    def step(self, duration: float) -> None:
        """Advance the rig by ``duration`` seconds, executing the current commands."""


class Base(ABC):
    """Planar locomotion: the base's state, velocity commands that hold until a deadline, the
    body's footprint and speed limits, and whether it fell.

    A velocity command holds until its deadline: a rig stops the base by itself when no fresh
    command has come by then (the cmd_vel watchdog of every real robot driver), so a slow or
    stalled tick never leaves the robot walking on what it saw long ago."""

    @property
    @abstractmethod
    def footprint(self) -> Footprint:
        """The robot's body on the ground (m)."""

    @property
    @abstractmethod
    def speed_limits(self) -> SpeedLimits:
        """The fastest the base may be commanded."""

    @abstractmethod
    def state(self) -> RobotState:
        """The base's current pose and motion."""

    @abstractmethod
    def set_velocity(self, forward: float, yaw_rate: float, deadline: float | None = None) -> None:
        """Command planar motion in the base frame: forward speed (m/s), yaw rate (rad/s), until
        mission time ``deadline`` (s; None: now + :data:`COMMAND_TIMEOUT_S`). Past the deadline
        with no newer command the rig stops the base."""

    @abstractmethod
    def stop(self) -> None:
        """Stand still (zero velocity), legs keep carrying the robot."""

    @property
    @abstractmethod
    def peak_foot_load(self) -> float:
        """The largest sustained normal load one foot puts on the ground while walking (N)."""

    @abstractmethod
    def fall(self) -> Fall | None:
        """The fall, once the robot has fallen (trunk drop, tilt, trunk contact); else None."""


class Camera(ABC):
    """The RGB-D camera."""

    @abstractmethod
    def frame(self) -> RGBDFrame:
        """The newest RGB-D frame. Its ``stamp`` and ``camera_pose`` are those of its capture,
        which may lie before the clock's time (a camera delivers frames with some latency);
        asked again before a newer frame arrives, a rig may return the same frame."""


class Arm(ABC):
    """The 2-DoF force-sensing probe arm (paper 5.3) and its raw force stream."""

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


class GroundTruthSource:
    """What lies under a point: simulated rigs only, for evaluation, never for decisions."""

    def ground_truth(self, x: float, y: float) -> GroundTruth | None:
        """What lies under (x, y) in the map frame; None when the rig cannot know (real robot)."""
        return None


class Rig(Clock, Base, Camera, Arm, GroundTruthSource):
    """A robot with every capability: clock, base, RGB-D camera, probe arm, and (simulated rigs)
    ground truth. The runner steps it by the mission's tick period."""

    def command_deadline(self, deadline: float | None) -> float:
        """Until when (mission time, s) a command given now with ``deadline`` holds."""
        return self.time + COMMAND_TIMEOUT_S if deadline is None else float(deadline)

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

    @property
    def footprint(self) -> Footprint:
        return self.inner.footprint

    @property
    def speed_limits(self) -> SpeedLimits:
        return self.inner.speed_limits

    def step(self, duration: float) -> None:
        self.inner.step(duration)

    def state(self) -> RobotState:
        return self.inner.state()

    def frame(self) -> RGBDFrame:
        return self.inner.frame()

    def set_velocity(self, forward: float, yaw_rate: float, deadline: float | None = None) -> None:
        self.inner.set_velocity(forward, yaw_rate, deadline)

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
