"""approach: it stops in reach of the probe point, and gives up at its stand when that is not.

A 4 m x 2 m open map at 0.05 m, reach [0.4, 0.7] m, the probe point at (2.0, 1.0); the real
``dijkstra`` plans on a costmap built by hand (the kit's ``make_services(costmap)``), and the
rig is the kit's FakeRig, never stepped: it stays where the test puts it and the approach's
command is recorded, not carried out.
"""

from __future__ import annotations

import numpy as np
import py_trees
import pytest

from terraprobe.plugins.planners import DijkstraPlanner
from terraprobe.plugins_api import ProbeTarget
from terraprobe.testing import FakeRig, build_behaviour, make_context, make_costmap, make_mission, make_services, write

RES = 0.05
POINT = (2.0, 1.0)


def _approach(robot_xy, stand, costmap=None, lethal_cell=None):
    """The approach with the robot at ``robot_xy`` (m, facing +x) sent to ``stand``; with
    ``lethal_cell`` (i, j), every map cell is seen and traversable but that one, lethal."""
    mission = make_mission((0.0, 0.0, 4.0, 2.0), goal=(3.5, 1.0), probing={"reach": [0.4, 0.7]})
    rig = FakeRig((*robot_xy, 0.0))
    costmap = costmap if costmap is not None else make_costmap(bounds=(0.0, 0.0, 4.0, 2.0), resolution=RES)
    services = make_services(costmap, rig=rig, mission=mission, path_planner=DijkstraPlanner(),
                             seen=lethal_cell is not None)
    if lethal_cell is not None:
        services.mapper.map["traversability"][lethal_cell] = 0.0
        services.maps.invalidate()
    context = make_context(services)
    behaviour = build_behaviour("approach", context=context)
    write(context, target=ProbeTarget(point=POINT, stand=stand,
                                      distance=float(np.hypot(stand[0] - robot_xy[0], stand[1] - robot_xy[1]))))
    behaviour.initialise()
    return behaviour, rig


def test_in_reach_and_facing_is_success():
    approach, rig = _approach((1.45, 1.0), (1.45, 1.0))  # 0.55 m from the point, facing it
    assert approach.update() == py_trees.common.Status.SUCCESS
    assert rig.command == (0.0, 0.0) and "in reach" in approach.feedback_message


def test_at_its_stand_but_out_of_reach_it_fails_instead_of_circling():
    # a stand 0.72 m from the point (beyond the 0.7 m reach); the path to it ends at the centre of
    # its cell (1.275, 1.025), 0.0112 m from the robot standing at (1.28, 1.035)
    approach, rig = _approach((1.28, 1.035), (1.28, 1.0))
    assert approach.update() == py_trees.common.Status.FAILURE
    message = approach.feedback_message
    assert message.startswith("at the stand (") and message.endswith("but 0.72 m from the probe point (reach 0.4-0.7 m)")
    assert approach._path[-1] == pytest.approx((1.275, 1.025))


def test_on_the_way_to_its_stand_it_walks():
    approach, rig = _approach((0.5, 1.0), (1.45, 1.0))  # 1.5 m from the point
    assert approach.update() == py_trees.common.Status.RUNNING
    assert rig.command is not None and rig.command[0] > 0.0


def test_standing_on_a_lethal_cell_it_leaves_by_the_nearest_free_one_as_plan_path_does():
    """The robot at (0.525, 1.025) stands in cell (10, 20), made lethal with its 3 x 3
    neighbourhood (an inflated margin grown under it); the nearest free cell centre is two cells
    along, 0.1 m off (within the 0.3 + 0.3 m search). The approach plans from there (its path
    starts where the robot stands) and walks, instead of failing "start lies in a lethal cell"."""
    cost = np.ones((80, 40), dtype=np.float32)
    cost[9:12, 19:22] = np.inf
    costmap = make_costmap(cost, bounds=(0.0, 0.0, 4.0, 2.0), resolution=RES)
    approach, rig = _approach((0.525, 1.025), (1.45, 1.0), costmap)
    assert approach.update() == py_trees.common.Status.RUNNING, approach.feedback_message
    assert approach._path[0] == pytest.approx((0.525, 1.025))
    assert np.linalg.norm(np.asarray(approach._path[1]) - (0.525, 1.025)) == pytest.approx(0.1)


# The robot at (1.475, 1.025), the centre of cell (29, 20), 0.526 m from the point: in reach and
# facing it. Its stand (1.325, 1.025), three cells behind, is 0.675 m from the point.
ROBOT, STAND = (1.475, 1.025), (1.325, 1.025)


def test_short_of_its_stand_it_stops_in_reach_only_with_room_to_turn():
    """A lethal cell 7 cells ahead and one aside (0.354 m off) leaves the 0.3 m footprint its
    0.05 m turning room: the robot stops where it is. One cell nearer (6 and 1: 0.304 m) it is
    outside the footprint but inside the 0.35 m disk: a trot turning on the spot there shifts
    the feet onto it, so the robot walks on to its stand."""
    roomy, rig = _approach(ROBOT, STAND, lethal_cell=(29 + 7, 21))
    assert roomy.update() == py_trees.common.Status.SUCCESS, roomy.feedback_message
    cramped, rig = _approach(ROBOT, STAND, lethal_cell=(29 + 6, 21))
    assert cramped.services.safety.footprint_problem(np.array(ROBOT)) is None
    assert cramped.update() == py_trees.common.Status.RUNNING, cramped.feedback_message
    assert "in reach" not in cramped.feedback_message
    assert cramped._path[-1] == pytest.approx(STAND)


def test_at_its_stand_it_turns_with_the_room_the_planner_left():
    """At the stand itself the planner's own clearance holds: a cell as near as the cramped one
    above (6 ahead, 1 aside) does not send the robot anywhere else."""
    approach, rig = _approach(STAND, STAND, lethal_cell=(26 + 6, 21))
    assert approach.update() == py_trees.common.Status.SUCCESS, approach.feedback_message
