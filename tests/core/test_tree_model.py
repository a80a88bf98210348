"""The typed tree model: each node kind parses to its own frozen class with the syntax's defaults
filled in, and each malformed node is reported with its message at its key path and line."""

import py_trees
import pydantic
import pytest

from terraprobe.diagnostics import Locator, Problem
from terraprobe.errors import MissionError
from terraprobe.plugin_manager import Component, Registry
from terraprobe.plugins_api import PluginContext
from terraprobe.tree_model import (
    KINDS, BehaviourNode, FailureIsRunningNode, FailureIsSuccessNode, InverterNode, OneShotNode,
    ParallelNode, Ref, RepeatNode, RetryNode, RunningIsFailureNode, SelectorNode, SequenceNode,
    SubtreeNode, SuccessIsFailureNode, TimeoutNode, parse_tree,
)
from terraprobe.trees import build_tree, validate_tree

ALL_KINDS = ("sequence, selector, parallel, timeout, retry, repeat, inverter, failure_is_success, "
             "success_is_failure, failure_is_running, running_is_failure, oneshot, behaviour, subtree")
#: The lines of a mission whose tree starts on line 3, its children on line 4, one per line.
LINES = {("tree",): 3, ("tree", "children"): 4, ("tree", "children", 0): 5, ("tree", "children", 1): 6, ("tree", "children", 2): 7}


def parsed(raw):
    node, problems = parse_tree(raw, Locator("m.yaml", dict(LINES)))
    assert problems == []
    return node


def problems_of(raw, check=None):
    node, problems = parse_tree(raw, Locator("m.yaml", dict(LINES)), check=check)
    assert node is None
    return problems


def at(line, path, message):
    return Problem("m.yaml", line, path, message)


# ------------------------------------------------------------------ parsing: one class per kind
def test_a_bare_string_is_a_reference_by_name():
    assert parsed("perceive") == Ref(name="perceive")


def test_sequence_remembers_and_selector_reacts_by_default():
    assert parsed({"sequence": "s", "children": ["a"]}) == SequenceNode(label="s", children=(Ref(name="a"),), memory=True)
    assert parsed({"selector": "s", "children": ["a", "b"]}) == SelectorNode(label="s", children=(Ref(name="a"), Ref(name="b")), memory=False)
    assert parsed({"sequence": "s", "memory": False, "children": ["a"]}).memory is False
    assert parsed({"selector": "s", "memory": True, "children": ["a"]}).memory is True


def test_parallel_needs_all_children_by_default():
    assert parsed({"parallel": "p", "children": ["a"]}) == ParallelNode(label="p", children=(Ref(name="a"),), policy="all")
    assert parsed({"parallel": "p", "policy": "one", "children": ["a"]}).policy == "one"


def test_decorators_hold_their_child_and_parameters():
    assert parsed({"timeout": "t", "duration": 30, "child": "a"}) == TimeoutNode(label="t", child=Ref(name="a"), duration=30.0)
    assert parsed({"retry": "r", "attempts": 3, "child": "a"}) == RetryNode(label="r", child=Ref(name="a"), attempts=3)
    assert parsed({"repeat": "r", "count": 2, "child": "a"}) == RepeatNode(label="r", child=Ref(name="a"), count=2)
    assert parsed({"oneshot": "o", "child": "a"}) == OneShotNode(label="o", child=Ref(name="a"), on="success")
    assert parsed({"oneshot": "o", "on": "completion", "child": "a"}).on == "completion"


@pytest.mark.parametrize("kind, cls", [
    ("inverter", InverterNode), ("failure_is_success", FailureIsSuccessNode), ("success_is_failure", SuccessIsFailureNode),
    ("failure_is_running", FailureIsRunningNode), ("running_is_failure", RunningIsFailureNode),
])
def test_status_decorators(kind, cls):
    assert parsed({kind: "d", "child": {"subtree": "small"}}) == cls(label="d", child=SubtreeNode(label="small"))
    assert KINDS[kind] is cls


def test_a_behaviour_node_is_named_after_its_behaviour_unless_named():
    assert parsed({"behaviour": "pause"}) == BehaviourNode(label="pause", name="pause", params={})
    node = parsed({"behaviour": "pause", "name": "long-pause", "with": {"duration": 1.0}})
    assert (node.label, node.name, node.params) == ("pause", "long-pause", {"duration": 1.0})


