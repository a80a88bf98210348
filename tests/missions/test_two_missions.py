"""Missions are objects, not process state: two missions in one process, one after the other or
ticked in turn, give the same reports as when each runs alone in a process of its own."""

from __future__ import annotations

import json
import re

import pytest

from terraprobe.benchmarks import batch, scenarios
from terraprobe.loader import load_mission
from terraprobe.plugin_manager import load_registry
from terraprobe.runner import MissionRunner

pytestmark = [pytest.mark.sim, pytest.mark.slow]

#: Fields that hold wall-clock time: the rest of a report is the mission's own.
WALL = ("wall_time_s",)
#: Each run is cut at this mission time (s): long enough to map, probe and walk.
SIM_TIME_S = 30


def _same(report: dict) -> dict:
    return {k: v for k, v in report.items() if k not in WALL}


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    root = tmp_path_factory.mktemp("two")
    paths = scenarios.write(scenarios.generate(2, 5, "paper", sizes=(6.0, 7.0)), root)
    for path in paths:  # a batch runs the file as it is: the cut goes into the file
        text = path.read_text()
        assert text.count("limits: {sim_time:") == 1
        path.write_text(re.sub(r"limits: \{sim_time: [0-9.]+\}", f"limits: {{sim_time: {SIM_TIME_S}}}", text))
    return [str(p) for p in paths]


def _runner(path: str) -> MissionRunner:
    registry = load_registry(autoload=False)
    runner = MissionRunner(load_mission(path, ["plugins.rig.with.camera_processes=0"], registry), registry)
    runner.setup()
    return runner


def test_two_missions_in_one_process_report_as_they_do_alone(two, tmp_path):
    alone = []
    for k, path in enumerate(two):  # each in a forked process of its own, as a batch runs them
        spec = batch.RunSpec(f"s{k}", path, "default", load_mission(path).mission.seed, 1.0,
                             out_dir=str(tmp_path / f"alone-{k}"))
        rows = []
        batch.run_pool([spec], 1, rows.append)
        assert rows[0]["error"] is None, rows[0]["error"]
        alone.append(json.loads((tmp_path / f"alone-{k}" / "report.json").read_text()))
    # the batch runs under the default policy's overrides: the same tree as the missions' own
    assert [r["tree"] for r in alone] == ["default", "default"]

    in_turn = []
    for path in two:  # one after the other
        runner = _runner(path)
        runner.run()
        in_turn.append(runner.finish())
    assert [_same(r) for r in in_turn] == [_same(r) for r in alone]

    a, b = _runner(two[0]), _runner(two[1])  # both alive, ticked in turn
    assert a.namespace != b.namespace
    while a.outcome is None or b.outcome is None:
        for runner in (a, b):
            if runner.outcome is None:
                runner.tick()
        if a.outcome is None and b.outcome is None:
            assert a.blackboard.get("path") is not b.blackboard.get("path")
    interleaved = [a.finish(), b.finish()]
    assert [_same(r) for r in interleaved] == [_same(r) for r in alone]
    assert a.blackboard  # the last keys stay readable after close ...
    import py_trees

    assert not [k for k in py_trees.blackboard.Blackboard.storage if k.startswith((a.namespace + "/", b.namespace + "/"))]
