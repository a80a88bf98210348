"""A table of malformed missions, one per rule: each is rejected with exit status 2 and a
``FILE:LINE: key.path: message`` line naming where the problem is and what was expected.

Every case is a small edit of the valid base mission in ``conftest.py`` (whose line numbers the
expected lines refer to), or a whole small text where the rule is about the document itself. Each
case runs three ways: through :func:`terraprobe.loader.load_mission` (the problem's fields), through
``terraprobe.cli.main(["validate", ...])`` in this process (the printed line, exit 2, no traceback)
and, for a handful, through the installed ``terraprobe`` script in a subprocess.
"""

import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from terraprobe import cli
from terraprobe.errors import MissionError
from terraprobe.loader import load_mission, load_mission_text


@dataclass(frozen=True)
class Case:
    id: str
    line: int  # expected 1-based line (0: the file itself, e.g. it does not exist)
    path: str  # expected key path, as printed ("(document)" for the document as a whole)
    fragment: str  # a meaningful piece of the message: what was expected
    edits: tuple[tuple[str, str], ...] = ()  # (old, new) replacements on the base mission
    text: str | bytes | None = None  # the whole file instead of edits
    overrides: tuple[str, ...] = ()  # --set arguments
    set_source: bool = False  # the problem is located in the --set argument, not the file
    missing_file: bool = False


def edit(old: str, new: str) -> tuple[tuple[str, str], ...]:
    return ((old, new),)


BILLION_LAUGHS = "terraprobe: 1\nname: lol\n" + 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + "".join(
    f"{c}: &{c} [" + ",".join([f"*{p}"] * 9) + "]\n" for p, c in zip("abcdefgh", "bcdefghi")
)
DEEP_LISTS = "[" * 200 + "]" * 200
DEEP_MAPS = "{a: " * 200 + "1" + "}" * 200

