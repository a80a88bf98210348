"""The legs carry the robot: it walks hard, ramp and soft ground, and falls on crust and pits."""

from __future__ import annotations

import math

import pytest

from tests.sim.helpers import make_rig, mission

pytestmark = pytest.mark.sim

L = 3.0
CASES = {
    "hard": mission(),
    "ramp10": mission(relief=[{"area": {"box": [0.5, -1.0, 0.5 + L, 1.0]}, "kind": "ramp",
                               "rise": L * math.tan(math.radians(10.0)), "axis": "x"}]),
    "soft": mission(patches=[{"name": "s", "area": {"box": [0.6, -1.0, 4.0, 1.0]}, "ground": "soft"}]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_walks_three_metres_without_falling(name):
    rig = make_rig(CASES[name])
    x0 = rig.state().pose.x
    rig.set_velocity(0.4, 0.0, deadline=math.inf)
    while rig.state().pose.x - x0 < 3.0 and rig.time < 12.0:
        rig.step(0.1)
        assert rig.fall() is None, rig.fall()
    st = rig.state()
    assert st.pose.x - x0 >= 3.0
    assert abs(st.pose.y) < 0.2
    # vertical support from the feet: the trunk stays at standing height above the ground
    assert 0.3 < st.z - rig.world.surface_height(st.pose.x, st.pose.y) < 0.5
    if name == "hard":
        assert rig.peak_foot_load > 0.5 * rig.mass * 9.81 * 0.9
    rig.close()


@pytest.mark.parametrize("ground", ["collapsible", "pit"])
def test_falls_soon_after_stepping_on(ground):
    import pybullet as p

    m = mission(patches=[{"name": "trap", "area": {"box": [1.0, -1.0, 3.0, 1.0]}, "ground": ground, "cover": "plants"}])
    rig = make_rig(m)
    rig.set_velocity(0.4, 0.0, deadline=math.inf)
    first = None
    while rig.time < 10.0 and rig.fall() is None:
        rig.step(0.05)
        toes = [s[4] for s in p.getLinkStates(rig._rid, rig._toes, physicsClientId=rig._cid)]
        if first is None and any(t[0] >= 1.0 for t in toes):
            first = rig.time
    fall = rig.fall()
    assert fall is not None and first is not None
    assert fall.stamp - first <= 3.0
    assert fall.position[0] > 0.5
    rig.close()


def test_stop_stands_still_on_the_legs():
    rig = make_rig(mission())
    rig.set_velocity(0.4, 0.2, deadline=math.inf)
    rig.step(1.5)
    rig.stop()
    rig.step(1.0)
    a = rig.state()
    rig.step(1.0)
    b = rig.state()
    assert math.hypot(b.pose.x - a.pose.x, b.pose.y - a.pose.y) < 0.01
    assert b.speed < 0.02 and rig.fall() is None
    rig.close()


def test_turns_with_yaw_rate():
    rig = make_rig(mission())
    rig.set_velocity(0.0, 0.5, deadline=math.inf)
    rig.step(2.0)
    assert 0.8 < rig.state().pose.yaw < 1.2
    rig.close()


def test_clock_and_peak_foot_load():
    rig = make_rig(mission())
    for _ in range(7):
        rig.step(0.03)  # not a multiple of the physics step
    assert abs(rig.time - 0.21) < 1 / 240
    # standing, each of four feet carries at least a quarter of the weight; the running peak
    # of a trotting foot carries half of it: 0.5 m g, about 122 N for the 24.8 kg rig, above
    # the paper's F_hard of 100 N (the paper's caveat, which the runner reports)
    assert rig.peak_foot_load >= 0.5 * rig.mass * 9.81 > 100.0
    rig.close()


def test_a_command_holds_until_its_deadline_then_the_base_stops():
    """The cmd_vel watchdog: one 0.4 m/s command with the default deadline (0.5 s) carries the
    robot at most 0.4 * 0.5 = 0.2 m, and it stands by 2 s; the same command renewed every 0.2 s
    keeps it walking (2 s at 0.4 m/s, less the ~0.5 s ramp up: over 0.6 m)."""
    from terraprobe.rig import COMMAND_TIMEOUT_S

    assert COMMAND_TIMEOUT_S == 0.5
    once, renewed = make_rig(mission()), make_rig(mission())
    x0 = once.state().pose.x
    once.set_velocity(0.4, 0.0)
    once.step(2.0)
    for _ in range(10):
        renewed.set_velocity(0.4, 0.0)
        renewed.step(0.2)
    assert once.state().pose.x - x0 < 0.2
    assert once.state().speed < 0.05
    assert renewed.state().pose.x - x0 > 0.6
    assert renewed.state().speed > 0.3
    once.close()
    renewed.close()


def test_commands_are_clipped_to_the_rigs_speed_limits():
    rig = make_rig(mission(bounds=(-1.0, -2.5, 12.0, 2.5)))
    limits = rig.speed_limits
    assert (limits.forward, limits.yaw_rate) == (1.0, 0.8)
    rig.set_velocity(5.0, 0.0, deadline=math.inf)
    speeds = []
    while rig.time < 6.0:
        rig.step(0.2)
        assert rig.fall() is None, rig.fall()
        speeds.append(rig.state().speed)
    assert sum(speeds[-10:]) / 10 == pytest.approx(limits.forward, rel=0.05)
    rig.close()
