"""Stand-ins for behaviour tests on a hand-made costmap: a rig that stays where the test puts
it (commands are recorded, not carried out) and services whose costmap is the test's own."""

from __future__ import annotations

from terraprobe.services import MissionServices
from terraprobe.terrain import Costmap
from terraprobe.rig import ArmPhase, ArmStatus, Footprint, SpeedLimits
from terraprobe.types import Pose2D, RobotState


class StandInRig:
    def __init__(self, xy=(0.5, 1.0)) -> None:
        self.time = 0.0
        self.xy = xy
        self.command = None

    def state(self) -> RobotState:
        return RobotState(Pose2D(*self.xy, 0.0), 0.45, 0.0, 0.0, 0.0, self.time)

    footprint = Footprint(0.3, 0.65, 0.32)
    speed_limits = SpeedLimits(1.0, 0.8)

    def set_velocity(self, forward: float, yaw_rate: float, deadline: float | None = None) -> None:
        self.command = (forward, yaw_rate)

    def stop(self) -> None:
        self.command = (0.0, 0.0)

    def arm_status(self) -> ArmStatus:
        return ArmStatus(ArmPhase.STOWED, (0.0, 0.0, 0.0))


class HandMadeMap(MissionServices):
    """Services whose costmap is the test's own (``cm``)."""

    cm: Costmap | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        self.maps.costmap = lambda: self.cm
