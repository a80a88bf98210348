"""The inline tree syntax builds the py_trees it describes; the timeout uses the mission clock."""

import py_trees
from pydantic import BaseModel, ConfigDict

from terraprobe.decorators import MissionTimeout
from terraprobe.loader import Locator
from terraprobe.plugin_manager import Component, Registry
from terraprobe.plugins_api import PluginContext
from terraprobe.trees import build_tree, validate_tree

Status = py_trees.common.Status


class CountParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    result: str = "success"


class Fixed(py_trees.behaviour.Behaviour):
    Params = CountParams

    def __init__(self, name, params, context):
        super().__init__(name)
        self.result = {"success": Status.SUCCESS, "failure": Status.FAILURE, "running": Status.RUNNING}[params.result]

    def update(self):
        return self.result


def registry():
    reg = Registry()
    reg.components["behaviour"]["fixed"] = Component("behaviour", "fixed", Fixed, "test", "test")
    reg.components["tree"]["small"] = Component("tree", "small", lambda p, c: {"sequence": "s", "children": ["fixed"]}, "test", "test")
    return reg


def test_every_node_kind_builds():
    spec = {
        "selector": "root",
        "children": [
            {"inverter": "inv", "child": "fixed"},
            {"retry": "again", "attempts": 2, "child": {"behaviour": "fixed", "name": "f2", "with": {"result": "failure"}}},
            {"parallel": "both", "policy": "one", "children": ["fixed", "fixed"]},
            {"subtree": "small"},
            {"timeout": "t", "duration": 1.0, "child": "fixed"},
        ],
    }
    reg = registry()
    assert validate_tree(spec, reg, Locator("x"), ("tree",)) == []
    root = build_tree(spec, reg, PluginContext(mission=None))
    assert isinstance(root, py_trees.composites.Selector)
    kinds = [type(c).__name__ for c in root.children]
    assert kinds == ["Inverter", "Retry", "Parallel", "Sequence", "MissionTimeout"]
    assert root.children[1].decorated.name == "f2"
    assert root.children[1].decorated.result == Status.FAILURE


def test_validate_reports_bad_nodes_with_paths():
    reg = registry()
    spec = {"sequence": "s", "children": ["fixd", {"retry": "r", "child": "fixed"}, {"behaviour": "fixed", "with": {"result": 3}}]}
    problems = validate_tree(spec, reg, Locator("m.yaml"), ("tree",))
    text = [str(p) for p in problems]
    assert any("tree.children[0]" in t and "did you mean 'fixed'" in t for t in text)
    assert any("tree.children[1]" in t and "attempts" in t for t in text)
    assert any("tree.children[2].with.result" in t for t in text)


def test_mission_timeout_uses_the_mission_clock_not_wall_time():
    now = [0.0]
    child = Fixed("running", CountParams(result="running"), None)
    timeout = MissionTimeout("t", child, duration=2.0, clock=lambda: now[0])
    timeout.tick_once()
    assert timeout.status == Status.RUNNING
    now[0] = 1.9
    timeout.tick_once()
    assert timeout.status == Status.RUNNING
    now[0] = 2.0  # 2 s of mission time: times out however little wall time passed
    timeout.tick_once()
    assert timeout.status == Status.FAILURE
    assert child.status == Status.INVALID
    assert "timed out" in timeout.feedback_message
