"""The progress checker and the back-up recovery (Nav2's), against hand-worked values."""

from __future__ import annotations

import numpy as np
import pytest

from terraprobe.behaviours.base import Status
from terraprobe.behaviours.recovery import BackUp, NoProgress, back_up_path
from terraprobe.navigation import ProgressChecker, trail_back
from terraprobe.testing import FakeRig, build_behaviour, make_mission, make_services


def test_still_for_the_allowance_is_a_stall():
    checker = ProgressChecker(radius=0.5, allowance=15.0)
    ticks = [checker.check((1.0, 2.0), 0.2 * k) for k in range(76)]  # 0 .. 15.0 s
    assert all(ticks[:75]) and ticks[75] is False  # 75 ticks of 0.2 s = 15.0 s: not < 15


def test_moving_the_radius_restarts_the_clock():
    checker = ProgressChecker(radius=0.5, allowance=15.0)
    assert checker.check((0.0, 0.0), 0.0)
    assert checker.check((0.49, 0.0), 14.0)  # 0.49 m: not yet progress
    assert checker.check((0.3, 0.4), 14.5)  # 0.5 m from the anchor: progress, anchored here
    assert checker.stalled_for == 0.0
    assert checker.check((0.3, 0.4), 29.25)  # 14.75 s since
    assert not checker.check((0.3, 0.4), 29.5)  # 15.0 s


def test_busy_time_does_not_count():
    checker = ProgressChecker(radius=0.5, allowance=15.0)
    checker.check((0.0, 0.0), 0.0)
    assert checker.check((0.0, 0.0), 10.0)  # 10 s still
    assert checker.check((0.0, 0.0), 30.0, busy=True)  # 20 s probing: not counted
    assert checker.stalled_for == pytest.approx(10.0)
    assert checker.check((0.0, 0.0), 34.9)  # 14.9 s counted
    assert not checker.check((0.0, 0.0), 35.0)


def test_trail_back_takes_the_last_metres_newest_first():
    trail = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    np.testing.assert_array_equal(trail_back(trail, 1.5), [[3, 0], [2, 0], [1, 0]])
    np.testing.assert_array_equal(trail_back(trail, 1.0), [[3, 0], [2, 0]])
    np.testing.assert_array_equal(trail_back(trail, 9.0), trail[::-1])
    assert trail_back(trail[:1], 1.0).shape == (0, 2)


#: The map the recovery tests walk on: seen, flat and traversable everywhere, so every step is
#: safe unless a test says otherwise.
BOUNDS = (-2.0, -2.0, 5.0, 3.0)


def _rig(xy=(0.0, 0.0), yaw=0.0) -> FakeRig:
    """The kit's rig, never stepped: it stays where the test puts it, commands recorded."""
    return FakeRig((*xy, yaw))


def _services(rig: FakeRig, trail=(), unseen=None):
    services = make_services(rig=rig, mission=make_mission(BOUNDS), seen=True)
    services.safety.trail = [tuple(p) for p in trail]
    services.safety.unseen_at = unseen
    services.maps.last_frame_stamp = 0.0
    return services


def _tick(behaviour, services, t: float) -> Status:
    services.rig.set_time(t)
    services.maps.last_frame_stamp = t  # frames keep coming
    behaviour.tick_once()
    return behaviour.status


def _no_progress(services, **params) -> NoProgress:
    return build_behaviour(NoProgress, params, services=services, name="no-progress")


def test_a_stall_calls_for_a_recovery_and_the_fourth_at_one_place_is_stuck():
    rig = _rig((2.0, 1.0))
    services = _services(rig)
    node = _no_progress(services, radius=0.5, allowance=15.0, recoveries=3)
    t = 0.0
    outcomes = []
    for _ in range(4):  # each stall: 15 s standing, then the next series starts from a fresh anchor
        start = t
        while _tick(node, services, t) == Status.FAILURE and services.log.stuck_reason is None:
            t = round(t + 0.2, 6)
        outcomes.append((round(t - start, 6), node.status))
        t = round(t + 0.2, 6)
    assert [o[0] for o in outcomes] == [15.0, 15.0, 15.0, 15.0]
    assert [o[1] for o in outcomes] == [Status.SUCCESS] * 3 + [Status.FAILURE]
    assert [e for _, e in services.log.events] == [
        f"no progress: moved less than 0.5 m in 15 s at (2.00, 1.00); recovery {k} of 3" for k in (1, 2, 3)]
    assert services.log.stuck_reason.startswith("moved less than 0.5 m in 15 s at (2.00, 1.00) after 3 recoveries")


