"""The footprint rule as a property (hypothesis): over generated maps (observed ground with
unseen holes, lethal blocks, an unprobed questionable region), start poses and paths, the path
follower never commands a step whose footprint touches unseen, lethal or unprobed questionable
ground: every such step is refused before it is taken. The stand-in base moves exactly as
commanded for one 0.2 s tick (unicycle, midpoint heading), and the test checks where it lands."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from terraprobe.behaviours.motion import FollowParams, PathDriver
from terraprobe.mapping import mapper_for
from terraprobe.schema import Mission
from terraprobe.services import MissionServices
from terraprobe.rig import ArmPhase, ArmStatus, Footprint, SpeedLimits
from terraprobe.types import Pose2D, RobotState

RES, SIZE = 0.05, 3.0
DT = 0.2  # s, one tick at the paper's 5 Hz


class UnicycleRig:
    """Carries out each command for one tick; what the services and the follower ask of a rig."""

    def __init__(self, x: float, y: float, yaw: float) -> None:
        self.pose = Pose2D(x, y, yaw)
        self.time = 0.0
        self.command = (0.0, 0.0)

    def state(self) -> RobotState:
        return RobotState(self.pose, 0.45, 0.0, 0.0, 0.0, self.time)

    footprint = Footprint(0.3, 0.65, 0.32)
    speed_limits = SpeedLimits(1.0, 0.8)

    def set_velocity(self, forward: float, yaw_rate: float, deadline: float | None = None) -> None:
        self.command = (float(forward), float(yaw_rate))

    def stop(self) -> None:
        self.command = (0.0, 0.0)

    def arm_status(self) -> ArmStatus:
        return ArmStatus(ArmPhase.STOWED, (0.0, 0.0, 0.0))

    def step(self) -> None:
        v, w = self.command
        heading = self.pose.yaw + w * DT / 2.0
        self.pose = Pose2D(self.pose.x + v * DT * math.cos(heading), self.pose.y + v * DT * math.sin(heading),
                           self.pose.yaw + w * DT)
        self.time += DT


class Follower:
    """What PathDriver needs of its behaviour."""

    def __init__(self, services: MissionServices) -> None:
        self.services = services


boxes = st.lists(st.tuples(st.integers(0, 59), st.integers(0, 59), st.integers(1, 12), st.integers(1, 12)), max_size=4)
coord = st.floats(0.2, SIZE - 0.2, allow_nan=False)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(unseen=boxes, lethal=boxes, region=st.none() | st.tuples(st.integers(0, 50), st.integers(0, 50), st.integers(3, 15), st.integers(3, 15)),
       start=st.tuples(coord, coord, st.floats(-math.pi, math.pi)), path=st.lists(st.tuples(coord, coord), min_size=2, max_size=4))
def test_no_step_lands_on_ground_the_rule_forbids(unseen, lethal, region, start, path):
    mission = Mission.model_validate({
        "terraprobe": 1, "name": "gate", "goal": {"position": [1.5, 1.5]}})
    mapper = mapper_for(mission, (0.0, 0.0, SIZE, SIZE))
    mapper.observed[...] = True
    mapper.map["traversability"][...] = 1.0
    for i, j, w, h in unseen:
        mapper.observed[i:i + w, j:j + h] = False
    for i, j, w, h in lethal:
        mapper.map["traversability"][i:i + w, j:j + h] = 0.0
    if region is not None:  # a questionable region nobody has probed
        i, j, w, h = region
        codes = np.zeros(mapper.map.geometry.shape, dtype=np.int32)
        codes[i:i + w, j:j + h] = 1
        from terraprobe.terrain.box import Box

        mapper.regions.update(codes, Box(0, codes.shape[0], 0, codes.shape[1]))
    rig = UnicycleRig(*start)
    services = MissionServices(mission=mission, rig=rig, mapper=mapper, segmenter=None, path_planner=None,
                               probe_planner=None, force_sensor=None)
    services.maps.stood_on[...] = False
    services.maps.invalidate()
    if services.safety.footprint_problem(rig.pose.xy) is not None:
        return  # the property is about steps from safe ground
    driver = PathDriver(Follower(services), FollowParams())
    points = np.asarray(path, dtype=float)
    for _ in range(15):
        driver.step(points)
        before = rig.pose
        rig.step()
        moved = math.hypot(rig.pose.x - before.x, rig.pose.y - before.y) > 1e-9
        if moved:
            problem = services.safety.footprint_problem(rig.pose.xy)
            assert problem is None, f"stepped from {before} onto {problem} at {rig.pose}"
