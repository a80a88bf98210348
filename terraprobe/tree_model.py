"""The typed model of the YAML tree syntax (DESIGN section 4) and the one parser that reads it.

A node is a string (a registered behaviour; at the top of a mission's tree, a registered tree
first) or a mapping with exactly one kind key, whose value is the node's name::

    {sequence: NAME, children: [...], memory: true}    # memory defaults to true
    {selector: NAME, children: [...], memory: false}   # memory defaults to false (reactive)
    {parallel: NAME, children: [...], policy: all}     # all | one
    {behaviour: REGISTERED, name: NAME, with: {...}}
    {timeout: NAME, duration: 30.0, child: NODE}       # mission clock, not wall time
    {retry: NAME, attempts: 3, child: NODE}
    {repeat: NAME, count: 2, child: NODE}
    {inverter: NAME, child: NODE}                      # also failure_is_success, success_is_failure,
    {subtree: REGISTERED_TREE}                         # failure_is_running, running_is_failure, oneshot

Each kind is one frozen pydantic model; its fields hold the keys beside the kind key, with their
types, ranges and defaults, and each field's ``description`` is what an error says was expected.
:func:`parse_tree` turns the syntax into these models and reports what is malformed at its key
path. Whether a name is registered is not the syntax's business: :mod:`terraprobe.trees` checks
names (through the ``check`` hook, so its problems stay in document order) and builds py_trees.
"""

from __future__ import annotations

import difflib
import functools
from collections.abc import Callable, Sequence
from typing import Annotated, Any, ClassVar, Literal, TypeAlias, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from terraprobe.diagnostics import Locator, Problem
from terraprobe.yaml_safe import Loc

#: Levels a tree may nest (a subtree counts from its own top).
MAX_TREE_DEPTH = 32
#: Children a composite may have.
MAX_CHILDREN = 1000


class Ref(BaseModel):
    """The bare-string shorthand: a registered behaviour by name, with no parameters. At the top
    of a mission's tree it names a registered tree when there is one of that name."""

    model_config = ConfigDict(frozen=True, strict=True, extra="forbid")

    name: str


class _Node(BaseModel):
    """A node written as a mapping. ``label`` is the kind key's value: the name the node shows in
    a rendered tree (for a behaviour, the registered behaviour; for a subtree, the tree)."""

    model_config = ConfigDict(frozen=True, strict=True, extra="forbid", validate_by_name=True, validate_by_alias=True)

    kind: ClassVar[str]
    label: Annotated[str, Field(min_length=1)]


class _Composite(_Node):
    """A node that ticks a list of children."""

    children: Annotated[tuple[TreeNode, ...], Field(min_length=1, max_length=MAX_CHILDREN, description="a non-empty list of nodes")]


class SequenceNode(_Composite):
    """Children in order until one fails; with ``memory`` a RUNNING child is resumed next tick."""

    kind: ClassVar[str] = "sequence"
    memory: bool = Field(True, description="true or false")


class SelectorNode(_Composite):
    """Children in order until one succeeds; reactive (from the first child every tick) unless ``memory``."""

    kind: ClassVar[str] = "selector"
    memory: bool = Field(False, description="true or false")


class ParallelNode(_Composite):
    """All children every tick; SUCCESS when ``all`` (or ``one``) of them succeeded."""

    kind: ClassVar[str] = "parallel"
    policy: Literal["all", "one"] = Field("all", description="all or one")


class _Decorator(_Node):
    """A node that wraps one child and changes what it returns."""

    child: TreeNode = Field(description="a node")


class TimeoutNode(_Decorator):
    """FAILURE when the child still runs ``duration`` s of mission time after it started."""

    kind: ClassVar[str] = "timeout"
    duration: float = Field(gt=0, le=86_400, description="seconds > 0")


class RetryNode(_Decorator):
    """Re-run a failing child; FAILURE once it has failed ``attempts`` times."""

    kind: ClassVar[str] = "retry"
    attempts: int = Field(ge=1, le=1_000_000, description="a whole number >= 1")


class RepeatNode(_Decorator):
    """Run the child until it has succeeded ``count`` times."""

    kind: ClassVar[str] = "repeat"
    count: int = Field(ge=1, le=1_000_000, description="a whole number >= 1")


