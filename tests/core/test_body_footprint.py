"""The body's box (the rig's :class:`Footprint` length x width, ``offset`` ahead of the base)
and the sweep test every motion behaviour passes its command through, on hand-made maps.

A 2 m x 2 m map of 0.05 m cells; the body box is 0.9 m x 0.4 m, its centre 0.05 m behind the
base centre, so it reaches 0.5 m back, 0.4 m forward and 0.2 m aside. A cell's centre is in the
box when the box grown by half a cell (0.025 m) holds it: out to 0.525 m back, 0.425 m ahead,
0.225 m aside. Every expected answer below follows from that geometry.
"""

from __future__ import annotations

import math

import pytest

from terraprobe.navigation import box_offsets
from terraprobe.rig import Footprint
from terraprobe.safety import RELIEF, HazardKind
from terraprobe.testing import FakeRig, make_mission, make_services
from terraprobe.types import Pose2D

RES = 0.05
BODY = Footprint(0.3, 0.9, 0.4, offset=-0.05)
BASE = Pose2D(20.5 * RES, 20.5 * RES, 0.0)  # the centre of cell (20, 20): 1.025 m


def test_box_offsets_by_hand():
    """0.2 x 0.1 m: grown by 0.025 m, along |x| <= 0.125 holds offsets -2..2, across |y| <= 0.075
    holds -1..1, 15 cells; a quarter turn swaps them; 0.05 m of offset shifts them one cell."""
    at0 = box_offsets(0.2, 0.1, 0.0, 0.0, RES)
    assert len(at0) == 15
    assert (at0[:, 0].min(), at0[:, 0].max(), at0[:, 1].min(), at0[:, 1].max()) == (-2, 2, -1, 1)
    quarter = box_offsets(0.2, 0.1, 0.0, math.pi / 2, RES)
    assert (quarter[:, 0].min(), quarter[:, 0].max(), quarter[:, 1].min(), quarter[:, 1].max()) == (-1, 1, -2, 2)
    ahead = box_offsets(0.2, 0.1, 0.05, 0.0, RES)
    assert (ahead[:, 0].min(), ahead[:, 0].max()) == (-1, 3)


def test_swept_radius_is_the_farthest_corner():
    assert BODY.swept_radius == pytest.approx(math.hypot(0.5, 0.2))
    assert Footprint(0.3, 0.65, 0.32).swept_radius == pytest.approx(math.hypot(0.325, 0.16))
    with pytest.raises(ValueError, match="offset"):
        Footprint(0.3, 0.6, 0.3, offset=0.3)


def _services(relief_cell=(20, 30)):
    """Every cell seen and traversable, none stood on; one relief cell (lethal by its geometry)
    0.5 m to the base's left: outside the box as it stands (0.225 m aside), beyond the front
    corners (hypot(0.425, 0.225) = 0.481 m) and within the rear ones (hypot(0.525, 0.225) = 0.571 m)."""
    mission = make_mission((0.0, 0.0, 2.0, 2.0), goal=(1.5, 1.5))
    s = make_services(rig=FakeRig((1.9, 1.9, 0.0), footprint=BODY), mission=mission, seen=True)
    s.mapper.map["traversability"][relief_cell] = 0.0
    s.maps.invalidate()
    return s


def test_a_turn_that_swings_the_rear_into_relief_is_refused_the_other_way_is_not():
    s = _services()
    assert s.safety.safety_layer()[20, 30] & RELIEF
    # counter-clockwise, 1.6 rad: the front swings past the cell, 0.481 m out at most
    assert s.safety.body_problem(BASE, 0.0, 0.8, 2.0) is None
    # clockwise: the rear, 0.525 m long, comes round over the cell
    problem = s.safety.body_problem(BASE, 0.0, -0.8, 2.0)
    assert problem is not None and problem.kind is HazardKind.RELIEF
    assert "(1.03, 1.53)" in problem  # the cell's centre, (20.5, 30.5) x 0.05 m
    assert any("refused at (1.03, 1.03)" in text for _, text in s.log.events)
    # a straight step keeps the box 0.225 m aside: clear
    assert s.safety.body_problem(BASE, 0.4, 0.0, 0.2) is None


def test_the_guard_drops_a_turn_it_cannot_take_and_keeps_the_step():
    """Creeping 0.02 m while turning 1.6 rad: clockwise brings the rear over the cell, so the
    turn is dropped and the creep kept; counter-clockwise is clear. (Walking 0.6 m while turning
    would carry the rear away from the cell before it came round.)"""
    s = _services()
    assert s.safety.guard(BASE, 0.01, 0.8, 2.0) == (0.01, 0.8, None)
    forward, yaw_rate, why = s.safety.guard(BASE, 0.01, -0.8, 2.0)
    assert (forward, yaw_rate) == (0.01, 0.0) and why.kind is HazardKind.RELIEF
    assert s.safety.guard(BASE, 0.3, -0.8, 2.0) == (0.3, -0.8, None)
    assert s.safety.guard(BASE, 0.0, -0.8, 2.0)[:2] == (0.0, 0.0)


def test_ground_lethal_by_a_press_or_stood_on_is_not_relief():
    """Cells a press found collapsible are lethal to the feet, not to a body above them; ground
    the legs stood on bears no block."""
    s = _services()
    s.mapper.map["region"][20, 30] = 1
    s.mapper.map["collapsibility"][20, 30] = 1.0
    s.maps.invalidate()
    assert not s.safety.safety_layer()[20, 30] & RELIEF
    assert s.safety.body_problem(BASE, 0.0, -0.8, 2.0) is None
    s = _services()
    s.maps.stood_on[20, 30] = True
    s.maps.touch()
    assert s.safety.body_problem(BASE, 0.0, -0.8, 2.0) is None


