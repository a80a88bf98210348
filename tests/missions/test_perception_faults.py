"""Camera faults on the paper's mission (real pybullet physics, the ``faulty`` rig): the base
stands still within one tick of the frame-age bound, every stop is in the report with its
cause, and the mission goes on and finishes when frames return."""

from __future__ import annotations

import re

import numpy as np
import pytest

from terraprobe.loader import load_mission
from terraprobe.plugin_manager import load_registry
from terraprobe.runner import MissionRunner
from terraprobe.testing import TRUE_LABELS

pytestmark = [pytest.mark.sim, pytest.mark.slow]

FAULTS = "[{kind: frame_missing, start_s: 10, duration_s: 3}, {kind: depth_nan, start_s: 30, duration_s: 3}]"


@pytest.fixture(scope="module")
def run():
    registry = load_registry(autoload=False)
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, f"plugins.rig={{use: faulty, with: {{wraps: {{use: pybullet}}, faults: {FAULTS}}}}}"], registry)
    runner = MissionRunner(loaded, registry)
    runner.setup()
    commands = []  # (t, forward m/s, yaw rate rad/s) the base is stepped with, every tick
    step = runner.rig.step

    def recording_step(duration):
        commands.append((runner.rig.time, *runner.rig.inner._cmd))
        step(duration)

    runner.rig.step = recording_step
    while runner.outcome is None:
        runner.tick()
    report = runner.report()
    runner.close()
    return loaded.mission, report, np.array(commands)


def test_the_mission_finishes_safely(run):
    _, report, _ = run
    assert report["outcome"] == "reached"
    assert report["falls"] == [] and report["safety_violations"] == []


def test_each_fault_stops_the_base_within_one_tick_of_the_bound(run):
    mission, report, commands = run
    stops = report["perception_stops"]
    assert [s["t"] for s in stops] == [pytest.approx(10.8, abs=0.21), pytest.approx(30.8, abs=0.21)]
    assert "has no valid depth" in stops[1]["cause"]
    bound, tick = mission.limits.max_frame_age, mission.limits.period
    for stop, (start, end) in zip(stops, [(10.0, 13.0), (30.0, 33.0)]):
        age = float(re.search(r"is (\d+\.\d) s old", stop["cause"]).group(1))
        assert bound < age <= bound + tick + 1e-6  # stopped at the first tick past the bound
        assert end <= stop["until"] <= end + 2 * tick  # and back once a frame is integrated again
        during = commands[(commands[:, 0] >= stop["t"] - 1e-6) & (commands[:, 0] < stop["until"] - 1e-6)]
        assert len(during) >= 10 and not np.any(during[:, 1:])  # every step of the stop: zero velocity
    assert any(e.startswith("stopped: the newest frame in the maps") for _, e in report["events"])


@pytest.fixture(scope="module")
def jumped():
    """The paper mission with odometry jumping 0.5 m along +x at 20 s and staying off."""
    registry = load_registry(autoload=False)
    faults = "[{kind: odom_jump, start_s: 20, duration_s: null, value: 0.5}]"
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, f"plugins.rig={{use: faulty, with: {{wraps: {{use: pybullet}}, faults: {faults}}}}}"], registry)
    runner = MissionRunner(loaded, registry)
    runner.setup()
    runner.run()
    report = runner.report()
    truth = runner.rig.inner.inner.state().pose  # the simulated robot's own pose, under both odometries
    correction = runner.rig.correction
    runner.close()
    return loaded.mission, report, truth, correction


def test_an_odometry_jump_stops_the_base_and_the_mission_finishes(jumped):
    mission, report, truth, correction = jumped
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and report["safety_violations"] == []
    [stop] = report["perception_stops"]
    assert stop["t"] == pytest.approx(20.0, abs=1e-6)
    # the 0.5 m jump plus the tick's own walk, in whatever direction: at most robot.speed / rate
    # = 0.08 m either way
    jumped_m = float(re.search(r"odometry jumped ([0-9.]+) m in one tick", stop["cause"]).group(1))
    walk = mission.robot.speed * mission.limits.period
    assert 0.5 - walk <= jumped_m <= 0.5 + walk
    # back once a frame captured after the jump is in the maps: the camera's latency plus a tick or two
    assert 20.0 < stop["until"] <= 20.0 + 0.6
    assert any("the map frame absorbs it" in e for _, e in report["events"])


def test_the_map_frame_absorbs_the_jump_so_the_robot_ends_at_the_true_goal(jumped):
    mission, report, truth, correction = jumped
    # the correction undoes the jump, less at most one tick of the walk it predicted
    assert correction.x == pytest.approx(-0.5, abs=mission.robot.speed / mission.limits.rate)
    assert correction.y == pytest.approx(0.0, abs=0.02) and correction.yaw == 0.0
    goal = np.asarray(mission.goal.position)
    believed = np.asarray(report["final_pose"][:2])
    assert np.linalg.norm(believed - goal) <= mission.goal.tolerance
    assert np.linalg.norm(np.array([truth.x, truth.y]) - goal) <= mission.goal.tolerance + 0.1