def test_nodes_are_frozen():
    node = parsed({"sequence": "s", "children": ["a"]})
    with pytest.raises(pydantic.ValidationError):
        node.memory = False


# ------------------------------------------------------------------ malformed nodes
def test_an_unknown_kind_is_located_at_its_key_with_a_hint():
    assert problems_of({"sequense": "s", "children": ["a"]}) == [
        at(3, "tree.sequense", f"unknown node kind 'sequense' (did you mean 'sequence'?); expected one of: {ALL_KINDS}")]


def test_a_mapping_needs_exactly_one_kind_key():
    assert problems_of({"behaviour": "a", "selector": "b"}) == [
        at(3, "tree", f"expected exactly one node kind key ({ALL_KINDS}), found ['behaviour', 'selector']")]
    assert problems_of({"children": ["a"]}) == [at(3, "tree", f"expected exactly one node kind key ({ALL_KINDS}), found none")]


def test_a_node_is_a_string_or_a_mapping():
    assert problems_of({"sequence": "s", "children": ["a", 42]}) == [
        at(6, "tree.children[1]", f"expected a behaviour name or a mapping with one of {ALL_KINDS}, found int")]


def test_wrong_values_say_what_was_expected():
    assert problems_of({"sequence": "", "children": ["a"]}) == [at(3, "tree.sequence", "expected a name (string), found ''")]
    assert problems_of({"sequence": "s", "memory": "yes", "children": ["a"]}) == [at(3, "tree.memory", "expected true or false, found 'yes'")]
    assert problems_of({"parallel": "p", "policy": "some", "children": ["a"]}) == [at(3, "tree.policy", "expected all or one, found 'some'")]
    assert problems_of({"retry": "r", "attempts": True, "child": "a"}) == [at(3, "tree.attempts", "expected a whole number >= 1, found True")]
    assert problems_of({"repeat": "r", "count": 2.0, "child": "a"}) == [at(3, "tree.count", "expected a whole number >= 1, found 2.0")]
    assert problems_of({"timeout": "t", "duration": 0, "child": "a"}) == [at(3, "tree.duration", "expected seconds > 0, found 0")]
    assert problems_of({"oneshot": "o", "on": "failure", "child": "a"}) == [at(3, "tree.on", "expected success or completion, found 'failure'")]
    assert problems_of({"behaviour": "b", "name": None}) == [at(3, "tree.name", "expected a name, found None")]
    assert problems_of({"behaviour": "b", "with": [1]}) == [at(3, "tree.with", "expected a mapping of parameters, found [1]")]


def test_children_are_a_non_empty_list():
    assert problems_of({"selector": "s", "children": []}) == [at(4, "tree.children", "expected a non-empty list of nodes, found []")]
    assert problems_of({"selector": "s", "children": ("a",)}) == [at(4, "tree.children", "expected a non-empty list of nodes, found ('a',)")]


def test_unknown_keys_name_the_keys_of_that_kind():
    assert problems_of({"sequence": "s", "memroy": True, "children": ["a"]}) == [
        at(3, "tree.memroy", "unknown key 'memroy' for a sequence (did you mean 'memory'?); expected one of: children, memory")]
    assert problems_of({"subtree": "small", "name": "x"}) == [at(3, "tree.name", "unknown key 'name' for a subtree; expected one of: (none)")]


def test_missing_keys_are_reported_at_the_node_in_field_order():
    assert problems_of({"timeout": "t"}) == [at(3, "tree", "a timeout needs 'child'"), at(3, "tree", "a timeout needs 'duration'")]


def test_a_nodes_problems_come_name_first_then_as_written_then_missing():
    assert problems_of({"retry": 5, "atempts": 1, "attempts": 0}) == [
        at(3, "tree.retry", "expected a name (string), found 5"),
        at(3, "tree.atempts", "unknown key 'atempts' for a retry (did you mean 'attempts'?); expected one of: child, attempts"),
        at(3, "tree.attempts", "expected a whole number >= 1, found 0"),
        at(3, "tree", "a retry needs 'child'"),
    ]


def test_a_malformed_node_hides_its_childrens_problems_but_not_its_siblings():
    assert problems_of({"sequence": "s", "memory": 1, "children": [42]}) == [at(3, "tree.memory", "expected true or false, found 1")]
    assert problems_of({"sequence": "s", "children": [{"inverter": "i"}, {"retry": "r", "attempts": 2, "child": 7}]}) == [
        at(5, "tree.children[0]", "a inverter needs 'child'"),
        at(6, "tree.children[1].child", f"expected a behaviour name or a mapping with one of {ALL_KINDS}, found int"),
    ]


