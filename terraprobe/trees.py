"""Trees against the registry: check the names a tree uses, then build py_trees from it.

The syntax itself (DESIGN section 4) is parsed into typed nodes by :mod:`terraprobe.tree_model`.
Here the parsed leaves are checked against what plugins register (behaviours and their ``with:``
parameters, named trees and whether one includes itself), and a valid tree becomes py_trees.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import py_trees

from terraprobe.components import create, validate_params
from terraprobe.decorators import MissionTimeout
from terraprobe.diagnostics import Locator, Problem
from terraprobe.errors import MissionError, PluginError
from terraprobe.tree_model import (
    BehaviourNode, FailureIsRunningNode, FailureIsSuccessNode, InverterNode, Leaf, OneShotNode,
    ParallelNode, Ref, RepeatNode, RetryNode, RunningIsFailureNode, SelectorNode, SequenceNode,
    SubtreeNode, SuccessIsFailureNode, TimeoutNode, TreeNode, parse_tree,
)
from terraprobe.yaml_safe import Loc

if TYPE_CHECKING:
    from terraprobe.plugin_manager import Registry
    from terraprobe.plugins_api import PluginContext

#: Where a mission keeps its tree: at this key path a bare string may name a registered tree.
TOP: Loc = ("tree",)

_STATUS_MAPS: dict[type, type[py_trees.decorators.Decorator]] = {
    InverterNode: py_trees.decorators.Inverter,
    FailureIsSuccessNode: py_trees.decorators.FailureIsSuccess,
    SuccessIsFailureNode: py_trees.decorators.SuccessIsFailure,
    FailureIsRunningNode: py_trees.decorators.FailureIsRunning,
    RunningIsFailureNode: py_trees.decorators.RunningIsFailure,
}


def check_tree(node: Any, registry: "Registry", locator: Locator,
               loc: Sequence[str | int] = TOP) -> tuple[TreeNode | None, list[Problem]]:
    """Parse a tree node and check its names: ``(typed tree, [])``, or ``(None, problems)``
    with every problem, each located at its key path. The typed tree is what :func:`build_tree`
    builds from, so a mission's tree is parsed once."""
    node, problems = _validated(node, registry, locator, tuple(loc), ())
    return (None, problems) if problems else (node, [])


def validate_tree(node: Any, registry: "Registry", locator: Locator, loc: Sequence[str | int] = TOP) -> list[Problem]:
    """Every problem in a tree node (recursively), each located at its key path."""
    return check_tree(node, registry, locator, loc)[1]


def _validated(raw: Any, registry: "Registry", locator: Locator, loc: Loc, stack: tuple[str, ...]) -> tuple[TreeNode | None, list[Problem]]:
    """Parse ``raw`` and check its names; ``stack`` holds the named trees it lies inside."""

    def check(leaf: Leaf, at: Loc) -> list[Problem]:
        behaviours = registry.components["behaviour"]
        if isinstance(leaf, Ref):
            if at == TOP and leaf.name in registry.components["tree"]:
                return _check_named(leaf.name, registry, locator, at, stack)
            if leaf.name not in behaviours:
                return [locator.problem(at, _unknown("behaviour", leaf.name, registry.names("behaviour"), also=registry.names("tree") if at == TOP else ()))]
            return []
        if isinstance(leaf, SubtreeNode):
            return _check_named(leaf.label, registry, locator, at + ("subtree",), stack)
        if leaf.label not in behaviours:
            return [locator.problem(at + ("behaviour",), _unknown("behaviour", leaf.label, registry.names("behaviour")))]
        return validate_params(behaviours[leaf.label], leaf.params, locator, at + ("with",))[1]

    return parse_tree(raw, locator, loc, check)


def _check_named(name: str, registry: "Registry", locator: Locator, loc: Loc, stack: tuple[str, ...]) -> list[Problem]:
    """The problems of registered tree ``name`` used at ``loc``, each restated there."""
    if name not in registry.components["tree"]:
        return [locator.problem(loc, _unknown("tree", name, registry.names("tree")))]
    if name in stack:
        return [locator.problem(loc, f"tree {name!r} includes itself ({' -> '.join(stack + (name,))})")]
    component = registry.components["tree"][name]
    try:
        spec = component.factory({}, None)
    except Exception as exc:
        return [locator.problem(loc, f"tree {name!r} from plugin {component.plugin!r} failed to build: {type(exc).__name__}: {exc}")]
    found = _validated(spec, registry, _named_locator(name, component.plugin), (), stack + (name,))[1]
    return [locator.problem(loc, f"tree {name!r} is invalid: {p}") for p in found]


