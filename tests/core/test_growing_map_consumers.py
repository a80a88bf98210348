"""Consumers of a map whose geometry changes: the services' per-cell state, the planners' cache,
and planning toward a goal beyond a growing map's edge."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.behaviours.planning import goal_on_map
from terraprobe.mapping import growing_mapper
from terraprobe.plugins.planners.grid_planners import DijkstraPlanner
from terraprobe.schema import Mission
from terraprobe.services import MissionServices
from terraprobe.terrain import Costmap, GridGeometry, optical_pose
from terraprobe.rig import ArmPhase, ArmStatus, Footprint
from terraprobe.types import CameraIntrinsics, Pose2D, RGBDFrame, RobotState

K = CameraIntrinsics(fx=70.0, fy=70.0, cx=39.5, cy=29.5, width=80, height=60)


class StandingRig:
    time = 0.0
    footprint = Footprint(0.3, 0.65, 0.32)

    def state(self) -> RobotState:
        return RobotState(Pose2D(0.0, 0.0, 0.0), 0.45, 0.0, 0.0, 0.0, 0.0)

    def stop(self) -> None:
        pass

    def arm_status(self) -> ArmStatus:
        return ArmStatus(ArmPhase.STOWED, (0.0, 0.0, 0.0))


def down_frame(x: float, y: float, height: float = 1.0) -> RGBDFrame:
    """A camera ``height`` m above (x, y) looking straight down at z = 0: every pixel's depth
    along the optical axis is ``height``."""
    pose = optical_pose(np.array([x, y, height]), pitch_down=math.pi / 2)
    return RGBDFrame(rgb=np.zeros((K.height, K.width, 3), np.uint8), depth=np.full((K.height, K.width), height, np.float32),
                     intrinsics=K, camera_pose=pose, stamp=0.0)


def test_services_follow_a_growing_map():
    mission = Mission.model_validate({"terraprobe": 1, "name": "grow", "goal": {"position": [10.0, 0.0]}})
    mapper = growing_mapper((0.0, 0.0), 0.05)  # lattice from (0, 0): the first window is x, y in [-9.6, 9.6) m
    assert mapper.geometry.origin == pytest.approx((-9.6, -9.6)) and mapper.geometry.shape == (384, 384)
    s = MissionServices(mission=mission, rig=StandingRig(), mapper=mapper, segmenter=None, path_planner=None,
                        probe_planner=None, force_sensor=None)
    start = np.array([0.0, 0.0])
    stood = int(s.maps.stood_on.sum())  # the disk of 0.3 + 0.5 m round the start
    assert s.safety.footprint_problem(start) is None
    assert s.safety.footprint_problem(np.array([5.0, 0.0])) == "unobserved ground"
    # a frame at x = 10 m reaches x 10.42 m plus 6 cells: the window grows to 512 cells along x
    # (x in [-9.6, 16.0) m: -192 .. 320 on the lattice, whole tiles, at most 512)
    mapper.integrate(down_frame(10.0, 0.0))
    s.maps.invalidate()
    geo = mapper.geometry
    assert geo.origin == pytest.approx((-9.6, -9.6)) and geo.shape == (512, 384)
    assert s.maps.stood_on.shape == s.maps.blind.shape == s.safety.safety_layer().shape == geo.shape
    assert int(s.maps.stood_on.sum()) == stood  # the same cells, at the same world positions
    assert s.maps.stood_on[tuple(geo.world_to_cell(start[None])[0])]
    assert s.safety.footprint_problem(start) is None
    assert s.safety.footprint_problem(np.array([10.0, 0.0])) is None  # seen now
    assert s.maps.costmap().geometry == geo


def test_a_goal_beyond_the_map_is_planned_toward_through_its_nearest_point():
    geo = GridGeometry((0.0, 0.0), 0.1, (100, 50))  # x [0, 10] m, y [0, 5] m
    assert goal_on_map(geo, (4.0, 2.0), 0.4) == (4.0, 2.0)  # on the map: itself
    assert goal_on_map(geo, (30.0, 2.0), 0.4) == pytest.approx((9.6, 2.0))
    assert goal_on_map(geo, (-5.0, 20.0), 0.4) == pytest.approx((0.4, 4.6))


def test_the_planner_follows_a_grid_that_moved():
    planner = DijkstraPlanner()

    def costmap(origin, wall_i=None):
        cost = np.ones((40, 20), np.float32)  # 4 m x 2 m
        if wall_i is not None:
            cost[wall_i, :15] = np.inf  # a wall along y with a gap at j >= 15
        z = np.zeros(cost.shape, bool)
        return Costmap(GridGeometry(origin, 0.1, cost.shape), cost, ~np.isfinite(cost), z, z.copy())

    a = planner.plan(costmap((0.0, 0.0)), (0.05, 0.05), (1.55, 0.05))
    assert a.cost == pytest.approx(1.5)  # 15 free cells straight along x
    # the same shape 1 m lower along x, a wall across x in [1.0, 1.1) m (cell 20) up to y = 1.5 m
    moved = costmap((-1.0, 0.0), wall_i=20)
    b = planner.plan(moved, (-0.95, 0.05), (1.55, 0.05))
    cells = moved.geometry.world_to_cell(b.points)
    assert np.isfinite(moved.path_cost(b.points)) and (cells[cells[:, 0] == 20, 1] >= 15).all()
    # through the gap's first cell (20, 15): from (0, 0) 15 diagonal + 5 straight steps, on to
    # (25, 0) 5 diagonal + 10 straight: (15 + 20 sqrt 2) cells of 0.1 m
    assert b.cost == pytest.approx(0.1 * (15 + 20 * math.sqrt(2.0)))
