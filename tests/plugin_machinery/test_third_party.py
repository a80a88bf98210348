"""Third-party plugins through entry points: the broken ones are named (plugin and distribution),
the healthy one still loads, ``terraprobe plugins`` shows both, and
``TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD=1`` loads only the built-ins.

Nothing here depends on what the built-in plugins register: assertions are about the test
distributions (``tp-*``) only.
"""

import json

import pytest

from terraprobe import cli
from terraprobe.errors import MissionError
from terraprobe.loader import load_mission_text
from terraprobe.plugin_manager import DEFAULT_PLUGINS, ENTRY_POINT_GROUP, load_registry, make_plugin_manager

#: Every test distribution under packages/ (see packages/README.md).
ALL = ("tp_healthy", "tp_broken_import", "tp_raising_hook", "tp_wrong_type", "tp_typo_hook", "tp_misspelt")


def _problems(registry, plugin):
    return [p for p in registry.problems if p.plugin == plugin]


def _ours(registry):
    return {(c.kind, c.name): c for c in registry.all() if c.distribution.startswith("tp-")}


def test_entry_points_are_discovered(install):
    import importlib.metadata

    install(*ALL)
    found = {ep.name: ep.dist.name for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}
    assert found["healthy"] == "tp-healthy-plugin"
    assert found["broken_import"] == "tp-broken-import"


def test_broken_plugins_are_named_and_the_healthy_one_loads(install):
    install(*ALL)
    registry = load_registry()

    broken = _problems(registry, "broken_import")
    assert len(broken) == 1
    assert broken[0].distribution == "tp-broken-import"
    assert broken[0].call == "import"
    assert "ImportError" in broken[0].message and "no-such-dependency" in broken[0].message

    raising = _problems(registry, "raising_hook")
    assert [(p.distribution, p.call) for p in raising] == [("tp-raising-hook", "terraprobe_segmenters")]
    assert "RuntimeError: segmenter hook exploded" in raising[0].message

    wrong = _problems(registry, "wrong_type")
    calls = {p.call: p.message for p in wrong}
    assert all(p.distribution == "tp-wrong-type" for p in wrong)
    assert "returned list" in calls["terraprobe_segmenters"]
    entries = sorted(p.message for p in wrong if p.call == "terraprobe_probe_planners")
    assert entries == ["entry 'tp-not-callable' is not a name -> callable factory", "entry 7 is not a name -> callable factory"]

    typo = _problems(registry, "typo_hook")
    assert [(p.distribution, p.call) for p in typo] == [("tp-typo-hook", "check_pending")]
    assert "terraprobe_segmentrs" in typo[0].message
    # a second plugin with an unknown hook is named too (check_pending stops at the first)
    misspelt = _problems(registry, "misspelt")
    assert [(p.distribution, p.call) for p in misspelt] == [("tp-misspelt", "check_pending")]
    assert "terraprobe_rig" in misspelt[0].message

    ours = _ours(registry)
    assert ours[("segmenter", "tp-healthy-seg")].distribution == "tp-healthy-plugin"
    assert ours[("segmenter", "tp-healthy-seg")].plugin == "healthy"
    assert ("path_planner", "tp-straight") in ours and ("behaviour", "tp-wave") in ours
    # the raising plugin's other hook still registered; nothing of the broken ones did
    assert ours[("path_planner", "tp-raising-ok")].distribution == "tp-raising-hook"
    assert ("force_sensor", "tp-bad-params") in ours  # registers fine; fails when validated
    assert not any(name in ("tp-typo-seg", "tp-misspelt-rig", "tp-not-callable") for _, name in ours)
    # every problem is printable and names its plugin and distribution
    for problem in registry.problems:
        assert str(problem).startswith(f"plugin {problem.plugin!r} ({problem.distribution}) failed in ")


def test_healthy_plugin_alone_has_no_problems_of_its_own(install):
    install("tp_healthy")
    registry = load_registry()
    assert not any(p.distribution.startswith("tp-") for p in registry.problems)
    assert ("segmenter", "tp-healthy-seg") in _ours(registry)


