"""docs/missions.md stays accurate: its complete example validates, every key its tables name
exists in the schema (and every schema key is documented), and its example error output is what
``terraprobe validate`` prints."""

import re
from pathlib import Path

import pydantic
import pytest

from terraprobe import cli
from terraprobe.diagnostics import model_at
from terraprobe.loader import load_mission_text
from terraprobe.schema import Mission
from terraprobe.sim.mission_schema import SimSections, sim_mission

DOC = Path(__file__).resolve().parents[2] / "docs" / "missions.md"


@pytest.fixture(scope="module")
def doc() -> str:
    if not DOC.exists():
        pytest.skip("docs/missions.md is not in this checkout")
    return DOC.read_text(encoding="utf-8")


def _blocks(doc: str, lang: str) -> list[str]:
    """The bodies of the fenced blocks with this info string ("" for plain fences), in order."""
    return [body for info, body in re.findall(r"^```(\w*)\n(.*?)^```", doc, flags=re.S | re.M) if info == lang]


def test_complete_example_is_valid(doc):
    missions = [b for b in _blocks(doc, "yaml") if b.startswith("terraprobe: 1") and "name: plants-on-soft-soil" in b]
    assert len(missions) == 1
    mission = load_mission_text(missions[0], "docs/missions.md").mission
    # the example spells out the defaults: they must be the schema's
    defaults = sim_mission({"terraprobe": 1, "name": "x", "world": {"bounds": [0, 0, 1, 1]}, "goal": {"position": [0, 0]}})
    for section in ("terrain", "probing", "limits"):
        assert getattr(mission, section) == getattr(defaults, section), section
    assert (mission.robot.start, mission.robot.speed) == (defaults.robot.start, defaults.robot.speed)
    assert mission.rig_sections.robot == defaults.rig_sections.robot  # robot.model: the rig's default
    assert mission.goal.tolerance == defaults.goal.tolerance
    for kind in ("segmenter", "path_planner", "probe_planner", "force_sensor", "rig"):
        assert mission.plugin(kind).use == defaults.plugin(kind).use, kind


def test_tree_example_is_valid_syntax(doc):
    [tree] = [b for b in _blocks(doc, "yaml") if b.startswith("tree:\n")]
    text = "terraprobe: 1\nname: t\nworld: {bounds: [0, 0, 1, 1]}\ngoal: {position: [0, 0]}\n" + tree
    load_mission_text(text, "tree-example")  # schema level; names depend on the installed plugins


def _model_keys(model: type[pydantic.BaseModel], prefix: str = "") -> set[str]:
    keys = set()
    for name, field in model.model_fields.items():
        key = prefix + (field.alias or name)
        keys.add(key)
        sub = model_at([field.alias or name], model)
        if sub is not None and key not in ("world.patches", "world.relief"):
            keys |= _model_keys(sub, key + ".")
    return keys


def test_every_schema_key_is_documented(doc):
    documented = set(re.findall(r"^\| `([a-z_.]+)`", doc, flags=re.M))
    sections = set(re.findall(r"^### `([a-z_]+)`", doc, flags=re.M))
    # keys of list items (patches, relief, areas, materials) are documented by their last part;
    # plugins.<kind>.use / .with in the plugins section's text
    missing = {
        k for k in _model_keys(Mission) | _model_keys(SimSections)
        if k not in documented and k.rsplit(".", 1)[-1] not in documented and not k.endswith((".use", ".with"))
    }
    assert missing <= sections, missing


def test_error_example_matches_the_cli(doc, tmp_path, capsys, monkeypatch):
    [broken] = [b for b in _blocks(doc, "yaml") if "name: broken-example" in b]
    expected = next(b for b in _blocks(doc, "") if b.startswith("broken.yaml:"))
    (tmp_path / "broken.yaml").write_text(broken)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["validate", "broken.yaml"]) == 2
    assert capsys.readouterr().out == expected


def test_examples_validate_with_the_builtin_plugins(doc):
    from terraprobe.errors import MissionError
    from terraprobe.plugin_manager import load_registry

    registry = load_registry(autoload=False)
    if registry.problems:
        pytest.skip(f"a built-in plugin does not load yet: {registry.problems[0]}")
    [full] = [b for b in _blocks(doc, "yaml") if b.startswith("terraprobe: 1") and "name: plants-on-soft-soil" in b]
    [tree] = [b for b in _blocks(doc, "yaml") if b.startswith("tree:\n")]
    for text in (full, full.replace("tree: default\n", tree)):
        try:
            load_mission_text(text, "docs/missions.md", registry=registry)
        except MissionError as exc:
            pytest.fail(str(exc))
