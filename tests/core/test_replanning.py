"""plan-path replans when it must and not otherwise (Nav2-style: on invalidity, revision, period).

A 4 m x 2 m open map at 0.05 m, robot at (0.5, 1.0), goal (3.5, 1.0): the first plan is the
straight row of cells, 3.0 m at cost 1 per metre. The planner is the real ``dijkstra`` with a
call counter; the costmap is built by hand (the kit's ``make_services(costmap)``) so each test
sets exactly the cells it needs, and the kit's FakeRig, never stepped, stays where the test puts it.
"""

from __future__ import annotations

import numpy as np
import py_trees
import pytest

from terraprobe.plugins.planners import DijkstraPlanner
from terraprobe.testing import FakeRig, build_behaviour, make_costmap, make_mission, make_services

RES = 0.05


class CountingDijkstra(DijkstraPlanner):
    calls = 0

    def plan(self, costmap, start, goal):
        self.calls += 1
        return super().plan(costmap, start, goal)


@pytest.fixture()
def setup():
    mission = make_mission((0.0, 0.0, 4.0, 2.0), goal=(3.5, 1.0))
    rig = FakeRig((0.5, 1.0, 0.0))
    planner = CountingDijkstra()
    services = make_services(make_costmap(bounds=(0.0, 0.0, 4.0, 2.0), resolution=RES), rig=rig, mission=mission,
                             path_planner=planner)
    behaviour = build_behaviour("plan-path", services=services)
    return behaviour, services, planner, rig


def test_plans_once_then_keeps_a_valid_path_until_the_period(setup):
    plan, services, planner, rig = setup
    assert plan.update() == py_trees.common.Status.SUCCESS and planner.calls == 1
    path = plan.bb.path
    assert path.cost == pytest.approx(3.0, abs=1e-6)
    rig.set_time(0.5)
    rig.place(0.8, 1.0)  # walked along it
    assert plan.update() == py_trees.common.Status.SUCCESS
    assert planner.calls == 1 and plan.bb.path is path
    rig.set_time(1.0)  # replan_period 1.0 s after the first plan
    plan.update()
    assert planner.calls == 2


def test_a_lethal_cell_on_the_path_replans_at_once(setup):
    plan, services, planner, rig = setup
    plan.update()
    services.maps.costmap().cost[40, 18:23] = np.inf  # a wall across the row at x = 2.0 m
    rig.set_time(0.2)
    plan.update()
    assert planner.calls == 2
    cells = plan.bb.path.meta["cells"]
    assert np.isfinite(services.maps.costmap().cost[cells[:, 0], cells[:, 1]]).all()


def test_a_dearer_path_replans_a_cheaper_one_does_not(setup):
    plan, services, planner, rig = setup
    plan.update()
    services.maps.costmap().cost[30:50, 20] = 1.05  # 5 % dearer along 1 m: within the 10 % hysteresis
    rig.set_time(0.2)
    plan.update()
    assert planner.calls == 1
    services.maps.costmap().cost[30:50, 20] = 3.0  # the rest now costs 2.0 + 1.0 * 3 = 5.0 > 1.1 * 3.0
    rig.set_time(0.4)
    plan.update()
    assert planner.calls == 2
    services.maps.costmap().cost[...] = 1.0  # cheaper again: kept until the period
    rig.set_time(0.6)
    plan.update()
    assert planner.calls == 2


def test_a_map_revision_or_leaving_the_path_replans(setup):
    plan, services, planner, rig = setup
    plan.update()
    services.maps.revise()  # e.g. a probe result was fused into the map
    rig.set_time(0.2)
    plan.update()
    assert planner.calls == 2
    rig.set_time(0.4)
    rig.place(1.0, 1.4)  # 0.4 m off the path
    plan.update()
    assert planner.calls == 3


def test_replan_period_zero_plans_every_tick(setup):
    plan, services, planner, rig = setup
    plan.params = plan.Params(replan_period=0.0)
    for _ in range(3):
        plan.update()
    assert planner.calls == 3
