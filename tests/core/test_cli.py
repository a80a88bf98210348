"""The CLI verbs that do not run a mission: tree, plugins, bench perf (figures present, never timed)."""

import json

from terraprobe.cli import main


def test_tree_prints_the_default_pipeline(capsys):
    assert main(["tree", "plants-on-soft-soil"]) == 0
    out = capsys.readouterr().out
    for name in ("perceive", "plan-path", "detect-questionable", "approach", "pause", "probe", "follow-path"):
        assert name in out


def test_tree_dot_and_tree_override(capsys):
    assert main(["tree", "plants-on-soft-soil", "--dot", "--tree", "vision-only"]) == 0
    out = capsys.readouterr().out
    assert out.lstrip().startswith(("digraph", "strict digraph"))
    assert "follow-path" in out and "probe" not in out.replace("probe-or", "")


def test_plugins_lists_kind_name_distribution(capsys):
    assert main(["plugins"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:3] == ["kind", "name", "distribution"]
    rows = {tuple(line.split()[:3]) for line in lines[1:]}
    for row in [("segmenter", "hsv", "terraprobe"), ("path_planner", "dijkstra", "terraprobe"),
                ("rig", "pybullet", "terraprobe"), ("tree", "default", "terraprobe")]:
        assert row in rows


def test_bench_perf_json_is_one_object_with_the_figures(capsys):
    assert main(["bench", "perf", "--json", "--only", "terrain", "--repeats", "2"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["cpu_count"] >= 1
    assert figures["terrain_update_ms"] > 0 and figures["terrain_update_ms_100m"] > 0