CASES = [
    # ---------------------------------------------------------------- wrong types
    Case("string-for-number", 38, "terrain.resolution", "expected a valid number, found '0.05'", edit("resolution: 0.05", 'resolution: "0.05"')),
    Case("list-for-mapping", 31, "goal", "expected a valid dictionary", edit("goal: {position: [14.0, 0.0], tolerance: 0.3}", "goal: [14.0, 0.0]")),
    Case("bool-for-number", 30, "robot.speed", "expected a valid number, found True", edit("speed: 0.4", "speed: true")),
    Case("number-for-string", 9, "world.patches[0].name", "expected a valid string, found 42", edit("name: bush", "name: 42")),
    Case("string-for-list", 6, "world.bounds", "expected a valid list", edit("bounds: [-1.0, -4.0, 15.0, 4.0]", "bounds: everywhere")),
    Case("float-for-integer", 4, "seed", "expected a valid integer, found 1.5", edit("seed: 7", "seed: 1.5")),
    Case("mapping-for-list", 45, "probing.questionable", "expected a valid list", edit("questionable: [plants, water]", "questionable: {plants: 1}")),
    Case("date-for-string", 3, "description", "expected a valid string", edit("description: A valid mission the malformed cases derive from.", "description: 2024-05-01")),
    Case("wrong-list-length", 29, "robot.start", "at least 3 items", edit("start: [0.0, 0.0, 0.0]", "start: [0.0, 0.0]")),
    Case("nan-number", 30, "robot.speed", "expected a finite number", edit("speed: 0.4", "speed: .nan")),
    # ---------------------------------------------------------------- out of range
    Case("resolution-zero", 38, "terrain.resolution", "greater than or equal to 0.01", edit("resolution: 0.05", "resolution: 0")),
    Case("f-hard-negative", 44, "probing.f_hard", "greater than 0", edit("f_hard: 100.0", "f_hard: -5.0")),
    Case("lethal-below-1.5", 42, "terrain.lethal_below", "less than 1", edit("lethal_below: 0.2", "lethal_below: 1.5")),
    Case("speed-zero", 30, "robot.speed", "greater than 0", edit("speed: 0.4", "speed: 0")),
    Case("tolerance-negative", 31, "goal.tolerance", "greater than 0", edit("tolerance: 0.3", "tolerance: -0.3")),
    Case("seed-negative", 4, "seed", "greater than or equal to 0", edit("seed: 7", "seed: -1")),
    Case("score-above-one", 40, "terrain.semantic_traversability.plants", "less than or equal to 1", edit("{plants: 0.8, water: 0.3}", "{plants: 1.8, water: 0.3}")),
    Case("sim-time-zero", 54, "limits.sim_time", "greater than 0", edit("sim_time: 300", "sim_time: 0")),
    Case("bounds-inverted", 6, "world.bounds", "xmin < xmax", edit("bounds: [-1.0, -4.0, 15.0, 4.0]", "bounds: [15.0, -4.0, -1.0, 4.0]")),
    Case("reach-min-not-below-max", 46, "probing.reach", "min < max", edit("reach: [0.4, 0.8]", "reach: [0.8, 0.4]")),
    # ---------------------------------------------------------------- unknown keys, every depth
    Case("unknown-key-top", 4, "sede", "unknown key 'sede' (did you mean 'seed'?)", edit("seed: 7", "sede: 7")),
    Case("unknown-key-depth-2", 28, "robot.modle", "unknown key 'modle' (did you mean 'model'?)", edit("model: aliengo", "modle: aliengo")),
    Case("unknown-key-depth-3", 41, "terrain.geometry.w_rougness", "did you mean 'w_roughness'?", edit("{w_roughness:", "{w_rougness:")),
    Case("unknown-key-in-list-item", 16, "world.patches[1].grund", "did you mean 'ground'?", edit("ground: pit", "grund: pit")),
    Case("unknown-key-in-area", 10, "world.patches[0].area.bxo", "did you mean 'box'?", edit("{box: [4.0,", "{bxo: [4.0,")),
    Case("unknown-material-key", 26, "materials.sofft", "'hard', 'soft', 'collapsible' or 'pit'", edit("soft: {stiffness", "sofft: {stiffness")),
    Case("duplicate-key", 5, "seed", "duplicate key 'seed' (first at line 4)", edit("seed: 7\n", "seed: 7\nseed: 8\n")),
    # ---------------------------------------------------------------- across keys
    Case("duplicate-patch-name", 13, "world.patches[1].name", "duplicate patch name 'bush'", edit("name: pond", "name: bush")),
    Case("patch-outside-bounds", 14, "world.patches[1].area", "inside the bounds", edit("{circle: [9.0, 2.0, 1.0]}", "{circle: [9.0, 3.5, 1.0]}")),
    Case("relief-outside-bounds", 24, "world.relief[2].area", "inside the bounds", edit("[13, 2, 13.4, 3.5]", "[13, 2, 13.4, 4.5]")),
    Case("start-outside-bounds", 29, "robot.start", "start inside the bounds", edit("start: [0.0, 0.0, 0.0]", "start: [20.0, 0.0, 0.0]")),
    Case("goal-outside-bounds", 31, "goal.position", "goal inside the bounds", edit("position: [14.0, 0.0]", "position: [14.0, 9.0]")),
    Case("unknown-semantic-class", 40, "terrain.semantic_traversability.gravel", "unknown class 'gravel'", edit("{plants: 0.8, water: 0.3}", "{plants: 0.8, water: 0.3, gravel: 0.5}")),
    Case("questionable-without-score", 45, "probing.questionable[1]", "has no terrain.semantic_traversability score", edit("{plants: 0.8, water: 0.3}", "{plants: 0.8}")),
    # ---------------------------------------------------------------- areas and relief
    Case("polygon-two-points", 19, "world.patches[2].area.polygon", "at least 3 items", edit("[[11, -3], [13, -3], [12, -1]]", "[[11, -3], [13, -3]]")),
    Case("polygon-zero-area", 19, "world.patches[2].area", "polygon has zero area", edit("[[11, -3], [13, -3], [12, -1]]", "[[11, -3], [12, -3], [13, -3]]")),
    Case("box-xmin-above-xmax", 10, "world.patches[0].area", "xmin < xmax", edit("[4.0, -1.5, 6.0, 1.5]", "[6.0, -1.5, 4.0, 1.5]")),
    Case("circle-radius-zero", 14, "world.patches[1].area", "radius must be > 0", edit("[9.0, 2.0, 1.0]", "[9.0, 2.0, 0.0]")),
    Case("area-two-shapes", 10, "world.patches[0].area", "exactly one of box, circle, polygon; found ['box', 'circle']", edit("{box: [4.0, -1.5, 6.0, 1.5]}", "{box: [4.0, -1.5, 6.0, 1.5], circle: [5, 0, 1]}")),
    Case("area-no-shape", 10, "world.patches[0].area", "exactly one of box, circle, polygon; found none", edit("{box: [4.0, -1.5, 6.0, 1.5]}", "{}")),
    Case("ramp-without-rise", 22, "world.relief[0]", "a ramp needs rise", edit("kind: ramp, rise: 0.25, ", "kind: ramp, ")),
    Case("block-without-height", 24, "world.relief[2]", "block needs height", edit("kind: block, height: 0.6", "kind: block")),
    Case("depth-on-hard-ground", 13, "world.patches[1]", "depth applies only to pits and water", (("cover: water", "cover: none"), ("ground: pit", "ground: hard"))),
    Case("unknown-material", 12, "world.patches[0].ground", "expected 'hard', 'soft', 'collapsible' or 'pit', found 'quicksand'", edit("ground: collapsible", "ground: quicksand")),
    Case("unknown-cover", 11, "world.patches[0].cover", "expected 'none', 'plants' or 'water', found 'grass'", edit("cover: plants", "cover: grass")),
    Case("unknown-relief-kind", 23, "world.relief[1].kind", "'ramp', 'rocks' or 'block'", edit("kind: rocks", "kind: hill")),
    Case("unknown-robot-model", 28, "robot.model", "expected 'aliengo'", edit("model: aliengo", "model: spot")),
    Case("expect-unknown-patch", 57, "expect.probed[1]", "expected a patch name (bush, pond, mud), found 'pnod'", edit("probed: [bush, pond]", "probed: [bush, pnod]")),
    Case("expect-band-inverted", 59, "expect.collapsibility", "must be [min, max] with min <= max", edit("{bush: [0.8, 1.0]}", "{bush: [1.0, 0.8]}")),
    Case("expect-unknown-outcome", 56, "expect.outcome", "'reached', 'fell', 'no_path'", edit("outcome: reached", "outcome: arrived")),
    # ---------------------------------------------------------------- plugins (registry)
    Case("unknown-plugin-name", 33, "plugins.segmenter.use", "found 'hvs' (did you mean 'hsv'?)", edit("{use: hsv}", "{use: hvs}")),
    Case("python-import-path-as-plugin", 34, "plugins.path_planner.use", "expected one of: dijkstra; found 'os.system'", edit("{use: dijkstra}", "{use: os.system}")),
    Case("plugin-param-out-of-range", 36, "plugins.force_sensor.with.noise_std", "greater than or equal to 0", edit("noise_std: 1.5", "noise_std: -1.5")),
    Case("plugin-param-unknown", 36, "plugins.force_sensor.with.noise_sd", "unknown key 'noise_sd' (did you mean 'noise_std'?)", edit("noise_std: 1.5", "noise_sd: 1.5")),
    Case("plugin-param-wrong-type", 33, "plugins.segmenter.with.threshold", "expected a valid number", edit("{use: hsv}", "{use: hsv, with: {threshold: high}}")),
    Case("plugin-takes-no-params", 34, "plugins.path_planner.with.weight", "takes no parameters", edit("{use: dijkstra}", "{use: dijkstra, with: {weight: 2}}")),
    Case("plugin-ref-unknown-key", 33, "plugins.segmenter.uses", "did you mean 'use'?", edit("{use: hsv}", "{use: hsv, uses: oracle}")),
    # ---------------------------------------------------------------- inline trees
    Case("tree-unknown-kind", 48, "tree.sequense", "unknown node kind 'sequense' (did you mean 'sequence'?)", edit("  sequence: mission", "  sequense: mission")),
    Case("tree-two-kind-keys", 51, "tree.children[1]", "exactly one node kind key", edit("{behaviour: probe, name:", "{behaviour: probe, selector: both, name:")),
    Case("tree-missing-children", 53, "tree.children[3]", "a sequence needs 'children'", edit("{subtree: default}", "{sequence: empty}")),
    Case("tree-empty-children", 53, "tree.children[3].children", "a non-empty list of nodes", edit("{subtree: default}", "{selector: none, children: []}")),
    Case("tree-unknown-behaviour", 50, "tree.children[0]", "found 'lokk' (did you mean 'look'?)", edit("- look", "- lokk")),
    Case("tree-unknown-behaviour-node", 51, "tree.children[1].behaviour", "found 'prob' (did you mean 'probe'?)", edit("{behaviour: probe,", "{behaviour: prob,")),
    Case("tree-bad-decorator-param", 52, "tree.children[2].attempts", "a whole number >= 1", edit("attempts: 3", "attempts: 0")),
    Case("tree-decorator-param-type", 52, "tree.children[2].attempts", "a whole number >= 1, found '3'", edit("attempts: 3", "attempts: '3'")),
    Case("tree-unknown-key-in-node", 52, "tree.children[2].tries", "unknown key 'tries' for a retry", edit("child: walk_to_goal}", "child: walk_to_goal, tries: 2}")),
    Case("tree-unknown-subtree", 53, "tree.children[3].subtree", "found 'defualt' (did you mean 'default'?)", edit("{subtree: default}", "{subtree: defualt}")),
    Case("tree-invalid-subtree", 53, "tree.children[3].subtree", "tree 'broken' is invalid", edit("{subtree: default}", "{subtree: broken}")),
    Case("tree-behaviour-param", 51, "tree.children[1].with.force", "greater than 0", edit("with: {force: 100.0}", "with: {force: -1}")),
    Case("tree-parallel-policy", 53, "tree.children[3].policy", "expected all or one, found 'some'", edit("{subtree: default}", "{parallel: both, policy: some, children: [look]}")),
    Case("tree-node-wrong-type", 50, "tree.children[0]", "expected a behaviour name or a mapping", edit("- look", "- 42")),
    Case("tree-unknown-named-tree", 47, "tree", "found 'defualt'", text=None, edits=(("tree:\n  sequence: mission\n  children:\n    - look\n    - {behaviour: probe, name: probe-bush, with: {force: 100.0}}\n    - {retry: walk, attempts: 3, child: walk_to_goal}\n    - {subtree: default}\n", "tree: defualt\n"),)),
    # ---------------------------------------------------------------- --set
    Case("set-without-equals", 1, "(document)", "expected KEY=VALUE", overrides=("terrain.resolution",), set_source=True),
    Case("set-unknown-key", 1, "terrain.resolutoin", "did you mean 'resolution'?", overrides=("terrain.resolutoin=0.1",), set_source=True),
    Case("set-invalid-value", 1, "terrain.resolution", "greater than or equal to 0.01", overrides=("terrain.resolution=0",), set_source=True),
    Case("set-wrong-type", 1, "robot.speed", "expected a valid number, found 'fast'", overrides=("robot.speed=fast",), set_source=True),
    Case("set-index-out-of-range", 1, "world.patches", "expected a list index below 3, found '7'", overrides=("world.patches.7.name=x",), set_source=True),
    Case("set-value-not-yaml", 1, "name", "not valid YAML", overrides=("name=[unclosed",), set_source=True),
    Case("set-through-scalar", 1, "seed", "expected a mapping to set 'x' in, found 7", overrides=("seed.x=1",), set_source=True),
    # ---------------------------------------------------------------- safe YAML
    Case("python-object-tag", 3, "description", "tag 'tag:yaml.org,2002:python/object/apply:os.system' refused", edit("description: A valid mission the malformed cases derive from.", "description: !!python/object/apply:os.system [echo pwned]")),
    Case("python-name-tag", 38, "terrain.resolution", "python/name:os.system' refused", edit("resolution: 0.05", "resolution: !!python/name:os.system ''")),
    Case("custom-tag", 30, "robot.speed", "tag '!fast' refused", edit("speed: 0.4", "speed: !fast 0.4")),
    Case("alias-bomb", 1, "(document)", "aliases would expand to more than", text=BILLION_LAUGHS),
    Case("too-many-aliases", 3, "(document)", "more than 100 aliases", text="terraprobe: 1\nx: &x 1\ny: [" + ", ".join(["*x"] * 150) + "]\n"),
    Case("recursive-alias", 47, "(document)", "recursive alias", edits=(("tree:\n  sequence: mission", "tree: &t\n  sequence: mission"), ("- look", "- *t\n    - *t"))),
    Case("deep-nested-lists", 3, "(document)", "nesting deeper than 32 levels", edit("description: A valid mission the malformed cases derive from.", "description: " + DEEP_LISTS)),
    Case("deep-nested-mappings", 3, "(document)", "nesting deeper than 32 levels", edit("description: A valid mission the malformed cases derive from.", "description: " + DEEP_MAPS)),
    Case("complex-key", 55, "(document)", "expected a plain key", edit("limits: {sim_time: 300, rate: 5.0}\n", "limits: {sim_time: 300, rate: 5.0}\n? [a, b]\n: 1\n")),
    # ---------------------------------------------------------------- the document
    Case("empty-file", 1, "(document)", "empty document", text=""),
    Case("only-a-comment", 1, "(document)", "empty document", text="# nothing here but a comment\n"),
    Case("top-level-list", 1, "(document)", "expected a mapping of mission keys, found list", text="- terraprobe: 1\n- name: a-list\n"),
    Case("top-level-scalar", 1, "(document)", "expected a mapping of mission keys, found str", text="just some words\n"),
    Case("non-string-top-key", 1, "(document)", "expected string keys, found 1", text="1: one\nterraprobe: 1\n"),
    Case("schema-version-2", 1, "terraprobe", "expected schema version 1 (terraprobe: 1), found 2", edit("terraprobe: 1", "terraprobe: 2")),
    Case("schema-version-missing", 1, "terraprobe", "found no terraprobe key", edit("terraprobe: 1\n", "")),
    Case("schema-version-string", 1, "terraprobe", "found '1'", edit("terraprobe: 1", "terraprobe: '1'")),
    Case("yaml-bad-indentation", 29, "(document)", "not valid YAML: mapping values are not allowed here", edit("  start: [0.0, 0.0, 0.0]", "   start: [0.0, 0.0, 0.0]")),
    Case("yaml-tab-indentation", 30, "(document)", "not valid YAML: found character '\\t'", edit("  speed: 0.4", "\tspeed: 0.4")),
    Case("yaml-unclosed-flow", 32, "(document)", "not valid YAML", edit("goal: {position: [14.0, 0.0], tolerance: 0.3}", "goal: {position: [14.0, 0.0], tolerance: 0.3")),
    Case("name-bad-characters", 2, "name", "should match pattern '^[a-z0-9][a-z0-9-]*$'", edit("name: base-mission", "name: Base_Mission!")),
    Case("missing-required-key", 1, "goal", "required key is missing", edit("goal: {position: [14.0, 0.0], tolerance: 0.3}\n", "")),
    Case("nonexistent-file", 0, "(document)", "no such file or bundled mission", missing_file=True),
    Case("non-utf8-file", 3, "(document)", "expected UTF-8 text, found byte b'\\xe9'", text=b"terraprobe: 1\nname: latin\ndescription: caf\xe9 \xff\n"),
]

