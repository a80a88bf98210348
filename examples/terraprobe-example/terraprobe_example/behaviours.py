"""The example's behaviour ``look-around`` and its tree ``look-first``.

``look-around`` turns the robot on the spot until it has turned ``angle`` rad, so the camera
sweeps the ground about the start before the robot plans: on the mission clock, through the
rig's own speed limits, and standing still (a turn on the spot moves no foot onto new ground).
``look-first`` is the built-in ``default`` tree after one such look.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from terraprobe.behaviours.base import MissionBehaviour, Status


class LookAroundParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    angle: float = Field(default=2 * math.pi, gt=0, le=4 * math.pi)
    """How far to turn in all (rad)."""
    yaw_rate: float = Field(default=0.5, gt=0, le=3.0)
    """How fast to turn (rad/s); the rig's ``speed_limits.yaw_rate`` caps it."""


def _wrap(angle: float) -> float:
    """``angle`` (rad) wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


class LookAround(MissionBehaviour):
    """Turn on the spot (RUNNING) until the base has turned ``angle`` rad since this behaviour
    started, then stop (SUCCESS). The turn is measured from the rig's heading, tick by tick, so
    a rig slower than commanded just takes longer."""

    Params = LookAroundParams

    def initialise(self) -> None:
        self._last_yaw = self.services.rig.state().pose.yaw
        self._turned = 0.0  # rad, since initialise

    def update(self) -> Status:
        rig = self.services.rig
        yaw = rig.state().pose.yaw
        self._turned += abs(_wrap(yaw - self._last_yaw))
        self._last_yaw = yaw
        if self._turned >= self.params.angle:
            rig.stop()
            self.feedback_message = f"looked round {self._turned:.2f} rad"
            return Status.SUCCESS
        rig.set_velocity(0.0, min(self.params.yaw_rate, rig.speed_limits.yaw_rate))
        self.feedback_message = f"turned {self._turned:.2f} of {self.params.angle:.2f} rad"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:  # preempted mid-turn: stand still
            self.services.rig.stop()


def look_first_tree(params: Any = None, context: Any = None) -> dict[str, Any]:
    """One full look round (perceiving each tick), then the built-in ``default`` tree. Built
    with ``context`` None when a mission is only validated."""
    return {
        "sequence": "look-first",
        "memory": True,
        "children": [
            {"oneshot": "look-once", "child": {
                "sequence": "look", "memory": False, "children": ["perceive", "look-around"]}},
            {"subtree": "default"},
        ],
    }