def test_trees_deeper_than_32_levels_are_refused_at_the_first_level_too_deep():
    def nested(levels):
        node = "a"
        for _ in range(levels):
            node = {"sequence": "s", "children": [node]}
        return node

    assert parsed(nested(32)) is not None  # the leaf sits at level 32
    assert problems_of(nested(33)) == [at(5, "tree" + ".children[0]" * 33, "tree deeper than 32 levels")]


def test_the_check_hook_sees_each_leaf_and_its_problems_keep_document_order():
    seen = []

    def check(leaf, loc):
        seen.append((leaf, loc))
        return [Locator("m.yaml", dict(LINES)).problem(loc, "not registered")] if isinstance(leaf, Ref) and leaf.name == "x" else []

    raw = {"sequence": "s", "children": ["x", {"retry": "r"}, {"behaviour": "b"}]}
    assert problems_of(raw, check) == [
        at(5, "tree.children[0]", "not registered"),
        at(6, "tree.children[1]", "a retry needs 'child'"),
        at(6, "tree.children[1]", "a retry needs 'attempts'"),
    ]
    assert seen == [(Ref(name="x"), ("tree", "children", 0)), (BehaviourNode(label="b"), ("tree", "children", 2))]


# ------------------------------------------------------------------ the model against a registry
class Leaf(py_trees.behaviour.Behaviour):
    def __init__(self, name, params, context):
        super().__init__(name)

    def update(self):
        return py_trees.common.Status.SUCCESS


def registry():
    reg = Registry()
    reg.components["behaviour"]["fixed"] = Component("behaviour", "fixed", Leaf, "test", "test")
    reg.components["tree"]["loop"] = Component("tree", "loop", lambda p, c: {"inverter": "i", "child": {"subtree": "loop"}}, "test", "test")
    return reg


def test_a_tree_that_includes_itself_is_refused_with_the_cycle():
    problems = validate_tree({"sequence": "s", "children": [{"subtree": "loop"}]}, registry(), Locator("m.yaml", dict(LINES)))
    assert problems == [at(5, "tree.children[0].subtree",
                           "tree 'loop' is invalid: <tree 'loop' from test>:1: child.subtree: tree 'loop' includes itself (loop -> loop)")]


def test_a_parsed_tree_builds_like_its_syntax():
    raw = {"selector": "root", "children": [{"sequence": "s", "children": ["fixed"]}, {"behaviour": "fixed", "name": "f2"}]}
    context = PluginContext(mission=None)
    from_model = build_tree(parsed(raw), registry(), context)
    from_raw = build_tree(raw, registry(), context)
    for root in (from_model, from_raw):
        assert [type(n).__name__ for n in root.iterate()] == ["Leaf", "Sequence", "Leaf", "Selector"]
        assert [n.name for n in root.iterate()] == ["fixed", "s", "f2", "root"]
        assert root.memory is False and root.children[0].memory is True


def test_building_malformed_syntax_raises_with_its_problems():
    with pytest.raises(MissionError, match=r"tree.children: expected a non-empty list of nodes, found \[\]"):
        build_tree({"sequence": "s", "children": []}, registry(), PluginContext(mission=None))


def test_a_loaded_mission_carries_its_tree_parsed_once():
    """The loader parses and checks ``tree:`` against the registry and keeps the typed tree; the
    runner builds from it (a second parse would be a second source of truth)."""
    from terraprobe.loader import load_mission
    from terraprobe.plugin_manager import load_registry
    from terraprobe.tree_model import Ref, SequenceNode

    registry = load_registry(autoload=False)
    loaded = load_mission("plants-on-soft-soil", ["tree={sequence: walk, children: [perceive, plan-path, follow-path]}"], registry)
    assert isinstance(loaded.tree, SequenceNode) and loaded.tree.label == "walk" and loaded.tree.memory is True
    assert all(isinstance(c, Ref) for c in loaded.tree.children)
    assert [c.name for c in loaded.tree.children] == ["perceive", "plan-path", "follow-path"]
    assert load_mission("plants-on-soft-soil").tree is None  # no registry: nothing was checked