assert len({c.id for c in CASES}) == len(CASES), "case ids must be unique"

#: Cases run through the installed ``terraprobe`` script too. They fail before the registry is
#: consulted, so the real plugins (whatever they register) cannot change the outcome.
SUBPROCESS_CASES = {
    "string-for-number", "python-object-tag", "alias-bomb", "deep-nested-lists", "empty-file",
    "yaml-bad-indentation", "schema-version-2", "non-utf8-file", "nonexistent-file", "set-without-equals",
}


def mission_text(case: Case, base: str) -> str | bytes:
    if case.text is not None:
        return case.text
    text = base
    for old, new in case.edits:
        assert text.count(old) >= 1, f"{case.id}: {old!r} is not in the base mission"
        text = text.replace(old, new, 1)
    return text


def write_case(case: Case, base: str, tmp_path: Path) -> Path:
    path = tmp_path / f"{case.id}.yaml"
    if case.missing_file:
        return path
    content = mission_text(case, base)
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def expected_prefix(case: Case, path: Path) -> str:
    source = f"--set {case.overrides[0]}" if case.set_source else str(path)
    return f"{source}:{case.line}: {case.path}:"


def cli_args(case: Case, path: Path) -> list[str]:
    args = ["validate", str(path)]
    for override in case.overrides:
        args += ["--set", override]
    return args


