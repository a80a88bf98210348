"""The import graph of terraprobe's own modules, read from the source (every ``import`` statement,
at module level or inside a function; not those under ``if TYPE_CHECKING:``):

* the core never imports the simulator, a built-in plugin or the built-in behaviours (it reaches
  them through the plugin registry, DESIGN section 1);
* the terrain package never imports the mission schema or the loader (it takes its own config);
* no two modules import each other, directly or round a longer loop.
"""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: Top-level parts of the ``terraprobe`` namespace that are not the core.
NOT_CORE = ("sim", "plugins", "behaviours", "benchmarks", "missions")
#: What only the plugin manager may name (as strings, its list of built-in plugins).
BUILT_INS = ("terraprobe.sim", "terraprobe.plugins", "terraprobe.behaviours")


def modules() -> dict[str, Path]:
    """Module name -> source file, from pyproject's package list and folder mapping."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = cfg.get("package-dir", {})
    found: dict[str, Path] = {}
    for package in cfg["packages"]:
        parts = package.split(".")
        for n in range(len(parts), 0, -1):  # the longest mapped prefix decides the folder
            prefix = ".".join(parts[:n])
            if prefix in folders:
                folder = ROOT / folders[prefix] / Path(*parts[n:])
                break
        else:
            folder = ROOT / Path(*parts)
        for file in folder.glob("*.py"):
            found[package if file.stem == "__init__" else f"{package}.{file.stem}"] = file
    return found


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                skip |= {id(n) for n in ast.walk(child)}
    return skip


def imports_of(name: str, file: Path, known: set[str]) -> set[str]:
    """The terraprobe modules ``name`` imports at run time (``from x import y`` counts as
    ``x.y`` when that is a module, else ``x``; ``importlib.import_module("x")`` counts too)."""
    tree = ast.parse(file.read_text())
    skip = _type_checking_nodes(tree)
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                out.add(full if full in known else node.module)
        elif isinstance(node, ast.Import):
            out |= {alias.name for alias in node.names}
        elif (isinstance(node, ast.Call) and ast.unparse(node.func).endswith("import_module") and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            out.add(node.args[0].value)
    return {m for m in out if m.startswith("terraprobe") and m != name}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    found = modules()
    known = set(found)
    return {name: {m for m in imports_of(name, file, known) if m in known or _built_in(m)}
            for name, file in found.items()}


def _built_in(name: str) -> bool:
    return any(name == b or name.startswith(b + ".") for b in BUILT_INS)


def _is_core(name: str) -> bool:
    parts = name.split(".")
    return len(parts) == 1 or parts[1] not in NOT_CORE


def test_the_package_list_is_read(graph):
    assert {"terraprobe.runner", "terraprobe.terrain.mapper", "terraprobe.sim.rig",
            "terraprobe.plugins.segmenters.learned", "terraprobe.benchmarks.batch"} <= set(graph)


def test_the_core_reaches_the_simulator_and_the_built_ins_only_through_the_registry(graph):
    offending = {name: sorted(d for d in deps if _built_in(d))
                 for name, deps in graph.items() if _is_core(name) and name != "terraprobe.plugin_manager"}
    assert {k: v for k, v in offending.items() if v} == {}


def test_the_plugin_manager_names_the_built_ins_but_imports_none(graph):
    assert not [d for d in graph["terraprobe.plugin_manager"] if _built_in(d)]


def test_the_terrain_package_takes_its_own_config(graph):
    offending = {name: sorted(deps & {"terraprobe.schema", "terraprobe.loader"})
                 for name, deps in graph.items() if name.startswith("terraprobe.terrain")}
    assert {k: v for k, v in offending.items() if v} == {}


def test_no_import_cycle(graph):
    assert cycles(graph) == []


def test_the_cycle_finder_finds_cycles():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
