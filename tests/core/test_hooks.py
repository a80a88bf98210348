"""Each hook, called through pluggy on a fresh manager, returns the built-ins it should."""

import pytest

from terraprobe.plugin_manager import KINDS, make_plugin_manager

EXPECTED = {
    "terraprobe_segmenters": {"oracle", "hsv", "learned"},
    "terraprobe_path_planners": {"dijkstra", "astar"},
    "terraprobe_probe_planners": {"nearest"},
    "terraprobe_force_sensors": {"sim", "replay", "faulty"},
    "terraprobe_behaviours": {"perceive", "probe", "follow-path", "plan-path"},
    "terraprobe_trees": {"default", "vision-only"},
    "terraprobe_rigs": {"pybullet", "faulty"},
}


def test_expected_covers_every_hook():
    assert set(EXPECTED) == set(KINDS.values())


@pytest.mark.parametrize("hook", sorted(EXPECTED))
def test_builtin_hook_returns_factories(hook):
    pm, problems, _ = make_plugin_manager(autoload=False)
    assert problems == []
    results = getattr(pm.hook, hook)()
    names = set().union(*(set(r) for r in results if r))
    assert EXPECTED[hook] <= names
    for mapping in results:
        for name, factory in (mapping or {}).items():
            assert isinstance(name, str) and callable(factory)


def test_no_global_manager_is_loaded_at_import():
    import terraprobe.plugin_manager as module

    assert not any(type(v).__name__ == "PluginManager" for v in vars(module).values())