def assert_reported(output: str, case: Case, path: Path) -> None:
    prefix = expected_prefix(case, path)
    lines = [line for line in output.splitlines() if line.startswith(prefix)]
    assert lines, f"{case.id}: no line starting {prefix!r} in:\n{output}"
    assert any(case.fragment in line for line in lines), f"{case.id}: {case.fragment!r} not in {lines}"


def test_the_table_is_big_enough():
    assert len(CASES) >= 45


def test_the_base_mission_is_valid(base_text, registry, tmp_path, capsys, fake_cli_registry):
    loaded = load_mission_text(base_text, "base.yaml", registry=registry)
    assert loaded.mission.name == "base-mission"
    path = tmp_path / "base.yaml"
    path.write_text(base_text)
    assert cli.main(["validate", str(path)]) == 0
    assert capsys.readouterr().out.strip() == f"{path}: ok"


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_loader_names_line_and_key_path(case, base_text, registry, tmp_path):
    path = write_case(case, base_text, tmp_path)
    with pytest.raises(MissionError) as info:
        load_mission(path, case.overrides, registry)
    problems = info.value.problems
    source = f"--set {case.overrides[0]}" if case.set_source else str(path)
    matching = [p for p in problems if p.source == source and p.line == case.line and (p.path or "(document)") == case.path]
    assert matching, f"{case.id}: expected {source}:{case.line}: {case.path}, got {[str(p) for p in problems]}"
    assert any(case.fragment in p.message for p in matching), [p.message for p in matching]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_cli_validate_in_process(case, base_text, tmp_path, capsys, fake_cli_registry):
    path = write_case(case, base_text, tmp_path)
    status = cli.main(cli_args(case, path))
    captured = capsys.readouterr()
    assert status == 2, captured.out + captured.err
    assert "Traceback" not in captured.out + captured.err
    assert_reported(captured.out, case, path)


