"""Safe YAML loading that remembers where every key came from.

``yaml.SafeLoader`` already refuses tags that build Python objects; on top of it this loader
bounds nesting depth, the number of aliases and the size a document would have with its aliases
expanded (the "billion laughs"), and records the 1-based line of every key and list item so errors
can say ``FILE:LINE: key.path``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml

MAX_DEPTH = 32  # nested mappings/sequences
MAX_ALIASES = 100  # alias uses in one document
MAX_EXPANDED_NODES = 100_000  # nodes the document would hold with aliases expanded
MAX_BYTES = 2_000_000  # a mission file is a few KB

Loc = tuple[str | int, ...]


class YamlProblem(Exception):
    """The text is not a YAML document terraprobe accepts; ``line`` is 1-based (0 = unknown)."""

    def __init__(self, line: int, message: str, loc: "Loc" = ()):
        self.line = line
        self.message = message
        self.loc = tuple(loc)  # key path of the offending node, () when unknown
        super().__init__(f"line {line}: {message}")


@dataclass
class Document:
    """The parsed data plus key path -> line."""

    data: Any
    lines: dict[Loc, int]


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader that counts depth and aliases while composing."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0

    def compose_node(self, parent, index):  # type: ignore[override]
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                event = self.peek_event()
                raise YamlProblem(event.start_mark.line + 1, f"more than {MAX_ALIASES} aliases; refused")
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > MAX_DEPTH:
            event = self.peek_event()
            raise YamlProblem(event.start_mark.line + 1, f"nesting deeper than {MAX_DEPTH} levels; refused")
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _expanded_size(node: yaml.Node, memo: dict[int, int], active: set[int] | None = None) -> int:
    key = id(node)
    if key in memo:
        return memo[key]
    active = set() if active is None else active
    if key in active:  # an alias inside the node it names: the data would be infinite
        raise YamlProblem(node.start_mark.line + 1, "recursive alias (an alias inside its own anchor); refused")
    active.add(key)
    size = 1
    if isinstance(node, yaml.SequenceNode):
        size += sum(_expanded_size(child, memo, active) for child in node.value)
    elif isinstance(node, yaml.MappingNode):
        size += sum(_expanded_size(k, memo, active) + _expanded_size(v, memo, active) for k, v in node.value)
    active.discard(key)
    memo[key] = size
    return size


_MERGE_TAG = "tag:yaml.org,2002:merge"


def _check_nodes(node: yaml.Node, loc: Loc, constructors: dict, seen: set[int], depth: int = 0) -> None:
    """Refuse tags the safe constructor does not know and duplicate keys, naming the key path.

    Runs on the composed node graph, before construction (which would merge ``<<`` keys in place).
    """
    if id(node) in seen or depth > MAX_DEPTH:
        return
    seen.add(id(node))
    if (node.tag not in constructors or node.tag is None) and node.tag != _MERGE_TAG:
        raise YamlProblem(
            node.start_mark.line + 1, f"tag {node.tag!r} refused; mission files allow plain YAML only", loc
        )
    if isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _check_nodes(item, loc + (index,), constructors, seen, depth + 1)
    elif isinstance(node, yaml.MappingNode):
        first: dict[tuple[str, str], int] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise YamlProblem(key_node.start_mark.line + 1, f"expected a plain key, found a {key_node.id} used as a key", loc)
            child = loc + (key_node.value,)
            _check_nodes(key_node, child, constructors, seen, depth + 1)
            if key_node.tag != _MERGE_TAG:
                ident = (key_node.tag, key_node.value)
                line = key_node.start_mark.line + 1
                if ident in first:
                    raise YamlProblem(line, f"duplicate key {key_node.value!r} (first at line {first[ident]})", child)
                first[ident] = line
            _check_nodes(value_node, child, constructors, seen, depth + 1)


def _record_lines(node: yaml.Node, loc: Loc, lines: dict[Loc, int], depth: int = 0) -> None:
    if depth > MAX_DEPTH:
        return
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                child = loc + (key_node.value,)
                lines.setdefault(child, key_node.start_mark.line + 1)
                _record_lines(value_node, child, lines, depth + 1)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            child = loc + (index,)
            lines.setdefault(child, item.start_mark.line + 1)
            _record_lines(item, child, lines, depth + 1)


def load_yaml(text: str) -> Document:
    """Parse one YAML document safely; raise :class:`YamlProblem` with a line on any refusal."""
    if len(text) > MAX_BYTES:
        raise YamlProblem(0, f"file larger than {MAX_BYTES} bytes; refused")
    loader = _BoundedLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise YamlProblem(1, "expected a mission mapping, found an empty document")
        if _expanded_size(node, {}) > MAX_EXPANDED_NODES:
            raise YamlProblem(
                node.start_mark.line + 1,
                f"aliases would expand to more than {MAX_EXPANDED_NODES} nodes; refused",
            )
        _check_nodes(node, (), loader.yaml_constructors, set())
        data = loader.construct_document(node)
    except YamlProblem:
        raise
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else 0
        if "constructor for the tag" in str(exc.problem):
            raise YamlProblem(line, f"tag refused ({exc.problem}); mission files allow plain YAML only") from None
        raise YamlProblem(line, f"not valid mission YAML: {exc.problem}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else 0
        raise YamlProblem(line, f"not valid YAML: {exc.problem or exc}") from None
    except yaml.YAMLError as exc:
        raise YamlProblem(0, f"not valid YAML: {exc}") from None
    except RecursionError:
        raise YamlProblem(0, "document too deeply nested; refused") from None
    finally:
        loader.dispose()
    lines: dict[Loc, int] = {(): node.start_mark.line + 1}
    _record_lines(node, (), lines)
    return Document(data, lines)
