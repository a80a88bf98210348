"""Loading and validating mission files: every problem as ``FILE:LINE: key.path: message``.

Validation runs in layers and collects every problem it can before giving up: safe YAML
(:mod:`terraprobe.yaml_safe`), ``--set`` overrides, the schema (:mod:`terraprobe.schema`), checks
across keys (unique patch names, everything inside the bounds), then the registry: plugin names,
each plugin's own ``with:`` parameters, and the tree.
"""

from __future__ import annotations

import copy
import difflib
import importlib.resources
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pydantic

from terraprobe.components import validate_params
from terraprobe.diagnostics import Locator, Problem, describe, dotted, model_at, pydantic_problems
from terraprobe.errors import MissionError
from terraprobe.schema import Mission, Plugins
from terraprobe.trees import validate_tree
from terraprobe.yaml_safe import YamlProblem, load_yaml

if TYPE_CHECKING:
    from terraprobe.plugin_manager import Registry

__all__ = ["Locator", "LoadedMission", "Problem", "bundled_missions", "dotted", "find_mission", "load_mission",
           "load_mission_text", "mission_dir", "model_at"]

#: The plugin kinds a mission names under ``plugins:`` (the schema's fields, in their order).
PLUGIN_KINDS: tuple[str, ...] = tuple(Plugins.model_fields)


@dataclass
class LoadedMission:
    """A validated mission plus where it came from."""

    mission: Mission
    source: str
    data: dict[str, Any]
    locator: Locator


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


# --------------------------------------------------------------------------- schema errors
# --------------------------------------------------------------------------- cross-key checks
def cross_checks(mission: Mission, locator: Locator) -> list[Problem]:
    """Checks that span keys: unique patch names, areas inside the bounds, known classes."""
    problems: list[Problem] = []
    world = mission.world
    seen: dict[str, int] = {}
    for i, patch in enumerate(world.patches):
        if patch.name in seen:
            problems.append(locator.problem(("world", "patches", i, "name"), f"duplicate patch name {patch.name!r} (first at world.patches[{seen[patch.name]}])"))
        seen.setdefault(patch.name, i)
        if world.outside(patch.area):
            problems.append(locator.problem(("world", "patches", i, "area"), f"expected an area inside the bounds {world.bounds}, found one spanning {list(patch.area.bounds())}"))
    for i, relief in enumerate(world.relief):
        if world.outside(relief.area):
            problems.append(locator.problem(("world", "relief", i, "area"), f"expected an area inside the bounds {world.bounds}, found one spanning {list(relief.area.bounds())}"))
    x0, y0, x1, y1 = world.bounds
    sx, sy = mission.robot.start[:2]
    if not (x0 <= sx <= x1 and y0 <= sy <= y1):
        problems.append(locator.problem(("robot", "start"), f"expected a start inside the bounds {world.bounds}, found {mission.robot.start[:2]}"))
    gx, gy = mission.goal.position
    if not (x0 <= gx <= x1 and y0 <= gy <= y1):
        problems.append(locator.problem(("goal", "position"), f"expected a goal inside the bounds {world.bounds}, found {mission.goal.position}"))
    from terraprobe.types import SEMANTIC_CLASSES

    classes = [c for c in SEMANTIC_CLASSES if c != "none"]
    for name in mission.terrain.semantic_traversability:
        if name not in classes:
            close = difflib.get_close_matches(name, classes, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            problems.append(locator.problem(("terrain", "semantic_traversability", name), f"unknown class {name!r}{hint}; expected one of: {', '.join(classes)}"))
    for key in ("probed", "entered", "avoided", "collapsibility"):
        for i, name in enumerate(getattr(mission.expect, key)):
            if name not in seen:
                loc = ("expect", key, name) if key == "collapsibility" else ("expect", key, i)
                problems.append(locator.problem(loc, f"expected a patch name ({', '.join(seen) or 'no patches'}), found {name!r}"))
    for i, name in enumerate(mission.probing.questionable):
        if name not in mission.terrain.semantic_traversability:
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

    return validate_tree(mission.tree, registry, locator, ("tree",))


# --------------------------------------------------------------------------- entry points
def load_mission(
    name_or_path: str | Path,
    overrides: Sequence[str] = (),
    registry: "Registry | None" = None,
) -> LoadedMission:
    """Load, override and validate a mission; raise :class:`MissionError` with every problem.

    With ``registry`` given, plugin names, plugin parameters and the tree are checked as well.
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
    """:func:`load_mission` for text already in memory; ``source`` names it in errors."""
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
    try:
        mission = Mission.model_validate(data)
    except pydantic.ValidationError as exc:
        raise MissionError(pydantic_problems(exc, locator, (), Mission)) from None
    except RecursionError:
        raise MissionError([locator.problem((), "document too deeply nested; refused")]) from None
    problems = cross_checks(mission, locator)
    if registry is not None:
        problems += plugin_problems(mission, registry, locator)
        problems += tree_problems(mission, registry, locator)
    if problems:
        raise MissionError(problems)
    return LoadedMission(mission, source, data, locator)