def _script() -> Path:
    script = Path(sys.executable).with_name("terraprobe")
    if not script.exists():
        pytest.skip("the terraprobe console script is not installed next to this Python")
    return script


@pytest.mark.parametrize("case", [c for c in CASES if c.id in SUBPROCESS_CASES], ids=lambda c: c.id)
def test_cli_validate_subprocess(case, base_text, tmp_path):
    path = write_case(case, base_text, tmp_path)
    result = subprocess.run(
        [str(_script()), *cli_args(case, path)], capture_output=True, text=True, timeout=60,
        env={**os.environ, "TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD": "1"},
    )
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stdout + result.stderr
    assert_reported(result.stdout, case, path)


def test_subprocess_table_is_known():
    assert SUBPROCESS_CASES <= {c.id for c in CASES}


def test_alias_bomb_is_refused_quickly():
    start = time.perf_counter()
    with pytest.raises(MissionError):
        load_mission_text(BILLION_LAUGHS, "lol.yaml")
    assert time.perf_counter() - start < 1.0


def test_deep_nesting_is_refused_quickly():
    for text in ("a: " + "[" * 5000 + "]" * 5000, "a: " + "{a: " * 5000 + "1" + "}" * 5000):
        start = time.perf_counter()
        with pytest.raises(MissionError) as info:
            load_mission_text(text, "deep.yaml")
        assert time.perf_counter() - start < 1.0
        assert "nesting deeper than" in str(info.value)