def test_builtins_load_through_the_same_path(install):
    install("tp_healthy")
    pm, problems, dists = make_plugin_manager()
    for module in DEFAULT_PLUGINS:
        # each built-in is either registered under its module name or reported by that name
        assert pm.has_plugin(module) or any(p.plugin == module for p in problems)
    assert dists["healthy"] == "tp-healthy-plugin"


def test_plugins_command_prints_failures_and_healthy_components(install, capsys):
    install(*ALL)
    assert cli.main(["plugins"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if "tp-healthy-seg" in line)
    assert row.split()[:4] == ["segmenter", "tp-healthy-seg", "tp-healthy-plugin", "healthy"]
    assert "tp-straight" in out and "tp-wave" in out
    assert "failed: plugin 'broken_import' (tp-broken-import) failed in import: ImportError" in out
    assert "failed: plugin 'raising_hook' (tp-raising-hook) failed in terraprobe_segmenters: RuntimeError" in out
    assert "failed: plugin 'wrong_type' (tp-wrong-type) failed in terraprobe_segmenters: returned list" in out
    assert "failed: plugin 'typo_hook' (tp-typo-hook) failed in check_pending" in out
    assert "failed: plugin 'misspelt' (tp-misspelt) failed in check_pending" in out
    assert "Traceback" not in out


def test_plugins_command_json(install, capsys):
    install(*ALL)
    assert cli.main(["plugins", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"kind": "segmenter", "name": "tp-healthy-seg", "distribution": "tp-healthy-plugin", "plugin": "healthy"} in data["components"]
    assert any(p.startswith("plugin 'broken_import' (tp-broken-import)") for p in data["problems"])


def test_disable_autoload_loads_only_builtins(install, monkeypatch, capsys):
    install(*ALL)
    monkeypatch.setenv("TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD", "1")
    registry = load_registry()
    assert _ours(registry) == {}
    assert not any(p.distribution.startswith("tp-") for p in registry.problems)
    assert all(c.distribution == "terraprobe" for c in registry.all())
    assert cli.main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "tp-healthy-seg" not in out and "tp-broken-import" not in out
    # and an explicit autoload=True overrides the variable
    assert ("segmenter", "tp-healthy-seg") in _ours(load_registry(autoload=True))


def _problems_at(registry, text, prefix):
    try:
        load_mission_text(text, "m.yaml", registry=registry)
    except MissionError as exc:
        return [p for p in exc.problems if p.path.startswith(prefix)]
    return []


MISSION = """\
terraprobe: 1
name: third-party
world: {bounds: [0, 0, 10, 10]}
goal: {position: [9, 9]}
plugins:
  segmenter: {use: tp-healthy-seg, with: {gain: 5}}
  force_sensor: {use: tp-bad-params}
"""


def test_third_party_params_are_validated_with_their_own_model(install):
    install(*ALL)
    registry = load_registry()
    seg = _problems_at(registry, MISSION, "plugins.segmenter")
    assert [(p.line, p.path) for p in seg] == [(6, "plugins.segmenter.with.gain")]
    assert "less than or equal to 2" in seg[0].message
    ok = _problems_at(registry, MISSION.replace("gain: 5", "gain: 1.5"), "plugins.segmenter")
    assert ok == []


def test_a_broken_params_model_is_named_not_raised(install):
    install(*ALL)
    registry = load_registry()
    found = _problems_at(registry, MISSION, "plugins.force_sensor")
    assert len(found) == 1
    assert found[0].path == "plugins.force_sensor.with" and found[0].line == 7
    assert "plugin 'wrong_type' (tp-wrong-type)" in found[0].message


@pytest.mark.parametrize("env", ["1", "true", "yes"])
def test_disable_values(install, monkeypatch, env):
    install("tp_healthy")
    monkeypatch.setenv("TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD", env)
    assert _ours(load_registry()) == {}
