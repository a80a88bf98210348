"""The built-in terraprobe_behaviours and terraprobe_trees hooks register what the paper needs."""

import py_trees
import pytest

from terraprobe.loader import Locator
from terraprobe.plugin_manager import load_registry
from terraprobe.plugins_api import PluginContext
from terraprobe.trees import build_tree, validate_tree

PIPELINE = ["perceive", "plan-path", "detect-questionable", "select-probe-point", "approach", "pause",
            "probe", "estimate-collapsibility", "update-map", "retract-arm", "resume", "follow-path"]


@pytest.fixture(scope="module")
def registry():
    return load_registry(autoload=False)


def test_terraprobe_behaviours_registers_the_pipeline(registry):
    names = registry.names("behaviour")
    for name in PIPELINE + ["goal-reached", "stop", "avoid-region", "footprint-safe"]:
        assert name in names
    assert all(c.distribution == "terraprobe" for c in registry.all())


@pytest.mark.parametrize("tree", ["default", "vision-only", "cautious"])
def test_terraprobe_trees_are_valid(registry, tree):
    spec = registry.get("tree", tree).factory({}, None)
    assert validate_tree(spec, registry, Locator(tree), ()) == []


def _leaves(root):
    return [b.name for b in root.iterate() if not b.children and not isinstance(b, py_trees.decorators.Decorator)]


def test_default_tree_orders_the_papers_pipeline(registry):
    root = build_tree("default", registry, PluginContext(mission=None))
    leaves = _leaves(root)
    order = [leaves.index(name) for name in PIPELINE]
    assert order == sorted(order), leaves


def test_vision_only_never_probes(registry):
    root = build_tree("vision-only", registry, PluginContext(mission=None))
    leaves = _leaves(root)
    assert "probe" not in leaves and "detect-questionable" not in leaves
    follow = next(b for b in root.iterate() if b.name == "follow-path")
    assert follow.params.trust_vision is True


@pytest.mark.parametrize("tree, trusts", [("default", False), ("vision-only", True), ("cautious", False)])
def test_the_safety_policy_is_set_once_from_the_tree(registry, tree, trusts):
    from terraprobe.runner import tree_safety_policy

    policy = tree_safety_policy(build_tree(tree, registry, PluginContext(mission=None)))
    assert policy.allow_questionable is trusts


def test_a_tree_whose_followers_disagree_on_the_policy_is_refused(registry):
    from terraprobe.errors import PluginError
    from terraprobe.runner import tree_safety_policy

    spec = {"sequence": "both", "children": [
        {"behaviour": "follow-path", "name": "trusting", "with": {"trust_vision": True}},
        {"behaviour": "follow-path", "name": "careful"}]}
    with pytest.raises(PluginError, match="'trusting': .*allow_questionable=True.*'careful': .*allow_questionable=False"):
        tree_safety_policy(build_tree(spec, registry, PluginContext(mission=None)))


def test_followers_of_one_name_that_disagree_are_refused_too(registry):
    from terraprobe.errors import PluginError
    from terraprobe.runner import tree_safety_policy

    spec = {"sequence": "both", "children": [
        {"behaviour": "follow-path", "with": {"trust_vision": True}}, "follow-path"]}
    with pytest.raises(PluginError, match="'follow-path': .*True.*'follow-path': .*False"):
        tree_safety_policy(build_tree(spec, registry, PluginContext(mission=None)))


def test_behaviours_declare_their_blackboard_keys(registry):
    root = build_tree("default", registry, PluginContext(mission=None))
    probe = next(b for b in root.iterate() if b.name == "probe")
    keys = {k.split("/")[-1] for k in probe.bb.read} | {k.split("/")[-1] for k in probe.bb.write}
    assert keys == {"target", "samples", "press"}
