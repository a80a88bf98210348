"""Shared fixtures for the mission-file tests: a valid base mission and a registry of fakes.

The registry is built here, not loaded from the installed plugins, so these tests depend only on
the loader, the schema, the simulated rig's mission keys and the tree syntax; every name the base
mission uses is registered. Its rig ``pybullet`` is the real factory class (which imports no
pybullet): it owns the mission's ``world``, ``materials`` and ``robot.model``.
"""



from typing import Annotated

import pytest
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.plugin_manager import Component, Registry
from terraprobe.sim.plugin import PybulletRigFactory
from terraprobe.types import SEMANTIC_CLASSES

#: A valid mission that uses every section; the malformed cases are small edits of it, and
#: their expected line numbers refer to the lines below (line 1 is ``terraprobe: 1``).
BASE_MISSION = """\
terraprobe: 1
name: base-mission
description: A valid mission the malformed cases derive from.
seed: 7
world:
  bounds: [-1.0, -4.0, 15.0, 4.0]
  ground: hard
  patches:
    - name: bush
      area: {box: [4.0, -1.5, 6.0, 1.5]}
      cover: plants
      ground: collapsible
    - name: pond
      area: {circle: [9.0, 2.0, 1.0]}
      cover: water
      ground: pit
      depth: 0.6
    - name: mud
      area: {polygon: [[11, -3], [13, -3], [12, -1]]}
      ground: soft
  relief:
    - {area: {box: [7, -4, 8, -3]}, kind: ramp, rise: 0.25, axis: x}
    - {area: {circle: [2, 3, 0.5]}, kind: rocks, height: 0.12}
    - {area: {box: [13, 2, 13.4, 3.5]}, kind: block, height: 0.6}
materials:
  soft: {stiffness: 2000.0, damping: 400.0, capacity: 400.0}
robot:
  model: aliengo
  start: [0.0, 0.0, 0.0]
  speed: 0.4
goal: {position: [14.0, 0.0], tolerance: 0.3}
plugins:
  segmenter: {use: hsv}
  path_planner: {use: dijkstra}
  probe_planner: {use: nearest}
  force_sensor: {use: sim, with: {noise_std: 1.5}}
terrain:
  resolution: 0.05
  local_size: 4.0
  semantic_traversability: {plants: 0.8, water: 0.3}
  geometry: {w_roughness: 0.5, w_slope: 0.5, critical_roughness: 0.1, critical_slope: 0.5}
  lethal_below: 0.2
probing:
  f_hard: 100.0
  questionable: [plants, water]
  reach: [0.4, 0.8]
tree:
  sequence: mission
  children:
    - look
    - {behaviour: probe, name: probe-bush, with: {force: 100.0}}
    - {retry: walk, attempts: 3, child: walk_to_goal}
    - {subtree: default}
limits: {sim_time: 300, rate: 5.0}
expect:
  outcome: reached
  probed: [bush, pond]
  avoided: [bush]
  collapsibility: {bush: [0.8, 1.0]}
"""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class FakeSensor:
    """A force sensor whose ``with:`` takes ``noise_std`` >= 0 (N) and nothing else."""

    class Params(_Strict):
        noise_std: Annotated[float, Field(ge=0, le=50)] = 0.0

    def __init__(self, params, context):
        self.params = params


class FakeSegmenter:
    """A segmenter with one parameter (``threshold`` in [0, 1]) that labels the built-in classes."""

    classes = SEMANTIC_CLASSES

    class Params(_Strict):
        threshold: Annotated[float, Field(ge=0, le=1)] = 0.5

    def __init__(self, params, context):
        self.params = params


class FakeProbe:
    """A behaviour whose ``with:`` takes ``force`` > 0 (N)."""

    class Params(_Strict):
        force: Annotated[float, Field(gt=0, le=1000)] = 100.0

    def __init__(self, name, params, context):
        self.name = name


def _plain(*args):
    """A factory without ``Params``: takes no parameters."""
    return object()


def _default_tree(params, context):
    return {"sequence": "default", "children": ["look", "walk_to_goal"]}


def _broken_tree(params, context):
    return {"sequence": "broken", "children": ["no_such_behaviour"]}


def make_registry() -> Registry:
    """A registry holding every name the base mission uses, each from plugin 'fake'."""
    registry = Registry()
    entries = {
        "segmenter": {"hsv": FakeSegmenter, "oracle": FakeSegmenter},
        "path_planner": {"dijkstra": _plain},
        "probe_planner": {"nearest": _plain},
        "force_sensor": {"sim": FakeSensor},
        "rig": {"pybullet": PybulletRigFactory},
        "behaviour": {"look": _plain, "probe": FakeProbe, "walk_to_goal": _plain},
        "tree": {"default": _default_tree, "broken": _broken_tree},
    }
    for kind, named in entries.items():
        for name, factory in named.items():
            registry.components[kind][name] = Component(kind, name, factory, "fake", "fake-dist")
    return registry


@pytest.fixture(scope="session")
def base_text() -> str:
    return BASE_MISSION


@pytest.fixture(scope="session")
def registry() -> Registry:
    return make_registry()


@pytest.fixture
def fake_cli_registry(monkeypatch, registry):
    """Make ``terraprobe`` commands run in this process use the fake registry."""
    import terraprobe.plugin_manager as pm

    monkeypatch.setattr(pm, "load_registry", lambda autoload=None: registry)
    return registry
