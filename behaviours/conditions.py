"""Conditions and guards for building trees: SUCCESS when true, FAILURE when false."""

from __future__ import annotations

import numpy as np

from terraprobe.behaviours.base import MissionBehaviour, Status
from terraprobe.rig import ArmPhase


class GoalReached(MissionBehaviour):
    """The base is within the goal's tolerance (m)."""

    def update(self) -> Status:
        services = self.services
        distance = float(np.linalg.norm(services.rig.state().pose.xy - np.asarray(services.mission.goal.position)))
        self.feedback_message = f"{distance:.2f} m to the goal"
        return Status.SUCCESS if distance <= services.mission.goal.tolerance else Status.FAILURE


class HasPath(MissionBehaviour):
    """A path to the goal is on the blackboard."""

    reads = ("path",)

    def update(self) -> Status:
        return Status.SUCCESS if self.get("path") is not None else self.fail("no path")


class FootprintSafe(MissionBehaviour):
    """The ground under the robot's footprint is observed, not lethal and not unprobed."""

    def update(self) -> Status:
        problem = self.services.safety.footprint_problem(self.services.rig.state().pose.xy)
        return Status.SUCCESS if problem is None else self.fail(problem)


class ArmStowed(MissionBehaviour):
    """The probing arm is stowed (safe to walk)."""

    def update(self) -> Status:
        phase = self.services.rig.arm_status().phase
        return Status.SUCCESS if phase == ArmPhase.STOWED else self.fail(f"arm {phase.value}")


class RegionUnprobed(MissionBehaviour):
    """The blackboard's ``region`` still has cells no press speaks for."""

    reads = ("region",)

    def update(self) -> Status:
        rid = self.current_region()
        if rid is None:
            return self.fail("no region")
        known = len(self.services.mapper.unprobed_cells(rid)) == 0
        return self.fail(f"region {rid} already probed") if known else Status.SUCCESS