class InverterNode(_Decorator):
    """SUCCESS <-> FAILURE."""

    kind: ClassVar[str] = "inverter"


class FailureIsSuccessNode(_Decorator):
    """FAILURE becomes SUCCESS."""

    kind: ClassVar[str] = "failure_is_success"


class SuccessIsFailureNode(_Decorator):
    """SUCCESS becomes FAILURE."""

    kind: ClassVar[str] = "success_is_failure"


class FailureIsRunningNode(_Decorator):
    """FAILURE becomes RUNNING."""

    kind: ClassVar[str] = "failure_is_running"


class RunningIsFailureNode(_Decorator):
    """RUNNING becomes FAILURE."""

    kind: ClassVar[str] = "running_is_failure"


class OneShotNode(_Decorator):
    """Run the child once, to ``success`` or to any ``completion``, then keep its result."""

    kind: ClassVar[str] = "oneshot"
    on: Literal["success", "completion"] = Field("success", description="success or completion")


class BehaviourNode(_Node):
    """A registered behaviour (``label``) with parameters; ``name`` (default: ``label``) tells
    several instances of one behaviour apart."""

    kind: ClassVar[str] = "behaviour"
    name: str = Field(default_factory=lambda data: data["label"], min_length=1, max_length=100, description="a name")
    params: dict[Any, Any] = Field(default_factory=dict, alias="with", description="a mapping of parameters")


class SubtreeNode(_Node):
    """A registered tree (``label``), in place."""

    kind: ClassVar[str] = "subtree"


TreeNode: TypeAlias = Union[
    Ref, SequenceNode, SelectorNode, ParallelNode, TimeoutNode, RetryNode, RepeatNode, InverterNode,
    FailureIsSuccessNode, SuccessIsFailureNode, FailureIsRunningNode, RunningIsFailureNode, OneShotNode,
    BehaviourNode, SubtreeNode,
]
#: The nodes that name something a plugin registers: what the ``check`` hook is called on.
Leaf: TypeAlias = Union[Ref, BehaviourNode, SubtreeNode]
LeafCheck: TypeAlias = Callable[[Leaf, Loc], list[Problem]]

#: Kind key -> model, in the order error messages list the kinds.
KINDS: dict[str, type[_Node]] = {cls.kind: cls for cls in (
    SequenceNode, SelectorNode, ParallelNode, TimeoutNode, RetryNode, RepeatNode, InverterNode,
    FailureIsSuccessNode, SuccessIsFailureNode, FailureIsRunningNode, RunningIsFailureNode, OneShotNode,
    BehaviourNode, SubtreeNode,
)}

for _cls in (_Composite, _Decorator, *KINDS.values()):
    _cls.model_rebuild()


@functools.cache
def _keys_of(cls: type[_Node]) -> dict[str, str]:
    """The keys a node of ``cls`` takes beside its kind key, as written -> field name."""
    return {field.alias or name: name for name, field in cls.model_fields.items() if name != "label"}


#: Every key some kind takes beside its kind key: a mapping with one of these but no kind key
#: lacks its kind rather than misspelling it.
_ANY_KEY = frozenset(key for cls in KINDS.values() for key in _keys_of(cls))

#: What a nested field holds before its nodes are parsed: a list of anything, any one value.
_RAW_SHAPES: dict[str, Any] = {"children": list[Any], "child": Any}


@functools.cache
def _raw_adapter(cls: type[_Node], name: str) -> TypeAdapter[Any]:
    """Checks a raw value for field ``name`` of ``cls``: the field's own type and constraints,
    except that nested nodes are left to the parser."""
    field = cls.model_fields[name]
    shape = _RAW_SHAPES.get(name, field.annotation)
    annotated = Annotated[(shape, *field.metadata)] if field.metadata else shape
    return TypeAdapter(annotated, config=ConfigDict(strict=True))


def _accepts(cls: type[_Node], name: str, value: Any) -> bool:
    try:
        _raw_adapter(cls, name).validate_python(value)
    except ValidationError:
        return False
    return True


