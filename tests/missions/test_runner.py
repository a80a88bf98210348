"""The runner: preemption, plugin failures, the CLI's outputs and the rerun recording."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import py_trees
import pytest

from terraprobe.cli import main
from terraprobe.loader import load_mission
from terraprobe.plugin_manager import Component, load_registry
from terraprobe.rig import ArmPhase
from terraprobe.runner import MissionRunner
from terraprobe.testing import TRUE_LABELS

pytestmark = [pytest.mark.sim, pytest.mark.slow]
Status = py_trees.common.Status


def _runner(tmp_path, *overrides, registry=None, record=False):
    registry = registry or load_registry(autoload=False)
    loaded = load_mission("plants-on-soft-soil", [TRUE_LABELS, *overrides], registry)
    runner = MissionRunner(loaded, registry, out_dir=tmp_path, record=record)
    runner.setup()
    return runner


def _tick_until_probing(runner, limit=400):
    while runner.ticks < limit:
        runner.tick()
        tip = runner.tree.tip()
        if tip is not None and tip.name == "probe" and runner.rig.arm_status().phase in (ArmPhase.PRESSING, ArmPhase.HOLDING):
            return
    pytest.fail("the robot never started probing")


def _count_terminations(root):
    counts: Counter = Counter()
    for behaviour in root.iterate():
        original = behaviour.terminate

        def wrapped(new_status, _b=behaviour, _orig=original):
            counts[id(_b)] += 1
            _orig(new_status)

        behaviour.terminate = wrapped
    return counts


def test_goal_reached_while_probing_retracts_the_arm_and_terminates_each_running_behaviour_once(tmp_path):
    runner = _runner(tmp_path)
    try:
        _tick_until_probing(runner)
        running = [b for b in runner.tree.root.iterate() if b.status == Status.RUNNING]
        assert any(b.name == "probe" for b in running)
        counts = _count_terminations(runner.tree.root)
        runner.mission.goal.position = [float(v) for v in runner.rig.state().pose.xy]  # the goal moves here
        runner.tick()
        assert runner.outcome == "reached"
        for b in running:
            assert counts[id(b)] == 1, f"{b.name} terminated {counts[id(b)]} times"
        runner.rig.step(2.0)
        assert runner.rig.arm_status().phase == ArmPhase.STOWED
    finally:
        runner.finish()


def test_abort_while_probing_retracts_the_arm(tmp_path):
    runner = _runner(tmp_path)
    try:
        _tick_until_probing(runner)
        running = [b for b in runner.tree.root.iterate() if b.status == Status.RUNNING]
        counts = _count_terminations(runner.tree.root)
        runner.services.abort("operator pressed stop")
        runner.tick()
        assert runner.outcome == "aborted" and runner.reason == "operator pressed stop"
        assert all(counts[id(b)] == 1 for b in running)
        assert runner.rig.arm_status().phase in (ArmPhase.RETRACTING, ArmPhase.STOWED)
        runner.rig.step(2.0)
        assert runner.rig.arm_status().phase == ArmPhase.STOWED
    finally:
        report = runner.finish()
    assert report["outcome"] == "aborted"
    assert (tmp_path / "report.json").exists() and (tmp_path / "map.png").exists()


class RaisingSegmenter:
    def __init__(self, params, context):
        self.calls = 0

    def segment(self, frame):
        self.calls += 1
        if self.calls >= 3:
            raise RuntimeError("model file corrupted")
        from terraprobe.types import Segmentation

        return Segmentation(np.zeros(frame.depth.shape, np.uint8))


def _runner_with_plugin(tmp_path, kind: str, name: str, factory):
    """The paper mission with one plugin of ``kind`` replaced by ``factory`` registered as ``name``."""
    registry = load_registry(autoload=False)
    registry.components[kind][name] = Component(kind, name, factory, f"{name}-plugin", f"{name}-dist")
    return _runner(tmp_path, f"plugins.{kind}.use={name}", registry=registry)


def test_a_plugin_that_raises_aborts_the_mission_safely_and_is_named(tmp_path):
    runner = _runner_with_plugin(tmp_path, "segmenter", "flaky", RaisingSegmenter)
    runner.run()
    report = runner.finish()
    assert report["outcome"] == "aborted"
    assert "segmenter 'flaky'" in report["reason"] and "model file corrupted" in report["reason"]
    # ticks 1 and 2 both get the frame captured at t = 0 (the camera's latency is 0.1 s, a tick
    # 0.2 s) and the second is not segmented again: the third call comes on tick 4
    assert report["ticks"] == 4
    assert runner.rig is not None
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["outcome"] == "aborted"


def _stamp_keeper(rate_hz):
    class StampKeeper:
        """Labels nothing; keeps the stamps of the frames it is asked to segment."""

        def __init__(self, params, context):
            self.rate_hz = rate_hz
            self.stamps: list[float] = []

        def segment(self, frame):
            from terraprobe.types import Segmentation

            self.stamps.append(round(float(frame.stamp), 6))
            return Segmentation(np.zeros(frame.depth.shape, np.uint8))

    return StampKeeper


@pytest.mark.parametrize("rate_hz, want", [
    # the camera captures every 0.2 s and delivers 0.1 s later, the tree ticks every 0.2 s up to
    # 3.8 s: with a rate, the first capture of each 0.5 s slot (2 a second); without, every one
    (2.0, [0.0, 0.6, 1.0, 1.6, 2.0, 2.6, 3.0, 3.6]),
    (None, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 2.8, 3.0, 3.2, 3.4, 3.6]),
])
def test_a_segmenter_with_a_rate_gets_one_frame_a_slot_and_only_those_are_mapped(tmp_path, rate_hz, want):
    runner = _runner_with_plugin(tmp_path, "segmenter", "keeper", _stamp_keeper(rate_hz))
    seg = runner.services.segmenter
    try:
        while runner.rig.state().stamp < 4.0 - 1e-9 and runner.outcome is None:
            runner.tick()
            # a frame left out never reaches the maps: the maps are only ever as new as the
            # newest frame the segmenter labelled
            if runner.services.maps.last_frame_stamp is not None:
                assert round(runner.services.maps.last_frame_stamp, 6) == seg.stamps[-1]
        assert runner.outcome is None and runner.perception_stops == []
    finally:
        runner.finish()
    assert seg.stamps == want


def test_cli_run_writes_report_picture_and_a_recording_rerun_can_read(tmp_path, capsys):
    from terraprobe.viz.rrd import entity_paths, verify

    out = tmp_path / "run"
    code = main(["run", "plants-on-soft-soil", "--out", str(out), "--record", "--set", "limits.sim_time=25"])
    printed = capsys.readouterr().out
    assert "tick" in printed and "probes" in printed  # live progress
    report = json.loads((out / "report.json").read_text())
    assert code == (0 if report["outcome"] == "reached" else 1)
    assert report["outcome"] == "timeout"  # 25 s is enough to probe the bush, not to arrive
    for key in ("mission", "outcome", "sim_time_s", "wall_time_s", "ticks", "distance_m", "probes",
                "falls", "regions_entered", "final_pose", "reason"):
        assert key in report
    assert report["probes"] and report["probes"][0]["region"] == "bush"
    assert (out / "map.png").stat().st_size > 10_000
    rrd = out / "mission.rrd"
    verify(rrd)
    entities = entity_paths(rrd)
    for entity in ("camera/rgb", "camera/depth", "camera/segmentation", "map/traversability", "world/robot",
                   "world/trajectory", "world/path", "world/probes", "probe/force", "tree/status"):
        assert entity in entities, f"{entity} missing from {sorted(entities)}"


def test_cli_run_with_an_invalid_mission_exits_2_and_still_writes_a_report(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("terraprobe: 1\nname: bad\nworld: {bounds: [0, 0, 10, 10]}\ngoal: {position: [5, 5]}\nterrain: {resolution: -1}\n")
    out = tmp_path / "out"
    assert main(["run", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:5: terrain.resolution" in err and "Traceback" not in err
    report = json.loads((out / "report.json").read_text())
    assert report["outcome"] == "error" and report["problems"]
    assert (out / "map.png").exists()


class NanPlanner:
    """A path planner that answers with NaN points."""

    def __init__(self, params, context):
        pass

    def plan(self, costmap, start, goal):
        from terraprobe.types import Path

        return Path(np.array([[float("nan"), 0.0], [1.0, 0.0]]), 1.0)


def test_a_plugin_that_returns_nan_aborts_the_mission_and_is_named(tmp_path):
    runner = _runner_with_plugin(tmp_path, "path_planner", "nan", NanPlanner)
    runner.run()
    report = runner.finish()
    assert report["outcome"] == "aborted"
    assert "path planner 'nan'" in report["reason"] and "non-finite" in report["reason"]
    assert report["ticks"] == 1 and report["distance_m"] == 0.0


class HangingSegmenter:
    """A segmenter that never answers in time."""

    def __init__(self, params, context):
        pass

    def segment(self, frame):
        import time

        time.sleep(3.0)


def test_a_plugin_that_hangs_aborts_the_mission_and_is_named(tmp_path):
    runner = _runner_with_plugin(tmp_path, "segmenter", "stuck", HangingSegmenter)
    runner.services.calls.timeout_s = 0.5  # the default is 30 s of wall time
    runner.tick()
    report = runner.finish()
    assert report["outcome"] == "aborted"
    assert "segmenter 'stuck' hung" in report["reason"]


def test_bench_missions_tabulates_against_expectations(tmp_path, capsys):
    assert main(["bench", "missions", "soft-but-walkable", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    (row,) = summary["missions"]
    assert row["mission"] == "soft-but-walkable" and row["outcome"] == "reached"
    # at least two presses: the first reads an intermediate C (~0.5), which speaks for 0.5 m
    # until a second press 0.25 m deep agrees with it (probing.intermediate_coverage,
    # probing.confirm_depth); the 2 m of grass beyond their reach may take a third
    assert row["as_expected"] and row["unmet"] == [] and row["probes"] >= 2 and row["falls"] == 0
    assert summary["success_rate"] == 1.0
    assert (tmp_path / "soft-but-walkable" / "report.json").exists()


def test_tick_overhead_benchmark_measures_both_figures_and_restores_perceive(monkeypatch):
    # the figures themselves are timings (reported, never asserted); what is checked is that the
    # harness ticks the real mission, subtracts work, and puts perceive's own update back
    from terraprobe.benchmarks import mission_perf

    made = []
    real = mission_perf._runner

    def keep(*args):
        made.append(real(*args))
        return made[-1]

    monkeypatch.setattr(mission_perf, "_runner", keep)
    without, live = mission_perf.tick_overheads_ms(ticks=4)
    assert 0.0 < without and 0.0 < live
    (runner,) = made
    assert runner.ticks == 0  # the harness ticks the tree itself, never the runner's loop
    perceive = next(n for n in runner.tree.root.iterate() if n.name == "perceive")
    assert perceive.update.__qualname__.startswith("_checked_update")  # the runner's checked update again
    assert perceive.update() in tuple(py_trees.common.Status)  # ... calling perceive's own
    assert len(runner.services.log.probes) == 0 and runner.services.maps.version > 0


def test_outcomes_are_one_list():
    # the schema's expect.outcome accepts exactly the outcomes a report can hold
    import typing

    from terraprobe.report import Outcome
    from terraprobe.schema import Outcome as SchemaOutcome

    assert set(typing.get_args(SchemaOutcome)) == {o.value for o in Outcome}


def test_an_invalid_mission_report_has_every_key_a_run_has(tmp_path, capsys):
    from terraprobe import cli
    from terraprobe.report import Report, Outcome

    bad = tmp_path / "bad.yaml"
    bad.write_text("terraprobe: 1\nname: bad\n")
    assert cli.main(["run", str(bad), "--out", str(tmp_path / "out"), "--seed", "4", "--quiet"]) == 2
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert set(Report("x", Outcome.REACHED).to_dict()) <= set(report)
    assert report["outcome"] == "error" and report["seed"] == 4 and report["events"] == []
    assert any("goal" in p for p in report["problems"])
    assert (tmp_path / "out" / "map.png").exists()
