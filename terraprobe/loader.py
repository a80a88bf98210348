"""Loading and validating mission files: every problem as ``FILE:LINE: key.path: message``.

Validation runs in layers and collects every problem it can before giving up: safe YAML
(:mod:`terraprobe.yaml_safe`), ``--set`` overrides, the schema (the core's keys,
:mod:`terraprobe.schema`, and the keys the rig owns, validated by the rig's own
:class:`~terraprobe.schema.RigSections` model, found through the registry), checks across keys
(the rig's: unique patch names, everything inside the bounds; the core's: semantic classes the
segmenter labels, ``expect:`` naming the rig's patches), then the registry: plugin names, each
plugin's own ``with:`` parameters, and the tree.
"""

from __future__ import annotations

import copy
import difflib
import importlib.resources
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pydantic

from terraprobe.components import rig_sections, segmenter_classes, validate_params
from terraprobe.diagnostics import Locator, Problem, describe, dotted, model_at, pydantic_problems
from terraprobe.errors import MissionError
from terraprobe.schema import Mission, Plugins, RigSections
from terraprobe.trees import check_tree, validate_tree
from terraprobe.yaml_safe import YamlProblem, load_yaml

if TYPE_CHECKING:
    from terraprobe.plugin_manager import Registry
    from terraprobe.tree_model import TreeNode

__all__ = ["Locator", "LoadedMission", "Problem", "bundled_missions", "dotted", "find_mission", "load_mission",
           "load_mission_text", "mission_dir", "model_at"]

#: The plugin kinds a mission names under ``plugins:`` (the schema's fields, in their order).
PLUGIN_KINDS: tuple[str, ...] = tuple(Plugins.model_fields)


@dataclass
class LoadedMission:
    """A validated mission plus where it came from; ``tree`` is its tree parsed into the typed
    model (:mod:`terraprobe.tree_model`) when it was checked against a registry, else None."""

    mission: Mission
    source: str
    data: dict[str, Any]
    locator: Locator
    tree: "TreeNode | None" = None


# --------------------------------------------------------------------------- finding missions
def bundled_missions() -> dict[str, Path]:
    """Bundled mission name -> file (the ``terraprobe.missions`` package data)."""
    root = importlib.resources.files("terraprobe.missions")
    found: dict[str, Path] = {}
    for entry in root.iterdir():
        if entry.name.endswith(".yaml"):
            found[entry.name[: -len(".yaml")]] = Path(str(entry))
    return dict(sorted(found.items()))