def parse_tree(
    raw: Any,
    locator: Locator,
    loc: Sequence[str | int] = ("tree",),
    check: LeafCheck | None = None,
) -> tuple[TreeNode | None, list[Problem]]:
    """Parse ``raw``, a node in the tree syntax, into the typed model.

    Returns ``(node, [])``, or ``(None, problems)`` with every problem found, each at its key path
    below ``loc``. A node whose own keys are wrong is reported alone, not with its children.
    ``check`` is called on every leaf that parses, with the leaf's key path; its problems join the
    others in document order.
    """
    problems: list[Problem] = []
    node = _parse(raw, locator, tuple(loc), check, problems)
    return (None if problems else node), problems


def _parse(raw: Any, locator: Locator, loc: Loc, check: LeafCheck | None, problems: list[Problem]) -> TreeNode | None:
    """Parse one node (and below) at ``loc``, appending its problems; None where it is malformed."""
    if len(loc) > MAX_TREE_DEPTH * 2 + 2:
        problems.append(locator.problem(loc, f"tree deeper than {MAX_TREE_DEPTH} levels"))
        return None
    if isinstance(raw, str):
        return _checked(Ref(name=raw), loc, check, problems)
    if not isinstance(raw, dict):
        problems.append(locator.problem(loc, f"expected a behaviour name or a mapping with one of {', '.join(KINDS)}, found {type(raw).__name__}"))
        return None
    cls = _kind(raw, locator, loc, problems)
    if cls is None:
        return None
    own = _own_problems(cls, raw, locator, loc)
    if own:
        problems += own
        return None
    before = len(problems)
    values = {key: value for key, value in raw.items() if key != cls.kind}
    if "children" in values:
        values["children"] = tuple(_parse(c, locator, loc + ("children", i), check, problems) for i, c in enumerate(values["children"]))
    if "child" in values:
        values["child"] = _parse(values["child"], locator, loc + ("child",), check, problems)
    if len(problems) > before:
        return None
    node = cls.model_validate({"label": raw[cls.kind], **values})
    return _checked(node, loc, check, problems) if isinstance(node, (BehaviourNode, SubtreeNode)) else node


def _checked(leaf: Leaf, loc: Loc, check: LeafCheck | None, problems: list[Problem]) -> Leaf:
    if check is not None:
        problems += check(leaf, loc)
    return leaf


def _kind(raw: dict[Any, Any], locator: Locator, loc: Loc, problems: list[Problem]) -> type[_Node] | None:
    """The model for a mapping's one kind key; None, with the problem, without exactly one."""
    kinds = [key for key in raw if key in KINDS]
    if len(kinds) == 1:
        return KINDS[kinds[0]]
    unknown = [key for key in raw if key not in KINDS and key not in _ANY_KEY]
    if unknown and not kinds:
        problems.append(locator.problem(loc + (unknown[0],), f"unknown node kind {unknown[0]!r}{_hint(unknown[0], KINDS)}; expected one of: {', '.join(KINDS)}"))
    else:
        problems.append(locator.problem(loc, f"expected exactly one node kind key ({', '.join(KINDS)}), found {kinds or 'none'}"))
    return None


def _own_problems(cls: type[_Node], raw: dict[Any, Any], locator: Locator, loc: Loc) -> list[Problem]:
    """What is wrong with a mapping's own keys (not its children): its name, unknown keys and
    values that do not fit, in the order written, then the keys it lacks."""
    problems: list[Problem] = []
    label = raw[cls.kind]
    if not _accepts(cls, "label", label):
        problems.append(locator.problem(loc + (cls.kind,), f"expected a name (string), found {label!r}"))
    keys = _keys_of(cls)
    for key, value in raw.items():
        if key == cls.kind:
            continue
        if key not in keys:
            problems.append(locator.problem(loc + (key,), f"unknown key {key!r} for a {cls.kind}{_hint(key, keys)}; expected one of: {', '.join(keys) or '(none)'}"))
        elif not _accepts(cls, keys[key], value):
            problems.append(locator.problem(loc + (key,), f"expected {cls.model_fields[keys[key]].description}, found {value!r}"))
    for key, name in keys.items():
        if cls.model_fields[name].is_required() and key not in raw:
            problems.append(locator.problem(loc, f"a {cls.kind} needs {key!r}"))
    return problems


def _hint(key: Any, known: Sequence[str] | dict[str, Any]) -> str:
    close = difflib.get_close_matches(str(key), list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
