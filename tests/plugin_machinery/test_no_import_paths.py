"""A mission file never names a Python import path: code is reached only through registered
plugin names, so ``use: os.system`` or ``behaviour: some.module:func`` is just an unknown name,
and validating such a mission imports nothing and calls nothing."""

import os
import sys

import pytest

from terraprobe import cli
from terraprobe.errors import MissionError
from terraprobe.loader import load_mission_text
from terraprobe.plugin_manager import Component, Registry, load_registry

SENTINEL = "tp_import_sentinel"

BASE = """\
terraprobe: 1
name: import-paths
world: {bounds: [0, 0, 10, 10]}
goal: {position: [9, 9]}
plugins:
  segmenter: {use: SEGMENTER}
tree: TREE
"""


def _registry() -> Registry:
    """Fakes, but for the rig: the real pybullet factory class (no pybullet import), whose
    mission keys (``world``) BASE writes."""
    from terraprobe.sim.plugin import PybulletRigFactory

    registry = Registry()
    for kind, name in [("segmenter", "hsv"), ("path_planner", "dijkstra"), ("probe_planner", "nearest"),
                       ("force_sensor", "sim"), ("rig", "pybullet"), ("behaviour", "look"), ("tree", "default")]:
        factory = (lambda p, c: {"sequence": "d", "children": ["look"]}) if kind == "tree" else (lambda *a: object())
        if kind == "rig":
            factory = PybulletRigFactory
        registry.components[kind][name] = Component(kind, name, factory, "fake", "fake-dist")
    return registry


@pytest.fixture
def sentinel(tmp_path, monkeypatch):
    """A module that must never be imported (and os.system, which must never be called)."""
    (tmp_path / f"{SENTINEL}.py").write_text("raise AssertionError('a mission imported a module')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(os, "system", lambda *a: pytest.fail("os.system was called"))
    sys.modules.pop(SENTINEL, None)
    yield
    assert SENTINEL not in sys.modules


@pytest.mark.parametrize(
    "segmenter, tree, path",
    [
        ("os.system", "default", "plugins.segmenter.use"),
        (f"{SENTINEL}:Segmenter", "default", "plugins.segmenter.use"),
        (SENTINEL, "default", "plugins.segmenter.use"),
        ("terraprobe.plugins.segmenters.hsv:HsvSegmenter", "default", "plugins.segmenter.use"),
        ("hsv", "os.system", "tree"),
        ("hsv", f"{SENTINEL}.tree", "tree"),
        ("hsv", "{behaviour: 'os:system'}", "tree.behaviour"),
        ("hsv", f"{{subtree: {SENTINEL}}}", "tree.subtree"),
        ("hsv", "{sequence: s, children: [os.system]}", "tree.children[0]"),
    ],
)
def test_import_paths_are_unknown_names(sentinel, segmenter, tree, path):
    text = BASE.replace("SEGMENTER", segmenter).replace("TREE", tree)
    with pytest.raises(MissionError) as info:
        load_mission_text(text, "m.yaml", registry=_registry())
    [problem] = info.value.problems
    assert problem.path == path
    assert "expected" in problem.message and "found" in problem.message


def test_import_path_with_the_real_registry_and_cli(sentinel, tmp_path, capsys):
    registry = load_registry()
    assert "os.system" not in registry.names("segmenter")
    path = tmp_path / "m.yaml"
    path.write_text(BASE.replace("SEGMENTER", "os.system").replace("TREE", f"{SENTINEL}.tree"))
    assert cli.main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert f"{path}:6: plugins.segmenter.use: expected one of:" in out
    assert "found 'os.system'" in out
    assert f"{path}:7: tree:" in out


def test_python_tags_cannot_reach_code(sentinel):
    for tag in ("!!python/name:os.system", f"!!python/module:{SENTINEL}", "!!python/object/apply:os.system [ls]"):
        text = BASE.replace("SEGMENTER", "hsv").replace("TREE", f"{tag} ''" if "apply" not in tag else tag)
        with pytest.raises(MissionError) as info:
            load_mission_text(text, "m.yaml", registry=_registry())
        assert "refused" in str(info.value)