def _named_locator(name: str, plugin: str) -> Locator:
    return Locator(f"<tree {name!r} from {plugin}>")


def _unknown(kind: str, name: str, known: list[str], also: Sequence[str] = ()) -> str:
    from terraprobe.plugin_manager import unknown_name_message

    message = unknown_name_message(name, known)
    if also:
        message += f" (or a tree: {', '.join(also)})"
    return message.replace("expected one of", f"expected a registered {kind}, one of", 1)


# --------------------------------------------------------------------------- building
def build_tree(node: Any, registry: "Registry", context: "PluginContext") -> py_trees.behaviour.Behaviour:
    """Build py_trees from a tree node that :func:`validate_tree` accepts (raw syntax, as in a
    mission's ``tree:``, or already parsed); a malformed one raises :class:`MissionError`."""
    if not isinstance(node, TreeNode):
        node, problems = parse_tree(node, Locator("<tree>"), TOP)
        if node is None:
            raise MissionError(problems)
    return _build(node, registry, context, (), top=True)


def _build(node: TreeNode, registry: "Registry", context: "PluginContext", stack: tuple[str, ...], top: bool) -> py_trees.behaviour.Behaviour:
    """One node and below; ``top``: a bare string may name a registered tree."""

    def below(child: TreeNode) -> py_trees.behaviour.Behaviour:
        return _build(child, registry, context, stack, top=False)

    d = py_trees.decorators
    match node:
        case Ref(name=name):
            if top and name in registry.components["tree"]:
                return _build_named(name, registry, context, stack)
            return create(registry, "behaviour", name, {}, context, name)
        case SequenceNode():
            return py_trees.composites.Sequence(node.label, memory=node.memory, children=[below(c) for c in node.children])
        case SelectorNode():
            return py_trees.composites.Selector(node.label, memory=node.memory, children=[below(c) for c in node.children])
        case ParallelNode():
            children = [below(c) for c in node.children]
            policy = py_trees.common.ParallelPolicy.SuccessOnAll() if node.policy == "all" else py_trees.common.ParallelPolicy.SuccessOnOne()
            return py_trees.composites.Parallel(node.label, policy=policy, children=children)
        case TimeoutNode():
            return MissionTimeout(node.label, below(node.child), node.duration, context.clock)
        case RetryNode():
            return d.Retry(node.label, below(node.child), num_failures=node.attempts)
        case RepeatNode():
            return d.Repeat(node.label, below(node.child), num_success=node.count)
        case OneShotNode():
            policy = py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION if node.on == "success" else py_trees.common.OneShotPolicy.ON_COMPLETION
            return d.OneShot(node.label, below(node.child), policy=policy)
        case BehaviourNode():
            return create(registry, "behaviour", node.label, node.params, context, node.name)
        case SubtreeNode():
            return _build_named(node.label, registry, context, stack)
        case InverterNode() | FailureIsSuccessNode() | SuccessIsFailureNode() | FailureIsRunningNode() | RunningIsFailureNode():
            return _STATUS_MAPS[type(node)](node.label, below(node.child))
    raise TypeError(f"not a tree node: {node!r}")


def _build_named(name: str, registry: "Registry", context: "PluginContext", stack: tuple[str, ...]) -> py_trees.behaviour.Behaviour:
    component = registry.get("tree", name)
    label = f"{component.plugin}:tree {name!r}"
    try:  # validated at load time without a context; built here with one: guard both ways
        spec = component.factory({}, context)
    except Exception as exc:
        raise PluginError(label, "its factory", f"{type(exc).__name__}: {exc}") from exc
    node, problems = _validated(spec, registry, _named_locator(name, component.plugin), (), stack + (name,))
    if node is None:
        raise PluginError(label, "its factory", f"returned an invalid tree: {problems[0]}")
    return _build(node, registry, context, stack + (name,), top=False)