def test_every_schema_problem_in_a_file_is_reported(base_text, tmp_path, capsys, fake_cli_registry):
    text = (
        base_text.replace("seed: 7", "seed: -1")
        .replace("speed: 0.4", "speed: fast")
        .replace("cover: plants", "cover: grass")
        .replace("resolution: 0.05", "resolutoin: 0.05")
        .replace("f_hard: 100.0", "f_hard: 0")
    )
    path = tmp_path / "many.yaml"
    path.write_text(text)
    assert cli.main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    for line, key in [(4, "seed"), (30, "robot.speed"), (11, "world.patches[0].cover"), (38, "terrain.resolutoin"), (44, "probing.f_hard")]:
        assert f"{path}:{line}: {key}:" in out, out
    assert len(out.strip().splitlines()) == 5


def test_every_cross_key_plugin_and_tree_problem_is_reported(base_text, tmp_path, capsys, fake_cli_registry):
    text = (
        base_text.replace("name: pond", "name: bush")
        .replace("position: [14.0, 0.0]", "position: [14.0, 9.0]")
        .replace("{use: hsv}", "{use: hvs}")
        .replace("noise_std: 1.5", "noise_std: -1.5")
        .replace("- look", "- lokk")
        .replace("attempts: 3", "attempts: 0")
    )
    path = tmp_path / "many.yaml"
    path.write_text(text)
    assert cli.main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    expected = [
        (13, "world.patches[1].name"), (31, "goal.position"), (33, "plugins.segmenter.use"),
        (36, "plugins.force_sensor.with.noise_std"), (50, "tree.children[0]"), (52, "tree.children[2].attempts"),
        (57, "expect.probed[1]"),  # the renamed patch 'pond' no longer exists
    ]
    for line, key in expected:
        assert f"{path}:{line}: {key}:" in out, out
    assert len(out.strip().splitlines()) == len(expected)