def test_stalls_at_new_places_start_a_new_count():
    rig = _rig((0.0, 0.0))
    services = _services(rig)
    node = _no_progress(services, radius=0.5, allowance=1.0, recoveries=1)
    for k in range(3):  # three stalls, each 2 m from the last: never stuck
        rig.place(2.0 * k, 0.0)
        statuses = [_tick(node, services, 10.0 * k + 0.2 * i) for i in range(6)]
        assert Status.SUCCESS in statuses
    assert services.log.stuck_reason is None


def test_probing_and_lost_frames_are_not_stalls():
    rig = _rig()
    services = _services(rig)
    node = _no_progress(services, radius=0.5, allowance=15.0)
    rig.arm_probe((0.55, 0.0))  # the arm out: probing
    assert all(_tick(node, services, 0.2 * k) == Status.FAILURE for k in range(200))  # 40 s probing
    rig.arm_retract()  # stowed 0.5 s later, while the frames are still late
    for k in range(200):  # 40 s with the newest frame 5 s old
        rig.set_time(40.0 + 0.2 * k)
        services.maps.last_frame_stamp = 35.0
        node.tick_once()
        assert node.status == Status.FAILURE
    services.log.probes.append({})  # a press: the clock starts again
    assert _tick(node, services, 80.0) == Status.FAILURE
    assert _tick(node, services, 94.9) == Status.FAILURE
    assert _tick(node, services, 95.0) == Status.SUCCESS


def _back_up(services, **params) -> BackUp:
    return build_behaviour(BackUp, params, services=services, name="back-up")


def test_back_up_walks_backwards_along_the_trail():
    # walked from (0, 0) to (1, 0) facing +x: backing up moves -x, heading kept (rear on the trail)
    rig = _rig((1.0, 0.0), yaw=0.0)
    services = _services(rig, [(0.25 * k, 0.0) for k in range(5)])
    node = _back_up(services, distance=0.75, speed=0.15, lookahead=0.3)
    assert _tick(node, services, 0.0) == Status.RUNNING
    # target straight behind: the rear faces it (alpha 0), 0.75 m left > lookahead: full speed
    assert rig.command == pytest.approx((-0.15, 0.0))
    rig.place(0.27, 0.0)  # 0.02 m from the trail's point 0.75 m back
    assert _tick(node, services, 6.0) == Status.SUCCESS
    assert rig.command == (0.0, 0.0)


def test_the_way_back_goes_on_until_the_unseen_ground_is_in_view():
    trail = np.array([[0.25 * k, 0.0] for k in range(13)])  # 0 .. 3 m along x, the robot at (3, 0)
    # 0.5 m back is (2.5, 0), 0.854 m from (3.3, 0.3); (2.25, 0) is 1.092 m from it: the end
    path = back_up_path(trail, np.array([3.3, 0.3]), distance=0.5, view_distance=1.0, max_distance=3.0)
    np.testing.assert_array_equal(path, [[3.0, 0], [2.75, 0], [2.5, 0], [2.25, 0]])
    # without unseen ground: the distance alone
    np.testing.assert_array_equal(back_up_path(trail, None, 0.5, 1.0, 3.0), [[3.0, 0], [2.75, 0], [2.5, 0]])
    # never far enough within 1 m of trail: all of that metre
    path = back_up_path(trail, np.array([0.0, 0.0]), distance=0.5, view_distance=5.0, max_distance=1.0)
    np.testing.assert_array_equal(path[-1], [2.0, 0.0])


def test_the_way_back_stops_short_of_ground_now_lethal_but_backs_out_of_it():
    trail = np.array([[0.25 * k, 0.0] for k in range(13)])  # the robot at (3, 0)

    def lethal_below(x0):  # footprints centred at x <= x0 hold lethal cells
        return lambda points: points[:, 0] <= x0

    # safe here, lethal from x = 2.25 back: the way ends at 2.5, short of the 3 m asked
    path = back_up_path(trail, None, distance=3.0, view_distance=0.0, max_distance=3.0, lethal=lethal_below(2.25))
    np.testing.assert_array_equal(path, [[3.0, 0], [2.75, 0], [2.5, 0]])
    # standing on lethal ground (x >= 2.5 lethal), safe behind: the way backs out over it
    path = back_up_path(trail, None, distance=1.0, view_distance=0.0, max_distance=3.0,
                        lethal=lambda points: points[:, 0] >= 2.5)
    np.testing.assert_array_equal(path[-1], [2.0, 0.0])


