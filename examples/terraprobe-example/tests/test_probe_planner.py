"""``closest-cell``, tested with terraprobe's authoring kit on hand-made costmaps.

The costmaps cover x 0..5 m, y -2..2 m at 0.05 m: cell centres lie at odd multiples of 0.025 m.
The rig's footprint radius is 0.3 m, plus the default 0.05 m clearance; reach [0.4, 0.7] m,
whose middle is 0.55 m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.errors import NoProbePointError
from terraprobe.testing import FakeRig, make_context, make_costmap
from terraprobe_example.probe_planner import ClosestCellParams, ClosestCellPlanner

BOUNDS = (0.0, -2.0, 5.0, 2.0)
REACH = (0.4, 0.7)


def cells(x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    """The centres (m) of the 0.05 m cells inside [x0, x1] x [y0, y1]."""
    xs = np.arange(x0 + 0.025, x1, 0.05)
    ys = np.arange(y0 + 0.025, y1, 0.05)
    return np.array([(x, y) for x in xs for y in ys])


def planner(**params) -> ClosestCellPlanner:
    return ClosestCellPlanner(ClosestCellParams(**params), make_context(rig=FakeRig()))  # footprint radius 0.3 m


def test_the_nearest_cell_inside_the_inset_pressed_from_the_robots_side():
    region = cells(2.0, 3.0, -0.5, 0.5)
    target = planner(inset=0.1).plan(region, (0.5, 0.11), REACH, make_costmap(bounds=BOUNDS))
    # cells 0.1 m inside start at x = 2.125 (2.075 is exactly 0.1 m from the outside cell at
    # 1.975, not more); the nearest to y = 0.11 is y = 0.125
    assert target.point == pytest.approx((2.125, 0.125))
    # 0.55 m toward the robot: (1.575, 0.120), the centre of its cell (1.575, 0.125); in front
    # of the region, never behind it
    assert target.stand == pytest.approx((1.575, 0.125))
    assert target.distance == pytest.approx(math.hypot(1.575 - 0.5, 0.125 - 0.11))


def test_a_one_cell_sliver_is_pressed_where_it_is():
    target = planner(inset=0.1).plan(cells(2.0, 2.05, 0.0, 0.05), (0.5, 0.025), REACH, make_costmap(bounds=BOUNDS))
    assert target.point == pytest.approx((2.025, 0.025))  # too thin for the inset: the cell itself
    assert target.stand == pytest.approx((2.025 - 0.55, 0.025))


def test_by_default_the_cells_given_are_pressed_where_they_are_nearest():
    """``inset`` 0 (the behaviour passes cells 0.15 m deep already): the nearest cell itself."""
    assert ClosestCellParams().inset == 0.0
    target = planner().plan(cells(2.0, 3.0, -0.5, 0.5), (0.5, 0.11), REACH, make_costmap(bounds=BOUNDS))
    assert target.point == pytest.approx((2.025, 0.125))


def test_a_blocked_stand_turns_the_line():
    cost = make_costmap(bounds=BOUNDS)
    cost.cost[24, 40] = np.inf  # cell centre (1.225, 0.025): 0.25 m behind the straight stand
    cost.lethal[24, 40] = True
    target = planner(turns_deg=[0.0, 90.0]).plan(cells(2.0, 2.05, 0.0, 0.05), (0.5, 0.025), REACH, cost)
    # the line toward the robot points along -x; turned 90 deg it points along -y: 0.55 m down
    assert target.stand == pytest.approx((2.025, 0.025 - 0.55))


def test_no_clear_stand_is_a_typed_error():
    cost = make_costmap(bounds=BOUNDS)
    cost.unknown[...] = True  # nothing seen: nowhere to stand
    with pytest.raises(NoProbePointError, match="no clear stand 0.55 m"):
        planner().plan(cells(2.0, 3.0, -0.5, 0.5), (0.5, 0.0), REACH, cost)


def test_in_a_mission_it_picks_the_moss_edge(registry, missions):
    from terraprobe.testing import run_mission

    report = run_mission(missions / "point-robot.yaml", registry=registry)
    (probe,) = report["probes"]
    # the moss starts at x = 2.5: its cells 0.1 m inside start at 2.625 (2.575 is 0.1 m from 2.475)
    assert probe["at"][0] == pytest.approx(2.625)
