"""The paper's scenarios, tick by tick, against the pybullet rig (Haddeler et al. 2022, section 6)."""

from __future__ import annotations

import math

import pytest

from terraprobe.expectations import unmet_expectations
from terraprobe.rig import ArmPhase
from terraprobe.sim.mission_schema import sim_world

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_simulation_scenario_probes_plants_then_water_and_reaches_the_goal(mission_runs):
    run = mission_runs("plants-on-soft-soil")
    snaps = run.snapshots
    # 1. the robot sees the plants: semi-traversable 0.8 (paper 4.1), before any probe
    seen = run.first(lambda s: s.patch_t["bush"] == pytest.approx(0.8, abs=0.02))
    assert seen is not None and seen.probes == 0
    # 2. it stops within reach and pauses before it probes
    pressing = run.first(lambda s: s.arm in (ArmPhase.AIMING, ArmPhase.PRESSING))
    assert pressing is not None
    before = [s for s in snaps if s.tick < pressing.tick]
    assert any(s.running == "pause" for s in before[-15:])
    assert before[-1].speed < 0.1
    bush_probe = next(p for p in run.report["probes"] if p["region"] == "bush")
    reach = run.mission.probing.reach
    at_press = pressing.xy
    assert reach[0] - 0.05 <= math.dist(at_press, bush_probe["at"]) <= reach[1] + 0.05
    # 3. the probe finds collapsible ground: the region turns untraversable (1 - C <= 0.2)
    assert bush_probe["collapsibility"] >= 0.8
    after = run.first(lambda s: s.probes >= 1 and s.arm == ArmPhase.STOWED and s.t > bush_probe["stamp"])
    assert after.patch_t["bush"] <= 0.2
    # 4. the path goes around: every path followed after the probe keeps off untraversable cells
    # (it may still cross plant cells the camera has not classified yet; they join the probed
    # region, and take its C, as soon as they are seen)
    later = [s for s in snaps if s.tick > after.tick and s.running == "follow-path"]
    lethal = run.mission.terrain.lethal_below
    assert later and all(not s.path_min_t <= lethal for s in later)
    # 5. it probes the water, finds no bottom, avoids it and reaches the goal
    water = next(p for p in run.report["probes"] if p["region"] == "deep-water")
    assert water["collapsibility"] >= 0.95
    water_seen = run.first(lambda s: s.patch_t["deep-water"] == pytest.approx(0.3, abs=0.02))
    assert water_seen is not None and water_seen.t < water["stamp"]  # semi-untraversable, before its probe
    assert run.report["outcome"] == "reached"
    assert run.report["falls"] == [] and run.report["regions_entered"] == []
    assert run.report["safety_violations"] == []
    assert unmet_expectations(run.mission, run.report) == []


def test_real_world_scenario_crosses_hard_plants_and_avoids_soft_ones(mission_runs):
    run = mission_runs("real-world-plants")
    probes = {p["region"]: p for p in run.report["probes"]}
    assert probes["plants-on-hard-ground"]["collapsibility"] <= 0.15
    assert probes["plants-on-soft-soil"]["collapsibility"] >= 0.8
    assert "plants-on-hard-ground" in run.report["regions_entered"]
    assert "plants-on-soft-soil" not in run.report["regions_entered"]
    # the first patch is entered only after it was probed
    patch = next(p for p in sim_world(run.mission).patches if p.name == "plants-on-hard-ground")
    entered = run.first(lambda s: bool(patch.area.contains(*s.xy)))
    assert entered is not None and entered.probes >= 1
    assert run.report["outcome"] == "reached"
    assert unmet_expectations(run.mission, run.report) == []


def test_vision_only_walks_into_the_soft_soil_and_falls(mission_runs):
    run = mission_runs("plants-on-soft-soil", "tree=vision-only")
    assert run.report["outcome"] == "fell"
    assert run.report["probes"] == []
    assert "bush" in run.report["regions_entered"]
    assert run.report["falls"] and run.report["falls"][0]["at"][0] >= 3.9  # at the bush (x 4..6)