def test_several_files_each_reported(base_text, tmp_path, capsys, fake_cli_registry):
    good = tmp_path / "good.yaml"
    good.write_text(base_text)
    bad = tmp_path / "bad.yaml"
    bad.write_text(base_text.replace("speed: 0.4", "speed: 0"))
    assert cli.main(["validate", str(good), str(bad)]) == 2
    out = capsys.readouterr().out
    assert f"{good}: ok" in out
    assert f"{bad}:30: robot.speed:" in out


def test_bad_command_line_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["validate"])
    assert info.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


# --------------------------------------------------------------------------- the real built-ins
def _real_registry_with(kind: str, name: str, param: str):
    from terraprobe.components import params_model
    from terraprobe.plugin_manager import load_registry

    registry = load_registry(autoload=False)
    component = registry.components[kind].get(name)
    model = params_model(component) if component else None
    if model is None or param not in model.model_fields:
        pytest.skip(f"the built-in {kind} {name!r} does not (yet) take {param!r}")
    return registry


def test_builtin_plugin_parameters_through_the_cli(tmp_path, capsys, monkeypatch):
    """The same rules with the real registry: the built-in force sensor validates its own ``with:``."""
    _real_registry_with("force_sensor", "sim", "noise_std")
    from terraprobe.loader import bundled_missions

    monkeypatch.setenv("TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD", "1")
    text = bundled_missions()["plants-on-soft-soil"].read_text()
    assert "noise_std: 1.5" in text
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "noise_std: 1.5" in l)
    path = tmp_path / "bad-sensor.yaml"
    assert "{use: learned}" in text
    path.write_text(text.replace("noise_std: 1.5", "nosie_std: 1.5").replace("{use: learned}", "{use: hvs}"))
    assert cli.main(["validate", str(path), "--set", "plugins.path_planner.with.no_such_param=1"]) == 2
    out = capsys.readouterr().out
    assert f"{path}:{line}: plugins.force_sensor.with.nosie_std: unknown key 'nosie_std' (did you mean 'noise_std'?)" in out
    assert "plugins.segmenter.use: expected one of:" in out and "found 'hvs' (did you mean 'hsv'?)" in out
    assert "--set plugins.path_planner.with.no_such_param=1:1: plugins.path_planner.with.no_such_param:" in out


def test_swapping_a_plugin_drops_the_old_plugins_parameters():
    # plants-on-soft-soil gives the sim sensor {noise_std: 1.5}: the replay sensor takes no such key
    swapped = load_mission("plants-on-soft-soil", ["plugins.force_sensor.use=constant-test"], None).mission
    assert swapped.plugins.force_sensor.use == "constant-test" and swapped.plugins.force_sensor.with_ == {}
    kept = load_mission("plants-on-soft-soil", ["plugins.force_sensor.use=sim"], None).mission  # same name
    assert kept.plugins.force_sensor.with_ == {"noise_std": 1.5}
    given = load_mission("plants-on-soft-soil", ["plugins.force_sensor.use=other", "plugins.force_sensor.with.x=1"], None).mission
    assert given.plugins.force_sensor.with_ == {"x": 1}


def test_a_parameter_for_a_plugin_the_file_leaves_to_its_default():
    # plants-on-soft-soil names no rig: the override sets a parameter of the default one (pybullet)
    mission = load_mission("plants-on-soft-soil", ["plugins.rig.with.camera_processes=0"], None).mission
    assert mission.plugins.rig.use == "pybullet" and mission.plugins.rig.with_ == {"camera_processes": 0}
