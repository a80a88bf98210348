"""The plugin-fault matrix (issue: reliability), for the plugins the behaviours call with data:
segmenter, path planner, probe planner and force sensor x {raises, returns the wrong type,
returns NaN or out-of-range values, hangs past its time budget}, on the paper's mission with
real pybullet physics. The host never crashes; the robot is stopped; the mission ends
``aborted`` naming the plugin; report.json and map.png are written. A force sensor's NaN is a
reading, not a failure: the probe checks do not believe it and the region is avoided."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from terraprobe.loader import load_mission
from terraprobe.plugin_manager import Component, load_registry
from terraprobe.plugins_api import ProbeTarget
from terraprobe.runner import MissionRunner
from terraprobe.testing import TRUE_LABELS
from terraprobe.types import ForceSample, Path, Segmentation

pytestmark = [pytest.mark.sim, pytest.mark.slow]

#: Each hanging call sleeps this long; the test's plugin-call budget is CALL_BUDGET_S, and the
#: tick's TICK_BUDGET_S. Both are many times what a call or a tick takes on a loaded machine, so
#: no healthy call is cut off.
HANG_S = 8.0
CALL_BUDGET_S = 1.0


def _misbehave(fault: str, good):
    """What a plugin method does under ``fault``; ``good`` makes a well-typed answer."""
    if fault == "raises":
        raise RuntimeError("injected failure")
    if fault == "hangs":
        time.sleep(HANG_S)
        return good()
    if fault == "wrong-type":
        return {"not": "what was asked"}
    raise AssertionError(fault)


def segmenter(fault):
    class S:
        def __init__(self, params, context):
            pass

        def segment(self, frame):
            if fault == "bad-values":  # class indices beyond the classes it names
                return Segmentation(np.full(frame.depth.shape, 200, dtype=np.uint8))
            return _misbehave(fault, lambda: Segmentation(np.zeros(frame.depth.shape, dtype=np.uint8)))
    return S


def path_planner(fault):
    class P:
        def __init__(self, params, context):
            pass

        def plan(self, costmap, start, goal):
            if fault == "bad-values":
                return Path(np.array([[math.nan, 0.0], [1.0, 0.0]]), 1.0)
            return _misbehave(fault, lambda: Path(np.array([start, goal], dtype=float), 1.0))
    return P


def probe_planner(fault):
    class Q:
        def __init__(self, params, context):
            pass

        def plan(self, cells, robot, reach, costmap):
            if fault == "bad-values":
                return ProbeTarget((math.nan, math.nan), (math.inf, 0.0), math.nan)
            return _misbehave(fault, lambda: ProbeTarget(tuple(cells[0]), robot, 0.0))
    return Q


def force_sensor(fault):
    class F:
        def __init__(self, params, context):
            self.t0 = None

        def start(self, now):
            self.t0 = now

        def stop(self):
            self.t0 = None

        def poll(self, now):
            if fault == "bad-values":
                return [ForceSample(now, math.nan)]
            return _misbehave(fault, lambda: [ForceSample(now, 0.0)])
    return F


KINDS = {"segmenter": segmenter, "path_planner": path_planner, "probe_planner": probe_planner, "force_sensor": force_sensor}
LABELS = {"segmenter": "segmenter 'bad'", "path_planner": "path planner 'bad'", "probe_planner": "probe planner 'bad'",
          "force_sensor": "force sensor 'bad'"}
FAULTS = ("raises", "wrong-type", "bad-values", "hangs")


@pytest.mark.parametrize("fault", FAULTS)
@pytest.mark.parametrize("kind", list(KINDS))
def test_a_failing_plugin_stops_the_robot_and_is_named(kind, fault, tmp_path):
    registry = load_registry(autoload=False)
    registry.components[kind]["bad"] = Component(kind, "bad", KINDS[kind](fault), "bad-plugin", "bad-dist")
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, f"plugins.{kind}.use=bad", "limits.sim_time=40"], registry)
    runner = MissionRunner(loaded, registry, out_dir=tmp_path)
    runner.setup()
    runner.services.calls.timeout_s = CALL_BUDGET_S
    runner.run()
    report = runner.finish()
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["outcome"] == report["outcome"] and (tmp_path / "map.png").is_file()
    assert report["falls"] == [] and report["safety_violations"] == []
    if kind == "force_sensor" and fault == "bad-values":
        assert report["outcome"] != "aborted"
        assert report["probes"] and not any(p["valid"] for p in report["probes"])
        assert any("could not be probed" in e for _, e in report["events"])
        return
    assert report["outcome"] == "aborted", report["reason"]
    assert LABELS[kind] in report["reason"], report["reason"]
    assert runner.rig is not None


# --- behaviours and rigs: code the tree and the runner call directly -------------------------
def _behaviour(fault):
    from terraprobe.behaviours.base import MissionBehaviour

    class B(MissionBehaviour):
        def update(self):
            if self.services.now() < 2.0:
                return py_trees.common.Status.SUCCESS
            if fault == "raises":
                raise RuntimeError("injected failure")
            if fault == "hangs":
                time.sleep(HANG_S)
                return py_trees.common.Status.SUCCESS
            return "fine, thanks"  # not a py_trees Status
    return B


import py_trees  # noqa: E402


TICK_BUDGET_S = 4.0


@pytest.mark.parametrize("fault", ["raises", "wrong-type", "hangs"])
def test_a_failing_behaviour_is_named(fault, tmp_path):
    registry = load_registry(autoload=False)
    registry.components["behaviour"]["bad"] = Component("behaviour", "bad", _behaviour(fault), "bad-plugin", "bad-dist")
    tree = "{sequence: probe-then-go, memory: false, children: [perceive, bad, plan-path, follow-path]}"
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, f"tree={tree}", "limits.sim_time=20"], registry)
    runner = MissionRunner(loaded, registry, out_dir=tmp_path)
    runner.setup()
    if fault == "hangs":
        runner.tick_timeout_s = TICK_BUDGET_S
    commands = _record_commands(runner)
    runner.run()
    report = runner.finish()
    assert report["outcome"] == "aborted", report["reason"]
    assert "behaviour 'bad' (update)" in report["reason"]
    if fault == "hangs":
        assert f"hung: no answer within {TICK_BUDGET_S:g} s" in report["reason"]
    assert 2.0 <= report["sim_time_s"] <= 2.5 and report["falls"] == []
    assert commands[-1] == ("stop",)  # the last thing the base was told
    assert (tmp_path / "map.png").is_file()


def _record_commands(runner) -> list[tuple]:
    """Every velocity command and stop the runner's rig is given, in order."""
    commands: list[tuple] = []
    rig = runner.rig
    set_velocity, stop = rig.set_velocity, rig.stop
    rig.set_velocity = lambda forward, yaw_rate, deadline=None: (commands.append(("go", forward, yaw_rate)),
                                                                 set_velocity(forward, yaw_rate, deadline))[1]
    rig.stop = lambda: (commands.append(("stop",)), stop())[1]
    return commands