def find_mission(name_or_path: str | Path) -> Path:
    """A path as given when it exists, else the bundled mission of that name."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    bundled = bundled_missions()
    if str(name_or_path) in bundled:
        return bundled[str(name_or_path)]
    close = difflib.get_close_matches(str(name_or_path), list(bundled), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise MissionError(
        [Problem(str(name_or_path), 0, "", f"no such file or bundled mission{hint}; bundled: {', '.join(bundled)}")]
    )


# --------------------------------------------------------------------------- overrides
def apply_overrides(data: dict[str, Any], overrides: Iterable[str], locator: Locator) -> list[Problem]:
    """Apply ``KEY=VALUE`` overrides in place (VALUE is YAML: ``0.1``, ``[1, 2]``, ``soft``).

    ``plugins.KIND.use=OTHER`` also drops the mission file's ``plugins.KIND.with`` keys (they
    were the old plugin's parameters); ``plugins.KIND.with.KEY=...`` overrides are kept."""
    problems: list[Problem] = []
    swapped: set[str] = set()  # plugin kinds whose `use` an override changed
    given_with: dict[str, set[str]] = {}  # plugin kind -> the `with` keys overrides set
    plugins = data.get("plugins") if isinstance(data.get("plugins"), dict) else {}
    file_with = {kind: set(ref["with"]) for kind, ref in plugins.items()
                 if isinstance(ref, dict) and isinstance(ref.get("with"), dict)}
    for raw in overrides:
        label = f"--set {raw}"
        key, sep, value_text = raw.partition("=")
        if not sep or not key.strip():
            problems.append(Problem(label, 1, "", "expected KEY=VALUE, e.g. terrain.resolution=0.1"))
            continue
        try:
            value = load_yaml(value_text).data if value_text.strip() else ""
        except YamlProblem as exc:
            problems.append(Problem(label, 1, key, f"value: {exc.message}"))
            continue
        parts: list[str | int] = []
        target: Any = data
        ok = True
        pieces = key.strip().split(".")
        for i, piece in enumerate(pieces):
            last = i == len(pieces) - 1
            if isinstance(target, list):
                if not piece.lstrip("-").isdigit() or not -len(target) <= int(piece) < len(target):
                    problems.append(Problem(label, 1, dotted(parts), f"expected a list index below {len(target)}, found {piece!r}"))
                    ok = False
                    break
                index = int(piece) % len(target)
                parts.append(index)
                if last:
                    target[index] = value
                else:
                    target = target[index]
            elif isinstance(target, dict):
                if not piece:
                    problems.append(Problem(label, 1, dotted(parts), "empty key in the path"))
                    ok = False
                    break
                parts.append(piece)
                if last:
                    if len(parts) == 3 and parts[0] == "plugins" and piece == "use" and target.get("use") != value:
                        swapped.add(str(parts[1]))
                    target[piece] = value
                else:
                    if piece not in target and len(parts) == 2 and parts[0] == "plugins" and piece in Plugins.model_fields:
                        # plugins.KIND.with.KEY on a kind the file leaves to its default: that plugin's
                        target[piece] = {"use": Plugins.model_fields[piece].default_factory().use}
                    target = target.setdefault(piece, {})
            else:
                problems.append(Problem(label, 1, dotted(parts), f"expected a mapping to set {piece!r} in, found {describe(target)}"))
                ok = False
                break
        if ok:
            locator.overrides[tuple(parts)] = label
            if len(parts) >= 4 and parts[0] == "plugins" and parts[2] == "with":
                given_with.setdefault(str(parts[1]), set()).add(str(parts[3]))
    for kind in swapped:
        ref = data.get("plugins", {}).get(kind)
        if isinstance(ref, dict) and isinstance(ref.get("with"), dict):
            for key in file_with.get(kind, set()) - given_with.get(kind, set()):
                ref["with"].pop(key, None)
    return problems


# --------------------------------------------------------------------------- the rig's keys
def _rig_ref(data: dict[str, Any]) -> tuple[str | None, dict[str, Any]]:
    """The rig the raw mission names (``plugins.rig``; absent: the default) and its raw ``with:``;
    (None, {}) when the reference is malformed (the schema says so)."""
    plugins = data.get("plugins", {})
    if not isinstance(plugins, dict):
        return None, {}
    if "rig" not in plugins:
        return Plugins.model_fields["rig"].default_factory().use, {}
    ref = plugins["rig"]
    if not isinstance(ref, dict) or not isinstance(ref.get("use"), str):
        return None, {}
    params = ref.get("with", {})
    return ref["use"], params if isinstance(params, dict) else {}


def rig_model(data: dict[str, Any], registry: "Registry", locator: Locator) -> tuple[str | None, type[RigSections] | None, list[Problem]]:
    """The rig ``data`` names, its :class:`RigSections` model (None: it owns no keys, or it is
    not registered) and the problem of a rig whose declaration fails."""
    use, params = _rig_ref(data)
    component = registry.components["rig"].get(use) if use is not None else None
    if component is None:
        return use, None, []
    try:
        return use, rig_sections(component, params, registry), []
    except Exception as exc:  # the plugin's fault: name it, no traceback
        return use, None, [locator.problem(("plugins", "rig", "use"), f"plugin {component.plugin!r} ({component.distribution}): rig {use!r} failed to declare its mission keys: {type(exc).__name__}: {exc}")]


