"""The core mission and the keys a rig owns: a mission for a real robot has no ``world``,
``materials`` or ``robot.model``; the simulated rig's are validated by that rig (found through
the registry) with the same ``FILE:LINE`` errors; semantic class names are the segmenter's."""

from __future__ import annotations

import pytest
from pydantic import Field

from terraprobe import cli
from terraprobe.errors import MissionError
from terraprobe.loader import load_mission_text
from terraprobe.mapping import mapper_for
from terraprobe.plugin_manager import Component, Registry
from terraprobe.schema import RigSections
from terraprobe.sim.mission_schema import SimSections, sim_world

from .conftest import make_registry

#: A mission for a real robot: only the core's keys.
REAL_MISSION = """\
terraprobe: 1
name: real-robot
robot: {start: [0.0, 0.0, 0.0], speed: 0.3}
goal: {position: [12.0, 3.0], tolerance: 0.5}
plugins:
  segmenter: {use: hsv}
  force_sensor: {use: sim}
  rig: {use: real-test}
terrain:
  semantic_traversability: {plants: 0.8, water: 0.3}
probing:
  questionable: [plants, water]
limits: {sim_time: 600}
"""


class RealRig:
    """A rig for a real robot: it owns no mission keys (no ``mission_sections``)."""

    def __init__(self, params, context):
        self.params = params


class GrassSegmenter:
    """A segmenter labelling classes of its own."""

    classes = ("none", "grass", "mud")

    def __init__(self, params, context):
        self.params = params


class FenceSections(RigSections):
    """A rig that owns one top-level key, ``fence`` (a list of posts), and declares patch names."""

    fence: list[list[float]] = Field(default_factory=list)

    def patch_names(self) -> list[str]:
        return ["yard"]


class FenceRig(RealRig):
    mission_sections = FenceSections


class BrokenDeclarationRig(RealRig):
    @classmethod
    def mission_sections(cls, params, registry):
        raise RuntimeError("no schema today")


@pytest.fixture
def rigs() -> Registry:
    """The fake registry of the mission tests plus the rigs and segmenter above."""
    registry = make_registry()
    for kind, name, factory in [("rig", "real-test", RealRig), ("rig", "fence", FenceRig),
                                ("rig", "broken-declaration", BrokenDeclarationRig),
                                ("segmenter", "grass", GrassSegmenter)]:
        registry.components[kind][name] = Component(kind, name, factory, "test", "test-dist")
    from terraprobe.plugins.rigs.faulty import FaultyRig

    registry.components["rig"]["faulty"] = Component("rig", "faulty", FaultyRig, "terraprobe.plugins.rigs", "terraprobe")
    return registry


def _problems(text: str, registry: Registry) -> list:
    with pytest.raises(MissionError) as info:
        load_mission_text(text, "m.yaml", registry=registry)
    return info.value.problems


def test_a_mission_for_a_real_robot_has_no_world(rigs):
    mission = load_mission_text(REAL_MISSION, "real.yaml", registry=rigs).mission
    assert mission.rig_sections is None and mission.map_bounds() is None and mission.patch_names() == []
    assert mission.robot.model is None
    # no bounds: the map grows with what is seen, its first window round the start
    mapper = mapper_for(mission)
    assert mapper.growth is not None and mapper.growth.limits is None
    x0, y0 = mapper.geometry.origin
    nx, ny = mapper.geometry.shape
    res = mapper.geometry.resolution
    assert x0 < 0.0 < x0 + nx * res and y0 < 0.0 < y0 + ny * res


def test_a_real_rig_takes_any_robot_model_and_no_world(rigs):
    ok = REAL_MISSION.replace("robot: {start", "robot: {model: spot, start")
    assert load_mission_text(ok, "real.yaml", registry=rigs).mission.robot.model == "spot"
    [problem] = _problems(REAL_MISSION + "world: {bounds: [0, 0, 10, 10]}\n", rigs)
    assert (problem.line, problem.path) == (14, "world")
    assert problem.message.startswith("unknown key 'world'; expected one of: terraprobe, name,")


def test_a_simulated_mission_without_world_is_an_error_naming_world(rigs, tmp_path, capsys, fake_cli_registry):
    text = REAL_MISSION.replace("use: real-test", "use: pybullet")
    [problem] = _problems(text, rigs)
    assert (problem.source, problem.line, problem.path) == ("m.yaml", 1, "world")
    assert problem.message == "required key is missing: rig 'pybullet' needs it"
    path = tmp_path / "no-world.yaml"
    path.write_text(text)
    assert cli.main(["validate", str(path)]) == 2
    assert capsys.readouterr().out == f"{path}:1: world: required key is missing: rig 'pybullet' needs it\n"


def test_the_simulated_rig_owns_world_materials_and_robot_model(rigs):
    text = REAL_MISSION.replace("use: real-test", "use: pybullet").replace(
        "robot: {start", "world: {bounds: [-1, -1, 13, 4]}\nmaterials: {soft: {stiffness: 900.0}}\nrobot: {model: aliengo, start")
    mission = load_mission_text(text, "sim.yaml", registry=rigs).mission
    assert isinstance(mission.rig_sections, SimSections)
    assert sim_world(mission).bounds == [-1, -1, 13, 4] and mission.map_bounds() == (-1, -1, 13, 4)
    assert mission.rig_sections.materials["soft"].stiffness == 900.0
    assert mission.robot.model == "aliengo" and mission.rig_sections.robot.model == "aliengo"