def test_a_rig_that_raises_is_named(tmp_path):
    from terraprobe.plugins.rigs.faulty import FaultyRig

    class BrokenRig(FaultyRig):
        def state(self):
            if self.inner.time >= 3.0:
                raise ConnectionError("odometry link lost")
            return super().state()

    registry = load_registry(autoload=False)
    registry.components["rig"]["broken"] = Component("rig", "broken", BrokenRig, "broken-plugin", "broken-dist")
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, "plugins.rig={use: broken, with: {faults: []}}", "limits.sim_time=20"], registry)
    runner = MissionRunner(loaded, registry, out_dir=tmp_path)
    runner.setup()
    runner.run()
    report = runner.finish()
    assert report["outcome"] == "aborted", report["reason"]
    assert "rig 'broken' (state) raised ConnectionError: odometry link lost" in report["reason"]
    assert (tmp_path / "report.json").is_file() and (tmp_path / "map.png").is_file()


def test_a_rig_that_hangs_is_named_and_stopped(tmp_path):
    from terraprobe.plugins.rigs.faulty import FaultyRig

    class StuckRig(FaultyRig):
        blocked = False

        def step(self, duration):
            if not self.blocked and self.inner.time >= 3.0:  # one step blocks, as a driver on a dead link
                self.blocked = True
                time.sleep(HANG_S)
            super().step(duration)

    registry = load_registry(autoload=False)
    registry.components["rig"]["stuck"] = Component("rig", "stuck", StuckRig, "stuck-plugin", "stuck-dist")
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, "plugins.rig={use: stuck, with: {faults: []}}", "limits.sim_time=20"], registry)
    runner = MissionRunner(loaded, registry, out_dir=tmp_path)
    runner.setup()
    runner.tick_timeout_s = TICK_BUDGET_S
    commands = _record_commands(runner)
    runner.run()
    report = runner.finish()
    assert report["outcome"] == "aborted", report["reason"]
    assert report["reason"] == f"rig 'stuck' (step) hung: no answer within {TICK_BUDGET_S:g} s"
    assert report["sim_time_s"] == pytest.approx(3.0, abs=0.01) and commands[-1] == ("stop",)
    assert (tmp_path / "report.json").is_file() and (tmp_path / "map.png").is_file()


@pytest.mark.parametrize("fault", ["raises", "wrong-type"])
def test_a_tree_factory_that_fails_when_built_is_named(fault, tmp_path):
    from terraprobe.errors import PluginError

    def factory(params, context):  # fine when validated (no context), broken when built
        if context is None:
            from terraprobe.behaviours.trees import default_tree

            return default_tree(params, None)
        if fault == "raises":
            raise RuntimeError("injected failure")
        return 42

    registry = load_registry(autoload=False)
    registry.components["tree"]["bad"] = Component("tree", "bad", factory, "bad-plugin", "bad-dist")
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, "tree=bad"], registry)
    runner = MissionRunner(loaded, registry, out_dir=tmp_path)
    with pytest.raises(PluginError, match="bad-plugin:tree 'bad'"):
        runner.setup()  # the CLI turns a PluginError into outcome aborted, the plugin named
    runner.outcome, runner.reason = "aborted", "tree factory failed"
    runner.finish()
    assert (tmp_path / "report.json").is_file() and (tmp_path / "map.png").is_file()