def _validate(data: dict[str, Any], registry: "Registry", locator: Locator) -> Mission:
    """The core's keys and the rig's, each by its own model, every problem of both collected."""
    use, model, problems = rig_model(data, registry, locator)
    owned = model.owned_keys() if model is not None else ()
    mission = None
    try:
        mission = Mission.model_validate({k: v for k, v in data.items() if k not in owned})
    except pydantic.ValidationError as exc:
        found = pydantic_problems(exc, locator, (), Mission, root_keys=owned)
        if use is not None and model is None and use not in registry.components["rig"]:
            # a key a registered rig would own is unknown only because that rig is not there
            found = [replace(p, message=f"{p.message} (rig {use!r}, which may own it, is not registered)")
                     if p.path in data and p.path not in Mission.model_fields and p.message.startswith("unknown key") else p
                     for p in found]
        problems += found
    sections = None
    if model is not None:
        try:
            sections = model.model_validate(data)
        except pydantic.ValidationError as exc:
            said = {p.path for p in problems}  # a key both read (robot) is reported once
            for p in pydantic_problems(exc, locator, (), model):
                if p.path not in said:
                    missing = p.message == "required key is missing"
                    problems.append(replace(p, message=f"{p.message}: rig {use!r} needs it") if missing else p)
        except RecursionError:
            raise
        except Exception as exc:  # a broken model is the plugin's fault: name it, no traceback
            component = registry.components["rig"][use]
            problems.append(locator.problem(("plugins", "rig", "use"), f"plugin {component.plugin!r} ({component.distribution}): rig {use!r} failed to validate its mission keys: {type(exc).__name__}: {exc}"))
    if problems:  # in file order (the core's and the rig's keys interleave), then the --set ones
        raise MissionError(sorted(problems, key=lambda p: (p.source != locator.source, p.line)))
    return mission.attach_rig_sections(sections)