def test_backed_up_it_turns_to_face_the_unseen_ground():
    rig = _rig((1.0, 0.0), yaw=0.0)
    # the unseen ground lies at (2, 1): bearing atan2(1, 1) = pi/4 from the trail's start
    services = _services(rig, [(0.25 * k, 0.0) for k in range(5)], unseen=np.array([2.0, 1.0]))
    node = _back_up(services, distance=0.5, view_distance=1.0)
    _tick(node, services, 0.0)
    end = node._path[-1]
    np.testing.assert_array_equal(end, [0.5, 0.0])  # 0.5 m back; (0.5, 0) is 1.80 m from (2, 1)
    rig.place(*end)
    assert _tick(node, services, 4.0) == Status.RUNNING
    bearing = np.arctan2(1.0, 1.5)
    assert rig.command == pytest.approx((0.0, 0.8))  # 1.5 x 0.588 rad, clipped to 0.8 rad/s
    rig.place(*end, yaw=bearing - 0.1)
    assert _tick(node, services, 5.0) == Status.SUCCESS
    assert rig.command == (0.0, 0.0)


def test_back_up_turns_its_rear_to_the_trail_first():
    # came from +y to (0, 0) but faces +x: the trail lies to its left, the rear must turn to it
    rig = _rig((0.0, 0.0), yaw=0.0)
    services = _services(rig, [(0.0, 1.0 - 0.1 * k) for k in range(11)])
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.RUNNING
    forward, yaw_rate = rig.command
    # rear heading pi, target bearing +pi/2: alpha = -pi/2 beyond the turn-in-place bound
    assert forward == 0.0 and yaw_rate == pytest.approx(-0.8)


def test_back_up_without_a_trail_fails():
    rig = _rig()
    services = _services(rig, [(0.0, 0.0)])
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.FAILURE
    assert node.feedback_message == "no trail to back up along"


def test_back_up_gives_up_when_it_takes_too_long():
    rig = _rig((1.0, 0.0))
    services = _services(rig, [(0.25 * k, 0.0) for k in range(5)])
    node = _back_up(services, distance=0.75, speed=0.2)  # budget 3 * 0.75 / 0.2 + 5 = 16.25 s
    assert _tick(node, services, 0.0) == Status.RUNNING
    assert _tick(node, services, 16.25) == Status.RUNNING
    assert _tick(node, services, 16.5) == Status.FAILURE
    assert "took over 16 s" in node.feedback_message


def test_a_step_off_the_trail_onto_lethal_ground_stops_the_back_up():
    rig = _rig((1.0, 0.0), yaw=0.0)
    services = _services(rig, [(0.25 * k, 0.0) for k in range(5)])
    checked = []

    def lethal_behind(points):
        points = np.asarray(points)
        checked.append(points)
        return np.abs(points[:, 1]) > 0.01  # lethal beside the trail (y = 0), 2 cm off it

    services.safety.lethal_under = lethal_behind
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.FAILURE
    assert node.feedback_message.startswith("backing up stopped: lethal ground behind")
    assert rig.command == (0.0, 0.0)
    # the step checked: its half and whole (0.15 m/s for 0.2 s backwards: x 0.985, 0.97), each
    # 2 cm either way along x and y; the ones 2 cm aside touch the lethal ground
    pts = checked[-1]
    assert pts.shape == (10, 2)
    np.testing.assert_allclose(pts[0], [0.985, 0.0])
    np.testing.assert_allclose(pts[5], [0.97, 0.0])


def _lethal(services, *cells) -> None:
    for xy in cells:  # the map cell holding each point (m), BOUNDS' origin (-2, -2), 0.05 m cells
        i, j = services.mapper.geometry.world_to_cell(np.array([xy]))[0]
        services.mapper.map["traversability"][i, j] = 0.0
    services.maps.invalidate()


def test_backing_out_of_lethal_contact_goes_straight_back_before_it_turns():
    """Came from +y to (1, 0), facing +x, the footprint's rim (0.3 m) on a lethal cell 0.25 m
    ahead. Its rear must turn a quarter to the trail (as in the test above: -0.8 rad/s on the
    spot), but a turn swings the feet round inside the footprint onto that ground: it backs
    straight at 0.15 m/s instead. Once clear of it, it turns as before."""
    rig = _rig((1.0, 0.0), yaw=0.0)
    services = _services(rig, [(1.0, 1.0 - 0.1 * k) for k in range(11)])
    _lethal(services, (1.25, 0.0))
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.RUNNING
    assert rig.command == pytest.approx((-0.15, 0.0))
    rig.place(0.9, 0.0)  # 0.35 m from the cell: clear
    assert _tick(node, services, 0.2) == Status.RUNNING
    forward, yaw_rate = rig.command
    assert yaw_rate < 0.0


