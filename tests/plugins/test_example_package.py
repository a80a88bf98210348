"""The example third-party package installs with pip and registers through its entry point."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "terraprobe-example"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(importlib.util.find_spec("pip") is None, reason="pip is not available in this environment"),
    pytest.mark.skipif(importlib.util.find_spec("setuptools") is None, reason="setuptools is needed to build the example"),
]

PROBE = """
import json
from terraprobe.plugin_manager import load_registry
reg = load_registry()
print(json.dumps([[c.kind, c.name, c.distribution] for c in reg.all()]))
"""


def _run(*args, env=None):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300, env=env)


@pytest.fixture(scope="module")
def env(example_installed):
    """An environment with plugin autoload on, the example package installed."""
    return {k: v for k, v in os.environ.items() if k != "TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD"}


#: What the example registers: one component per hook.
EXAMPLE_COMPONENTS = {
    ("segmenter", "threshold"), ("path_planner", "straight"), ("probe_planner", "closest-cell"),
    ("force_sensor", "constant"), ("behaviour", "look-around"), ("tree", "look-first"), ("rig", "point"),
}


def test_pip_install_registers_one_component_per_hook(env):
    out = _run("-c", PROBE, env=env)
    assert out.returncode == 0, out.stderr
    listed = {(k, n): d for k, n, d in json.loads(out.stdout.strip().splitlines()[-1])}
    assert {key for key, dist in listed.items() if dist == "terraprobe-example"} == EXAMPLE_COMPONENTS
    # the built-ins still win their names and keep their distribution
    assert listed[("path_planner", "dijkstra")] == "terraprobe"

    # TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD=1 loads only the built-ins
    off = _run("-c", PROBE, env={**env, "TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD": "1"})
    assert off.returncode == 0, off.stderr
    names = {n for _, n, _ in json.loads(off.stdout.strip().splitlines()[-1])}
    assert "straight" not in names and "dijkstra" in names

    # and the example's own tests pass against the installed package
    own = _run("-m", "pytest", "-q", "-p", "no:cacheprovider", str(EXAMPLE / "tests"))
    assert own.returncode == 0, own.stdout[-2000:] + own.stderr[-2000:]

    # `terraprobe plugins` lists them, and a mission that uses one runs with it
    cli = str(Path(sys.executable).with_name("terraprobe"))
    listing = subprocess.run([cli, "plugins"], capture_output=True, text=True, timeout=120, env=env)
    assert listing.returncode == 0 and "terraprobe-example" in listing.stdout
    rows = {tuple(line.split()[:3]) for line in listing.stdout.splitlines()}
    assert {(kind, name, "terraprobe-example") for kind, name in EXAMPLE_COMPONENTS} <= rows


def test_the_point_rig_runs_the_default_tree_from_the_command_line(env, tmp_path):
    """No simulator: the example's ``point`` rig (a kinematic robot on a flat map, a scripted
    camera) walks its mission with the default tree, probes the moss once (110 N: C = 0) and
    reaches the goal; `terraprobe run` exits 0."""
    cli = str(Path(sys.executable).with_name("terraprobe"))
    run = subprocess.run([cli, "run", str(EXAMPLE / "missions" / "point-robot.yaml"), "--out", str(tmp_path), "--quiet"],
                         capture_output=True, text=True, timeout=300, env=env)
    report = json.loads((tmp_path / "report.json").read_text())
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert report["outcome"] == "reached" and report["tree"] == "default"
    assert [p["region"] for p in report["probes"]] == ["moss"] and report["probes"][0]["collapsibility"] == 0.0
    assert report["safety_violations"] == [] and (tmp_path / "map.png").is_file()


@pytest.mark.sim
def test_a_mission_runs_with_the_example_force_sensor(env, tmp_path):
    """The puddle mission with the example's `constant` sensor (100 N): the probe reads 100 N,
    C = 0, and the robot crosses the water to the goal."""
    cli = str(Path(sys.executable).with_name("terraprobe"))
    run = subprocess.run(
        [cli, "run", "shallow-water-shortcut", "--out", str(tmp_path), "--quiet",
         "--set", "plugins.force_sensor={use: constant, with: {force_n: 100.0}}"],
        capture_output=True, text=True, timeout=600, env=env,
    )
    report = json.loads((tmp_path / "report.json").read_text())
    assert run.returncode == 0, run.stderr[-2000:]
    assert report["outcome"] == "reached"
    assert report["probes"] and report["probes"][0]["force_n"] == 100.0
    assert report["probes"][0]["collapsibility"] == 0.0