# --------------------------------------------------------------------------- cross-key checks
def _unknown_class(name: str, classes: Sequence[str], labeller: str) -> str:
    close = difflib.get_close_matches(name, classes, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown class {name!r}{hint}; {labeller}: {', '.join(classes) or '(none)'}"


def mission_classes(mission: Mission, registry: "Registry") -> tuple[list[str], str]:
    """The semantic classes the mission's segmenter labels (less ``none``) and who says so: its
    declared ``classes``, else the built-in classes (:data:`terraprobe.types.SEMANTIC_CLASSES`)."""
    from terraprobe.types import SEMANTIC_CLASSES

    use = mission.plugins.segmenter.use
    component = registry.components["segmenter"].get(use)
    declared = segmenter_classes(component) if component is not None else None
    if declared is not None:
        return [c for c in declared if c != "none"], f"segmenter {use!r} labels"
    return [c for c in SEMANTIC_CLASSES if c != "none"], f"expected one of the built-in classes (segmenter {use!r} declares none)"


def cross_checks(mission: Mission, locator: Locator, registry: "Registry") -> list[Problem]:
    """Checks that span keys: the rig's own (:meth:`RigSections.problems`), the semantic classes
    the mission names (set in the file or by ``--set``) against the segmenter's, every
    questionable class scored, and ``expect:`` naming patches the rig declares."""
    problems: list[Problem] = []
    if mission.rig_sections is not None:
        problems += mission.rig_sections.problems(mission, locator)
    classes, labeller = mission_classes(mission, registry)
    if "semantic_traversability" in mission.terrain.model_fields_set:
        for name in mission.terrain.semantic_traversability:
            if name not in classes:
                problems.append(locator.problem(("terrain", "semantic_traversability", name), _unknown_class(name, classes, labeller)))
    given = "questionable" in mission.probing.model_fields_set
    patches = mission.patch_names()
    for key in ("probed", "entered", "avoided", "collapsibility"):
        for i, name in enumerate(getattr(mission.expect, key)):
            if name not in patches:
                loc = ("expect", key, name) if key == "collapsibility" else ("expect", key, i)
                problems.append(locator.problem(loc, f"expected a patch name ({', '.join(patches) or 'no patches'}), found {name!r}"))
    for i, name in enumerate(mission.probing.questionable):
        if given and name not in classes:
            problems.append(locator.problem(("probing", "questionable", i), _unknown_class(name, classes, labeller)))
        elif name not in mission.terrain.semantic_traversability:
            problems.append(locator.problem(("probing", "questionable", i), f"class {name!r} has no terrain.semantic_traversability score"))
    return problems


# --------------------------------------------------------------------------- registry checks
def mission_dir(source: str) -> str | None:
    """The folder of a mission file (where relative file parameters resolve), if it is a file."""
    path = Path(source)
    return str(path.resolve().parent) if path.is_file() else None


def plugin_problems(mission: Mission, registry: "Registry", locator: Locator) -> list[Problem]:
    """Each ``plugins.<kind>.use`` names a registered plugin; its ``with:`` passes its Params."""
    from terraprobe.plugin_manager import unknown_name_message

    problems: list[Problem] = []
    for kind in PLUGIN_KINDS:
        ref = mission.plugin(kind)
        if ref.use not in registry.components[kind]:
            problems.append(locator.problem(("plugins", kind, "use"), unknown_name_message(ref.use, registry.names(kind))))
            continue
        component = registry.components[kind][ref.use]
        problems.extend(validate_params(component, ref.with_, locator, ("plugins", kind, "with"), mission_dir(locator.source))[1])
    return problems


def tree_problems(mission: Mission, registry: "Registry", locator: Locator) -> list[Problem]:
    """Every problem of the mission's ``tree:`` (syntax and registered names)."""
    return validate_tree(mission.tree, registry, locator, ("tree",))


# --------------------------------------------------------------------------- entry points
def load_mission(
    name_or_path: str | Path,
    overrides: Sequence[str] = (),
    registry: "Registry | None" = None,
) -> LoadedMission:
    """Load, override and validate a mission; raise :class:`MissionError` with every problem.

    With ``registry`` given, plugin names, plugin parameters and the tree are checked as well
    (see :func:`load_mission_text` for what is checked without).
    """
    path = find_mission(name_or_path)
    source = str(name_or_path) if Path(name_or_path).is_file() else str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise MissionError([Problem(source, 0, "", f"cannot read the file: {exc}")]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise MissionError([Problem(source, line, "", f"expected UTF-8 text, found byte {raw[exc.start:exc.start + 1]!r} at offset {exc.start}")]) from None
    return load_mission_text(text, source, overrides, registry)


def load_mission_text(
    text: str,
    source: str = "<string>",
    overrides: Sequence[str] = (),
    registry: "Registry | None" = None,
) -> LoadedMission:
    """:func:`load_mission` for text already in memory; ``source`` names it in errors.

    Without ``registry``, the rig's own keys and the segmenter's classes are still checked: the
    rig and the segmenter are looked up among the installed plugins
    (:func:`terraprobe.plugin_manager.load_registry`)."""
    try:
        doc = load_yaml(text)
    except YamlProblem as exc:
        raise MissionError([Problem(source, exc.line, dotted(exc.loc), exc.message)]) from None
    locator = Locator(source, doc.lines)
    if not isinstance(doc.data, dict):
        raise MissionError([locator.problem((), f"expected a mapping of mission keys, found {type(doc.data).__name__}: {describe(doc.data)}")])
    bad_keys = [k for k in doc.data if not isinstance(k, str)]
    if bad_keys:
        raise MissionError([locator.problem((), f"expected string keys, found {describe(bad_keys[0])}")])
    try:
        data = copy.deepcopy(doc.data)
    except RecursionError:
        raise MissionError([locator.problem((), "document too deeply nested; refused")]) from None
    problems = apply_overrides(data, overrides, locator)
    if problems:
        raise MissionError(problems)
    if data.get("terraprobe") != 1:
        found = describe(data["terraprobe"]) if "terraprobe" in data else "no terraprobe key"
        raise MissionError([locator.problem(("terraprobe",), f"expected schema version 1 (terraprobe: 1), found {found}")])
    from terraprobe.plugin_manager import load_registry

    lookup = registry if registry is not None else load_registry()
    try:
        mission = _validate(data, lookup, locator)
    except RecursionError:
        raise MissionError([locator.problem((), "document too deeply nested; refused")]) from None
    problems = cross_checks(mission, locator, lookup)
    tree = None
    if registry is not None:
        problems += plugin_problems(mission, registry, locator)
        tree, tree_problems_found = check_tree(mission.tree, registry, locator, ("tree",))
        problems += tree_problems_found
    if problems:
        raise MissionError(problems)
    return LoadedMission(mission, source, data, locator, tree)