def test_backing_out_stops_when_straight_back_meets_lethal_ground_too():
    """The same, with a second lethal cell behind: cell (54, 41), 6 cells back and 1 aside of
    the robot's (60, 40), 0.304 m, outside the footprint. Straight back for 0.2 s (3 cm) puts the
    robot in cell 59, 0.255 m from it: a lethal cell it did not touch. The back-up stops."""
    rig = _rig((1.0, 0.0), yaw=0.0)
    services = _services(rig, [(1.0, 1.0 - 0.1 * k) for k in range(11)])
    _lethal(services, (1.25, 0.0), (0.725, 0.075))
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.FAILURE
    assert node.feedback_message.startswith("backing out stopped: lethal ground on both sides")
    assert rig.command == (0.0, 0.0)


def test_backing_out_of_contact_behind_it_walks_forwards_straight():
    """The lethal cell 0.25 m behind the base instead (the robot has turned since it came): it
    leaves the contact forwards, straight, at 0.15 m/s, not backing onto it."""
    rig = _rig((1.0, 0.0), yaw=0.0)
    services = _services(rig, [(1.0, 1.0 - 0.1 * k) for k in range(11)])
    _lethal(services, (0.775, 0.0))
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.RUNNING
    assert rig.command == pytest.approx((0.15, 0.0))
    assert node.feedback_message.startswith("leaving lethal ground forwards")


def test_a_way_back_of_a_few_centimetres_is_none():
    """Lethal ground 0.1 m back along the trail leaves a way back of 0.05 m: pure pursuit to a
    point that near would only turn the robot on the spot (beside a pit, swinging its feet onto
    it), so the back-up fails with the reason instead, without a command."""
    rig = _rig((1.0, 0.0), yaw=0.0)
    services = _services(rig, [(0.05 * k, 0.0) for k in range(21)])
    services.safety.lethal_under = lambda points: np.asarray(points)[:, 0] <= 0.9
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.FAILURE
    assert node.feedback_message == "no way back: 0.05 m of safe trail behind (at least 0.2 m)"
    assert rig.command in (None, (0.0, 0.0))


def _walked_in_and_turned(services_trail_end=(1.0, -0.1)):
    """Walked east along y = 0 to (1, 0) (0.05 m steps), turned to face -y and walked 0.1 m on:
    the robot at (1, -0.1), yaw -pi/2, rear facing +y. The kit's body box (0.65 x 0.32 m, grown
    by half a cell: 0.35 m ahead, 0.185 m aside) clears a relief cell centred at (1.225, -0.375)
    standing: 0.275 m ahead, 0.225 m to its left. A tick's turn on the spot to the left (0.8 rad/s
    for 0.2 s, 0.16 rad) brings the cell to 0.307 m ahead and 0.178 m aside: inside. From (1, 0)
    the same turn leaves it 0.406 m ahead, outside, and the cell lies 0.437 m from the base,
    beyond any corner's reach (0.362 m, and half a cell's diagonal, 0.035 m)."""
    rig = _rig(services_trail_end, yaw=-np.pi / 2)
    trail = [(0.05 * k, 0.0) for k in range(21)] + [(1.0, -0.05), (1.0, -0.1)]
    services = _services(rig, trail)
    _lethal(services, (1.23, -0.37))  # the cell (64, 32), centre (1.225, -0.375): lethal by geometry
    return rig, services


def test_where_the_trail_asks_for_a_turn_the_body_cannot_take_it_backs_straight_first():
    """Pure pursuit for the rear aims 0.15 m down the trail, at (0.85, 0): 0.98 rad off the rear's
    heading, a turn on the spot, which the relief refuses. It steps straight back instead, along
    the heading it walked in on; from (1, 0) the turn clears and it turns as the trail asks."""
    rig, services = _walked_in_and_turned()
    assert services.safety.body_problem(rig.pose, 0.0, 0.8, 0.2) is not None  # the turn, refused
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.RUNNING
    assert rig.command == pytest.approx((-0.15, 0.0))
    rig.place(1.0, 0.0, yaw=-np.pi / 2)
    assert _tick(node, services, 0.8) == Status.RUNNING
    # at the trail's bend: the rear (+y) to the west leg, a quarter turn counter-clockwise
    assert rig.command == pytest.approx((0.0, 0.8))


def test_the_straight_step_back_is_refused_onto_ground_not_known_safe():
    """The same, with the ground 0.15 m or more north of the trail never seen: the straight step
    (to y -0.085 at most) puts the footprint's 0.3 m rim over it, and the back-up stops as it
    did before, with the body's reason."""
    rig, services = _walked_in_and_turned()
    i0 = services.mapper.geometry.world_to_cell(np.array([[0.0, 0.15]]))[0][1]
    services.mapper.map["observed"][:, i0:] = False
    services.maps.invalidate()
    node = _back_up(services)
    assert _tick(node, services, 0.0) == Status.FAILURE
    assert node.feedback_message.startswith("backing up stopped: a turn on the spot would sweep the body over relief")
    assert rig.command == (0.0, 0.0)
