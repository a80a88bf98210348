"""The ``faulty`` rig: any rig with its camera and odometry faulted, to test that the robot never
walks on stale perception (docs/reliability.md).

``with: {wraps: {use: pybullet, with: {...}}, faults: [...]}`` builds the wrapped rig by name
and passes everything through, except while a fault is active (``start_s`` on the mission
clock, for ``duration_s``; null: to the end):

==================  =============================================================================
kind                what the robot's software sees
==================  =============================================================================
``frame_missing``   ``frame()`` keeps returning the last frame before the fault (no new stamp)
``frame_stale``     frames arrive ``value`` s late (default 2 s): the capture of ``value`` s ago
``frame_frozen``    the last frame's images again under each new stamp and pose
``depth_nan``       depth all NaN (no return anywhere)
``depth_zero``      depth all 0 (no return anywhere)
``odom_jump``       the pose jumps by ``value`` m (default 0.5) along +x at ``start_s`` and stays off
``odom_drift``      the pose drifts by ``value`` m/s (default 0.02) along +x while active
==================  =============================================================================

Odometry faults move what ``state()`` reports and the camera poses of frames alike (both come
from odometry on a robot); ``ground_truth`` and falls stay the wrapped rig's, at the true pose.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.errors import PluginError
from terraprobe.plugins_api import PluginContext, as_params
from terraprobe.rig import ArmStatus, GroundTruth, RigWrapper
from terraprobe.types import Pose2D, RGBDFrame, RobotState

if TYPE_CHECKING:
    from terraprobe.plugin_manager import Registry
    from terraprobe.schema import RigSections

RigFaultKind = Literal["frame_missing", "frame_stale", "frame_frozen", "depth_nan", "depth_zero", "odom_jump", "odom_drift"]
DEFAULT_VALUES = {"frame_stale": 2.0, "odom_jump": 0.5, "odom_drift": 0.02}


class RigFault(BaseModel):
    """One camera or odometry fault."""

    model_config = ConfigDict(extra="forbid")

    kind: RigFaultKind
    start_s: float = Field(default=10.0, ge=0)
    """When it begins, mission clock (s)."""
    duration_s: float | None = Field(default=5.0, gt=0)
    """How long it lasts (s); null: to the end."""
    value: float | None = Field(default=None, allow_inf_nan=False)
    """The kind's magnitude (module table)."""

    def active(self, t: float) -> bool:
        return t >= self.start_s and (self.duration_s is None or t < self.start_s + self.duration_s)

    def magnitude(self) -> float:
        return float(self.value if self.value is not None else DEFAULT_VALUES.get(self.kind, 0.0))


class WrappedRig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    use: str = "pybullet"
    with_: dict[str, Any] = Field(default_factory=dict, alias="with")


class FaultyRigParams(BaseModel):
    """``with:`` parameters of the ``faulty`` rig."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    wraps: WrappedRig = Field(default_factory=WrappedRig)
    """The rig whose camera and odometry are faulted, and its ``with:``."""
    faults: list[RigFault] = Field(default_factory=lambda: [RigFault(kind="frame_missing")])
    """The faults; default: frames missing from 10 s to 15 s."""


class FaultyRig(RigWrapper):
    """A rig whose camera and odometry lie as configured (module docstring)."""

    Params: ClassVar[type[BaseModel]] = FaultyRigParams

    @classmethod
    def mission_sections(cls, params: Mapping[str, Any], registry: "Registry") -> "type[RigSections] | None":
        """The wrapped rig's mission keys (a faulty rig runs in the world of the rig it wraps):
        ``params`` is the raw ``with:`` mapping; None when the wrapped rig owns none or is unknown."""
        from terraprobe.components import rig_sections

        wraps = params.get("wraps", {})
        if not isinstance(wraps, Mapping):
            return None
        use = wraps.get("use", WrappedRig.model_fields["use"].default)
        inner = registry.components["rig"].get(use) if isinstance(use, str) else None
        if inner is None:
            return None
        inner_params = wraps.get("with", {})
        return rig_sections(inner, inner_params if isinstance(inner_params, Mapping) else {}, registry)

    def __init__(self, params: FaultyRigParams | dict | None = None, context: PluginContext | None = None):
        from terraprobe.components import create

        self.params = params = as_params(FaultyRigParams, params)
        if context is None or context.registry is None:
            raise PluginError("faulty", "rig", "the faulty rig needs the registry (context.registry) to build the rig it wraps")
        if params.wraps.use == "faulty":
            raise PluginError("faulty", "rig", "the faulty rig cannot wrap itself")
        super().__init__(create(context.registry, "rig", params.wraps.use, params.wraps.with_, context))
        self.faults = list(params.faults)
        self._held: RGBDFrame | None = None  # the frame a missing or frozen camera shows
        self._recent: deque[RGBDFrame] = deque(maxlen=200)

    # --- odometry --------------------------------------------------------------------------
    def _offset(self) -> float:
        """Odometry error along +x (m) now."""
        t, off = self.inner.time, 0.0
        for f in self.faults:
            if f.kind == "odom_jump" and t >= f.start_s:
                off += f.magnitude()
            elif f.kind == "odom_drift" and t >= f.start_s:
                end = t if f.duration_s is None else min(t, f.start_s + f.duration_s)
                off += f.magnitude() * (end - f.start_s)
        return off

    def state(self) -> RobotState:
        s = self.inner.state()
        off = self._offset()
        if off == 0.0:
            return s
        return dataclasses.replace(s, pose=Pose2D(s.pose.x + off, s.pose.y, s.pose.yaw))

    # --- camera ------------------------------------------------------------------------------
    def frame(self) -> RGBDFrame:
        t = self.inner.time
        active = [f for f in self.faults if f.active(t) and f.kind.startswith(("frame", "depth"))]
        kinds = {f.kind for f in active}
        if "frame_missing" in kinds and self._held is not None:
            return self._held
        fresh = self.inner.frame()
        if not self._recent or self._recent[-1].stamp != fresh.stamp:
            self._recent.append(fresh)
        frame = fresh
        stale = next((f for f in active if f.kind == "frame_stale"), None)
        if stale is not None:
            late = [f for f in self._recent if f.stamp <= t - stale.magnitude()]
            frame = late[-1] if late else self._recent[0]
        if "frame_frozen" in kinds and self._held is not None:
            frame = dataclasses.replace(fresh, rgb=self._held.rgb, depth=self._held.depth)
        if "depth_nan" in kinds:
            frame = dataclasses.replace(frame, depth=np.full_like(frame.depth, np.nan))
        elif "depth_zero" in kinds:
            frame = dataclasses.replace(frame, depth=np.zeros_like(frame.depth))
        off = self._offset()
        if off:
            pose = np.array(frame.camera_pose, dtype=np.float64)
            pose[0, 3] += off
            frame = dataclasses.replace(frame, camera_pose=pose)
        if not kinds & {"frame_missing", "frame_frozen"}:
            self._held = frame
        return frame

    # --- the arm aims, and ground truth is asked, where the robot believes --------------------
    def arm_probe(self, target: tuple[float, float]) -> None:
        off = self._offset()
        self.inner.arm_probe((target[0] - off, target[1]))  # the robot aims where it believes

    def arm_status(self) -> ArmStatus:
        s = self.inner.arm_status()
        off = self._offset()
        return s if not off else dataclasses.replace(s, tip=(s.tip[0] + off, s.tip[1], s.tip[2]))

    def ground_truth(self, x: float, y: float) -> GroundTruth | None:
        return self.inner.ground_truth(x - self._offset(), y)