def test_a_wrapper_rig_owns_what_the_rig_it_wraps_owns(rigs):
    wrapping = "rig: {use: faulty, with: {wraps: {use: WRAPPED}, faults: []}}"
    real = REAL_MISSION.replace("rig: {use: real-test}", wrapping.replace("WRAPPED", "real-test"))
    assert load_mission_text(real, "m.yaml", registry=rigs).mission.rig_sections is None
    sim = REAL_MISSION.replace("rig: {use: real-test}", wrapping.replace("WRAPPED", "pybullet"))
    [problem] = _problems(sim, rigs)
    assert (problem.line, problem.path, problem.message) == (1, "world", "required key is missing: rig 'faulty' needs it")


def test_a_rig_of_its_own_keys_and_patches(rigs):
    text = REAL_MISSION.replace("use: real-test", "use: fence")
    mission = load_mission_text(text + "fence: [[0.0, 1.0], [2.0, 1.0]]\nexpect: {avoided: [yard]}\n", "m.yaml", registry=rigs).mission
    assert mission.rig_sections.fence == [[0.0, 1.0], [2.0, 1.0]] and mission.map_bounds() is None
    [problem] = _problems(text + "fence: [[0.0, x]]\n", rigs)
    assert (problem.line, problem.path) == (14, "fence[0][1]")
    [typo] = _problems(text + "fenec: []\n", rigs)
    assert typo.path == "fenec" and "(did you mean 'fence'?)" in typo.message and typo.message.endswith(", fence")


def test_expect_names_only_the_rigs_patches(rigs):
    [problem] = _problems(REAL_MISSION + "expect: {probed: [bush]}\n", rigs)
    assert (problem.line, problem.path) == (14, "expect.probed[0]")
    assert problem.message == "expected a patch name (no patches), found 'bush'"


def test_a_rig_whose_declaration_fails_is_named(rigs):
    [problem] = _problems(REAL_MISSION.replace("use: real-test", "use: broken-declaration"), rigs)
    assert (problem.line, problem.path) == (8, "plugins.rig.use")
    assert "rig 'broken-declaration' failed to declare its mission keys: RuntimeError: no schema today" in problem.message


def test_an_unknown_questionable_class_names_the_key_and_the_segmenters_classes(rigs):
    [problem] = _problems(REAL_MISSION.replace("questionable: [plants, water]", "questionable: [plants, watr]"), rigs)
    assert (problem.line, problem.path) == (12, "probing.questionable[1]")
    assert problem.message == "unknown class 'watr' (did you mean 'water'?); segmenter 'hsv' labels: plants, water"


def test_semantic_classes_are_the_segmenters(rigs):
    text = (REAL_MISSION.replace("{use: hsv}", "{use: grass}")
            .replace("{plants: 0.8, water: 0.3}", "{grass: 0.9, mud: 0.4}").replace("[plants, water]", "[mud]"))
    mission = load_mission_text(text, "m.yaml", registry=rigs).mission
    assert mission.probing.questionable == ["mud"] and mission.terrain.semantic_traversability == {"grass": 0.9, "mud": 0.4}
    problems = _problems(text.replace("{grass: 0.9,", "{plants: 0.9,").replace("[mud]", "[mud, gras]"), rigs)
    assert [(p.line, p.path) for p in problems] == [(10, "terrain.semantic_traversability.plants"), (12, "probing.questionable[1]")]
    assert problems[0].message == "unknown class 'plants'; segmenter 'grass' labels: grass, mud"
    assert problems[1].message == "unknown class 'gras' (did you mean 'grass'?); segmenter 'grass' labels: grass, mud"
    # the defaults (plants, water), not written in the file, are not held against the segmenter
    bare = text.replace("terrain:\n  semantic_traversability: {grass: 0.9, mud: 0.4}\n", "").replace("probing:\n  questionable: [mud]\n", "")
    assert load_mission_text(bare, "m.yaml", registry=rigs).mission.probing.questionable == ["plants", "water"]


def test_without_a_registry_the_installed_rig_validates_its_keys():
    from terraprobe.plugin_manager import load_registry

    if "pybullet" not in load_registry(autoload=False).components["rig"]:
        pytest.skip("the built-in pybullet rig is not registered")
    text = REAL_MISSION.replace("  rig: {use: real-test}\n", "") + "world: {bounds: [5, 0, 1, 1]}\n"
    with pytest.raises(MissionError) as info:
        load_mission_text(text, "m.yaml")
    [problem] = info.value.problems
    assert (problem.line, problem.path) == (13, "world.bounds") and "xmin < xmax" in problem.message


def test_the_picture_of_a_run_without_map_or_bounds_spans_start_and_goal(rigs):
    from terraprobe.runner import NO_MAP_MARGIN_M, _no_map_bounds

    mission = load_mission_text(REAL_MISSION, "real.yaml", registry=rigs).mission
    m = NO_MAP_MARGIN_M
    assert _no_map_bounds(mission) == (-m, -m, 12.0 + m, 3.0 + m)
