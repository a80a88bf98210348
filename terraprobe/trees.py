"""The YAML tree syntax (DESIGN section 4): validate a tree node, then build py_trees from it.

A node is a string (a registered behaviour) or a mapping with exactly one kind key::

    {sequence: NAME, children: [...], memory: true}    # memory defaults to true
    {selector: NAME, children: [...], memory: false}   # memory defaults to false (reactive)
    {parallel: NAME, children: [...], policy: all}     # all | one
    {behaviour: REGISTERED, name: NAME, with: {...}}
    {timeout: NAME, duration: 30.0, child: NODE}       # mission clock, not wall time
    {retry: NAME, attempts: 3, child: NODE}
    {repeat: NAME, count: 2, child: NODE}
    {inverter: NAME, child: NODE}                      # also failure_is_success, success_is_failure,
    {subtree: REGISTERED_TREE}                         # failure_is_running, running_is_failure, oneshot
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import py_trees

from terraprobe.components import create, validate_params
from terraprobe.decorators import MissionTimeout
from terraprobe.diagnostics import Locator, Problem

if TYPE_CHECKING:
    from terraprobe.plugin_manager import Registry
    from terraprobe.plugins_api import PluginContext

Status = py_trees.common.Status


@dataclass(frozen=True)
class _Kind:
    """A node kind: the keys it takes beside the kind key, with validators and defaults."""

    keys: dict[str, tuple[Callable[[Any], bool], str, Any]]  # key -> (check, expected, default)
    required: tuple[str, ...] = ()


def _is_bool(v: Any) -> bool:
    return isinstance(v, bool)


def _is_pos_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 1_000_000


def _is_duration(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v <= 86_400


def _is_list(v: Any) -> bool:
    return isinstance(v, list) and 1 <= len(v) <= 1000


def _always(_: Any) -> bool:
    return True


COMPOSITES: dict[str, _Kind] = {
    "sequence": _Kind({"children": (_is_list, "a non-empty list of nodes", None), "memory": (_is_bool, "true or false", True)}, ("children",)),
    "selector": _Kind({"children": (_is_list, "a non-empty list of nodes", None), "memory": (_is_bool, "true or false", False)}, ("children",)),
    "parallel": _Kind({"children": (_is_list, "a non-empty list of nodes", None), "policy": (lambda v: v in ("all", "one"), "all or one", "all")}, ("children",)),
}

DECORATORS: dict[str, _Kind] = {
    "timeout": _Kind({"child": (_always, "a node", None), "duration": (_is_duration, "seconds > 0", None)}, ("child", "duration")),
    "retry": _Kind({"child": (_always, "a node", None), "attempts": (_is_pos_int, "a whole number >= 1", None)}, ("child", "attempts")),
    "repeat": _Kind({"child": (_always, "a node", None), "count": (_is_pos_int, "a whole number >= 1", None)}, ("child", "count")),
    "inverter": _Kind({"child": (_always, "a node", None)}, ("child",)),
    "failure_is_success": _Kind({"child": (_always, "a node", None)}, ("child",)),
    "success_is_failure": _Kind({"child": (_always, "a node", None)}, ("child",)),
    "failure_is_running": _Kind({"child": (_always, "a node", None)}, ("child",)),
    "running_is_failure": _Kind({"child": (_always, "a node", None)}, ("child",)),
    "oneshot": _Kind({"child": (_always, "a node", None), "on": (lambda v: v in ("success", "completion"), "success or completion", "success")}, ("child",)),
}

OTHER: dict[str, _Kind] = {
    "behaviour": _Kind({"name": (lambda v: isinstance(v, str) and 0 < len(v) <= 100, "a name", None), "with": (lambda v: isinstance(v, dict), "a mapping of parameters", None)}),
    "subtree": _Kind({}),
}

ALL_KINDS = {**COMPOSITES, **DECORATORS, **OTHER}

MAX_TREE_DEPTH = 32


def _kind_of(node: dict) -> list[str]:
    return [k for k in node if k in ALL_KINDS]


def validate_tree(
    node: Any,
    registry: "Registry",
    locator: "Locator",
    loc: Sequence[str | int] = ("tree",),
    _stack: tuple[str, ...] = (),
) -> list["Problem"]:
    """Every problem in a tree node (recursively), each located at its key path."""
    loc = tuple(loc)
    problems: list[Problem] = []
    if len(loc) > MAX_TREE_DEPTH * 2 + 2:
        return [locator.problem(loc, f"tree deeper than {MAX_TREE_DEPTH} levels")]
    if isinstance(node, str):
        if loc == ("tree",) and node in registry.components["tree"]:
            return _validate_named_tree(node, registry, locator, loc, _stack)
        if node not in registry.components["behaviour"]:
            return [locator.problem(loc, _unknown("behaviour", node, registry.names("behaviour"), also=registry.names("tree") if loc == ("tree",) else ()))]
        return []
    if not isinstance(node, dict):
        return [locator.problem(loc, f"expected a behaviour name or a mapping with one of {', '.join(ALL_KINDS)}, found {type(node).__name__}")]
    kinds = _kind_of(node)
    if len(kinds) != 1:
        unknown = [k for k in node if k not in ALL_KINDS and not any(k in spec.keys for spec in ALL_KINDS.values())]
        if unknown and not kinds:
            close = difflib.get_close_matches(str(unknown[0]), list(ALL_KINDS), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            return [locator.problem(loc + (unknown[0],), f"unknown node kind {unknown[0]!r}{hint}; expected one of: {', '.join(ALL_KINDS)}")]
        return [locator.problem(loc, f"expected exactly one node kind key ({', '.join(ALL_KINDS)}), found {kinds or 'none'}")]
    kind = kinds[0]
    spec = ALL_KINDS[kind]
    label = node[kind]
    if not isinstance(label, str) or not label:
        problems.append(locator.problem(loc + (kind,), f"expected a name (string), found {label!r}"))
    for key in node:
        if key == kind:
            continue
        if key not in spec.keys:
            close = difflib.get_close_matches(str(key), list(spec.keys), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            problems.append(locator.problem(loc + (key,), f"unknown key {key!r} for a {kind}{hint}; expected one of: {', '.join(spec.keys) or '(none)'}"))
            continue
        check, expected, _ = spec.keys[key]
        if not check(node[key]):
            problems.append(locator.problem(loc + (key,), f"expected {expected}, found {node[key]!r}"))
    for key in spec.required:
        if key not in node:
            problems.append(locator.problem(loc, f"a {kind} needs {key!r}"))
    if problems:
        return problems
    if kind in COMPOSITES:
        for i, child in enumerate(node["children"]):
            problems += validate_tree(child, registry, locator, loc + ("children", i), _stack)
    elif kind in DECORATORS:
        problems += validate_tree(node["child"], registry, locator, loc + ("child",), _stack)
    elif kind == "behaviour":
        if label not in registry.components["behaviour"]:
            problems.append(locator.problem(loc + ("behaviour",), _unknown("behaviour", label, registry.names("behaviour"))))
        else:
            component = registry.components["behaviour"][label]
            problems += validate_params(component, node.get("with"), locator, loc + ("with",))[1]
    elif kind == "subtree":
        problems += _validate_named_tree(label, registry, locator, loc + ("subtree",), _stack)
    return problems


def _validate_named_tree(name: str, registry: "Registry", locator: "Locator", loc: tuple, stack: tuple[str, ...]) -> list["Problem"]:

    if name not in registry.components["tree"]:
        return [locator.problem(loc, _unknown("tree", name, registry.names("tree")))]
    if name in stack:
        return [locator.problem(loc, f"tree {name!r} includes itself ({' -> '.join(stack + (name,))})")]
    component = registry.components["tree"][name]
    try:
        spec = component.factory({}, None)
    except Exception as exc:
        return [locator.problem(loc, f"tree {name!r} from plugin {component.plugin!r} failed to build: {type(exc).__name__}: {exc}")]
    inner = Locator(f"<tree {name!r} from {component.plugin}>")
    found = validate_tree(spec, registry, inner, (), stack + (name,))
    return [locator.problem(loc, f"tree {name!r} is invalid: {p}") for p in found]


def _unknown(kind: str, name: str, known: list[str], also: Sequence[str] = ()) -> str:
    from terraprobe.plugin_manager import unknown_name_message

    message = unknown_name_message(name, known)
    if also:
        message += f" (or a tree: {', '.join(also)})"
    return message.replace("expected one of", f"expected a registered {kind}, one of", 1)


# --------------------------------------------------------------------------- building
def build_tree(node: Any, registry: "Registry", context: "PluginContext", _stack: tuple[str, ...] = (), _top: bool = True) -> py_trees.behaviour.Behaviour:
    """Build a py_trees subtree from a *validated* node (see :func:`validate_tree`)."""

    if isinstance(node, str):
        if _top and node in registry.components["tree"]:
            return _build_named(node, registry, context, _stack)
        return create(registry, "behaviour", node, {}, context, node)
    kind = _kind_of(node)[0]
    spec = ALL_KINDS[kind]
    label = node[kind]
    opts = {k: node.get(k, default) for k, (_, _, default) in spec.keys.items()}
    if kind in COMPOSITES:
        children = [build_tree(c, registry, context, _stack, False) for c in node["children"]]
        if kind == "sequence":
            return py_trees.composites.Sequence(label, memory=opts["memory"], children=children)
        if kind == "selector":
            return py_trees.composites.Selector(label, memory=opts["memory"], children=children)
        policy = py_trees.common.ParallelPolicy.SuccessOnAll() if opts["policy"] == "all" else py_trees.common.ParallelPolicy.SuccessOnOne()
        return py_trees.composites.Parallel(label, policy=policy, children=children)
    if kind in DECORATORS:
        child = build_tree(node["child"], registry, context, _stack, False)
        d = py_trees.decorators
        if kind == "timeout":
            return MissionTimeout(label, child, opts["duration"], context.clock)
        if kind == "retry":
            return d.Retry(label, child, num_failures=opts["attempts"])
        if kind == "repeat":
            return d.Repeat(label, child, num_success=opts["count"])
        if kind == "oneshot":
            policy = py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION if opts["on"] == "success" else py_trees.common.OneShotPolicy.ON_COMPLETION
            return d.OneShot(label, child, policy=policy)
        simple = {
            "inverter": d.Inverter,
            "failure_is_success": d.FailureIsSuccess,
            "success_is_failure": d.SuccessIsFailure,
            "failure_is_running": d.FailureIsRunning,
            "running_is_failure": d.RunningIsFailure,
        }
        return simple[kind](label, child)
    if kind == "behaviour":
        return create(registry, "behaviour", label, node.get("with"), context, opts["name"] or label)
    return _build_named(label, registry, context, _stack)


def _build_named(name: str, registry: "Registry", context: "PluginContext", stack: tuple[str, ...]) -> py_trees.behaviour.Behaviour:
    from terraprobe.errors import PluginError

    component = registry.get("tree", name)
    label = f"{component.plugin}:tree {name!r}"
    try:  # validated at load time without a context; built here with one: guard both ways
        spec = component.factory({}, context)
    except Exception as exc:
        raise PluginError(label, "its factory", f"{type(exc).__name__}: {exc}") from exc
    problems = validate_tree(spec, registry, Locator(f"<tree {name!r} from {component.plugin}>"), (), stack + (name,))
    if problems:
        raise PluginError(label, "its factory", f"returned an invalid tree: {problems[0]}")
    return build_tree(spec, registry, context, stack + (name,), False)