def test_ground_found_blind_is_not_relief():
    """Ground the camera failed to see is kept from the feet, not from the body: it is unseen,
    not known to stand up (a turn beside it stays allowed, so a robot stalled there can turn
    its camera to it)."""
    s = _services(relief_cell=(0, 0))
    s.mapper.observed[20, 30] = False
    s.maps.blind[20, 30] = True
    s.maps.invalidate()
    assert not s.safety.safety_layer()[20, 30] & RELIEF
    assert s.safety.body_problem(BASE, 0.0, -0.8, 2.0) is None


def test_a_step_may_leave_relief_the_box_covers_but_not_push_on_into_it():
    """Relief 0.45 m behind the base, on its centre line, lies in the box as it stands (the map
    can find it there after the robot came): its centre is 0.05 m inside the box's rear edge
    (0.5 m back). A step forward, 0.08 m, leaves it (0.03 m outside the edge): allowed, so the
    robot is not frozen there. Backing 0.08 m brings it 0.13 m inside: refused. Turning on the
    spot drags the rear across it: 0.3 rad on, its centre lies 0.067 m from the nearest edge
    (0.45 - |0.05 - 0.45 cos 0.3| = 0.070 from the rear, 0.2 - 0.45 sin 0.3 = 0.067 from the
    side), deeper than 0.05: refused either way."""
    s = _services(relief_cell=(11, 20))
    assert s.safety.body_problem(BASE, 0.4, 0.0, 0.2) is None
    assert s.safety.body_problem(BASE, -0.4, 0.0, 0.2) is not None
    assert s.safety.body_problem(BASE, 0.0, -0.8, 2.0) is not None
    assert s.safety.body_problem(BASE, 0.0, 0.8, 2.0) is not None
    # walking on while turning carries the rear off it faster than the turn drags it: halfway
    # (0.04 m on, 0.08 rad round) its centre lies 0.012 m inside the rear edge, at the end
    # (0.08 m, 0.16 rad) 0.024 m outside; and the guard, asked to back and turn, holds still
    assert s.safety.body_problem(BASE, 0.4, 0.8, 0.2) is None
    assert s.safety.guard(BASE, -0.4, 0.8, 0.2)[:2] == (0.0, 0.0)


def test_a_turn_that_swings_the_side_on_into_a_block_it_touches_is_refused():
    """A block's edge cell on the box's left side, 0.3 m ahead of the base and 0.2 m to its
    left: its centre on the box's side edge (depth 0), inside the box grown by half a cell.
    Turning left 0.08 rad (the first of the step's two sweep tests) swings the side on into it:
    the centre then lies 0.2 - (0.2 cos 0.08 - 0.3 sin 0.08) = 0.025 m inside. Turning right
    takes the side away (0.023 m outside)."""
    s = _services(relief_cell=(26, 24))  # centre (1.325, 1.225): 0.3 m ahead, 0.2 m left of BASE
    assert s.safety.safety_layer()[26, 24] & RELIEF
    assert s.safety.body_problem(BASE, 0.0, 0.8, 0.2) is not None
    assert s.safety.body_problem(BASE, 0.0, -0.8, 0.2) is None


def test_lethal_ground_at_vegetations_fringe_is_not_relief():
    """Blade tops beside plants read as steep: within FRINGE_CELLS (4, 0.2 m) of a cell with
    plant evidence (SEE_THROUGH_EVIDENCE, 0.05, or more) such lethal ground is the cover's, not
    relief; farther out it is relief again."""
    from terraprobe.safety import FRINGE_CELLS

    assert FRINGE_CELLS == 4
    s = _services()
    s.mapper.map["semantic/plants"][20, 34] = 0.05  # 4 cells beyond the lethal cell (20, 30)
    s.maps.invalidate()
    assert not s.safety.safety_layer()[20, 30] & RELIEF
    assert s.safety.body_problem(BASE, 0.0, -0.8, 2.0) is None
    s = _services()
    s.mapper.map["semantic/plants"][20, 34] = 0.04  # too little evidence to be vegetation
    s.maps.invalidate()
    assert s.safety.safety_layer()[20, 30] & RELIEF
    s = _services()
    s.mapper.map["semantic/plants"][20, 35] = 1.0  # 5 cells beyond it
    s.maps.invalidate()
    assert s.safety.safety_layer()[20, 30] & RELIEF


def test_a_block_standing_in_water_is_relief():
    """Water is not vegetation (``terrain.vegetation`` is ``[plants]``): its surface is flat, so
    ground lethal by its geometry among water cells, in a water region, is a wall to the body."""
    s = _services()
    s.mapper.map["semantic/water"][15:26, 25:36] = 0.9
    s.mapper.map["region"][15:26, 25:36] = 1
    s.maps.invalidate()
    assert s.safety.safety_layer()[20, 30] & RELIEF
    assert s.safety.body_problem(BASE, 0.0, -0.8, 2.0) is not None
    plants = _services()
    plants.mapper.map["semantic/plants"][15:26, 25:36] = 0.9
    plants.maps.invalidate()
    assert not plants.safety.safety_layer()[20, 30] & RELIEF
