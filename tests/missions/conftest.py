"""Shared mission runs: each bundled mission is run once per test session, tick by tick, with
a snapshot of what the tests check taken after every tick (real pybullet physics)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from terraprobe.loader import load_mission
from terraprobe.plugin_manager import load_registry
from terraprobe.rig import ArmPhase
from terraprobe.runner import MissionRunner
from terraprobe.sim.mission_schema import sim_world


@dataclass
class Snapshot:
    tick: int
    t: float
    running: str
    xy: np.ndarray
    speed: float
    arm: ArmPhase
    patch_t: dict[str, float]  # patch -> median traversability over its observed cells (NaN: none)
    path_patches: set[str]  # patches the current path crosses
    path_min_t: float  # lowest mapped traversability along the current path (NaN: none known)
    probes: int


@dataclass
class Run:
    mission: object
    report: dict
    snapshots: list[Snapshot] = field(default_factory=list)
    runner: MissionRunner | None = None

    def first(self, predicate):
        return next((s for s in self.snapshots if predicate(s)), None)


def patch_masks(mission, geometry):
    """Patch name -> bool per cell of ``geometry``: the cell's centre lies in the patch (the
    world's ground truth)."""
    xs, ys = geometry.cell_centres()
    return {p.name: p.area.contains(xs, ys) for p in sim_world(mission).patches}


def run_mission(name: str, out_dir: Path, overrides=(), record: bool = False, max_ticks: int = 5000) -> Run:
    registry = load_registry(autoload=False)
    loaded = load_mission(name, list(overrides), registry)
    runner = MissionRunner(loaded, registry, out_dir=out_dir, record=record)
    runner.setup()
    masks = patch_masks(loaded.mission, runner.mapper.map.geometry)
    run = Run(loaded.mission, {}, runner=runner)
    geo = runner.mapper.map.geometry
    while runner.outcome is None and runner.ticks < max_ticks:
        info = runner.tick()
        state = runner.rig.state()
        trav = runner.mapper.map["traversability"]
        patch_t = {}
        for pname, mask in masks.items():
            values = trav[mask & runner.mapper.observed]
            values = values[np.isfinite(values)]
            patch_t[pname] = float(np.median(values)) if len(values) else float("nan")
        path = runner.blackboard.get("path")
        crossed = set()
        min_t = float("nan")
        if path is not None:
            along = runner.mapper.map.at("traversability", path.points)
            min_t = float(np.nanmin(along)) if np.isfinite(along).any() else float("nan")
            ij = geo.world_to_cell(path.points)
            ij = ij[geo.inside(ij)]
            crossed = {p for p, m in masks.items() if m[ij[:, 0], ij[:, 1]].any()}
        run.snapshots.append(Snapshot(info.tick, info.sim_time, info.running, state.pose.xy.copy(), state.speed,
                                      runner.rig.arm_status().phase, patch_t, crossed, min_t, info.probes))
    run.report = runner.finish()
    return run


@pytest.fixture(scope="session")
def mission_runs(tmp_path_factory):
    """name -> Run, computed on first use and kept for the session."""
    cache: dict[tuple, Run] = {}

    def get(name: str, *overrides: str) -> Run:
        key = (name, overrides)
        if key not in cache:
            out = tmp_path_factory.mktemp(Path(name).stem)
            cache[key] = run_mission(name, out, overrides)
        return cache[key]

    return get
