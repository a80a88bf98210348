"""Regression missions for the failure classes found on generated scenes (tests/missions/regressions)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from terraprobe.expectations import unmet_expectations
from tests.missions.conftest import patch_masks

pytestmark = [pytest.mark.sim, pytest.mark.slow]

HERE = Path(__file__).parent / "regressions"


def test_a_press_on_one_patch_does_not_clear_a_patch_joined_to_it(mission_runs):
    """Two patches 0.2 m apart are one region; the press on the hard one covers 2 m around it,
    so the collapsible one, beyond that reach, is pressed before the robot steps on it."""
    run = mission_runs(str(HERE / "joined-patches.yaml"))
    report = run.report
    probes = {p["region"]: p for p in report["probes"]}
    assert probes["plants-on-hard-ground"]["collapsibility"] <= 0.15
    assert probes["plants-on-collapsible-soil"]["collapsibility"] >= 0.8
    assert probes["plants-on-hard-ground"]["region_id"] == probes["plants-on-collapsible-soil"]["region_id"]
    assert report["outcome"] == "reached" and report["falls"] == [] and report["safety_violations"] == []
    assert unmet_expectations(run.mission, report) == []


def test_with_the_papers_one_press_per_region_the_robot_walks_in(mission_runs):
    """The contrast: with ``probing.coverage: null`` the first press clears the whole region."""
    run = mission_runs(str(HERE / "joined-patches.yaml"), "probing.coverage=null")
    assert run.report["outcome"] == "fell"
    assert "plants-on-collapsible-soil" in run.report["regions_entered"]
    assert [p["region"] for p in run.report["probes"]] == ["plants-on-hard-ground"]


def test_presses_at_a_pits_rim_do_not_confirm_each_other(mission_runs):
    """Plants over a pit: the first press lands within 0.2 m of the edge and reads about half
    the force of hard ground (intermediate): doubt, lethal for 0.5 m. The next press must lie
    ``probing.confirm_depth`` (0.25 m) deep; it reads the pit (C near 1) and the robot goes
    round, never entering. A later press on a sliver of plants at the pit's far rim (5 mm inside
    it) rests on the hard rim and reads C = 0: a firm reading at the region's rim is doubt too,
    and no cell of the pit is read walkable (before the rim rule, 1153 of them were)."""
    run = mission_runs(str(HERE / "pit-rim-presses.yaml"))
    report = run.report
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and report["regions_entered"] == [] and report["safety_violations"] == []
    first, deep, *rest = [p for p in report["probes"] if p["collapsibility"] is not None]
    assert 0.2 < first["collapsibility"] < 0.8 and first["at"][0] - 4.86 < 0.2
    assert deep["collapsibility"] >= 0.8 and deep["at"][0] - 4.86 >= 0.25
    pit = patch_masks(run.mission, run.runner.mapper.map.geometry)["covered-pit"]
    said = run.runner.mapper.map["collapsibility"][pit]
    assert np.isfinite(said).sum() > 1000 and np.nanmin(said) >= 0.8  # no press cleared pit ground
    assert unmet_expectations(run.mission, report) == []


def test_without_the_depth_rule_two_rim_presses_agree_and_the_robot_walks_in(mission_runs):
    """The contrast, ``probing.confirm_depth: null``: a second press beside the first, as
    shallow, agrees with it (C 0.58 and 0.46), and the robot walks into the pit."""
    run = mission_runs(str(HERE / "pit-rim-presses.yaml"), "probing.confirm_depth=null")
    assert run.report["outcome"] == "fell" and "covered-pit" in run.report["regions_entered"]
    readings = [p["collapsibility"] for p in run.report["probes"] if p["collapsibility"] is not None]
    assert len(readings) >= 2 and all(0.2 < c < 0.8 for c in readings)


def _tree_with(behaviour: str, params: dict, tree: str | None = None) -> str:
    """A ``tree=`` override: the default tree (or ``tree``, such an override) with its
    ``behaviour`` node given ``params``."""
    import json

    from terraprobe.behaviours.trees import default_tree

    tree = tree[len("tree="):] if tree is not None else json.dumps(default_tree())
    return "tree=" + tree.replace(f'"{behaviour}"', json.dumps({"behaviour": behaviour, "with": params}))


def _with_recoveries(n: int) -> str:
    """A ``tree=`` override: the default tree with ``n`` recoveries at one place."""
    return _tree_with("no-progress", {"recoveries": n})


def _without_close_following(tree: str | None = None) -> str:
    """A ``tree=`` override: the default tree (or ``tree``) with follow-path's
    ``close_lookahead`` off: the robot stops before a step that cuts its path's bend round
    unsafe ground, as it did before that rule."""
    return _tree_with("follow-path", {"close_lookahead": None}, tree)


def test_a_robot_beside_unseen_ground_follows_its_path_round_it(mission_runs):
    """The path bends round ground the camera never saw, 0.4 m off: the step toward the 0.5 m
    carrot would cut the bend over it, so the robot follows the path closely
    (``close_lookahead``) and walks round without stalling."""
    run = mission_runs(str(HERE / "unseen-beside-the-feet.yaml"))
    report = run.report
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and report["safety_violations"] == []
    assert not any(e.startswith("no progress: ") for _, e in report["events"])
    assert unmet_expectations(run.mission, report) == []


def test_a_robot_stalled_beside_unseen_ground_backs_up_and_goes_on(mission_runs):
    """Before the progress checker this mission stood 0.4 m from ground its camera never saw
    until the 120 s limit (``timeout``); now it backs up, sees it, and walks round. (With
    follow-path's close lookahead it does not stall there at all: it is turned off here, so the
    stall and the recovery are what is tested. Whether it stalls turns on the trot's and the
    presses' timing: at seed 0 it does, as at 4 and 6 of seeds 0-6; at the mission's own 3 it
    has not since the arm holds the tip's depth in the world frame.)"""
    run = mission_runs(str(HERE / "unseen-beside-the-feet.yaml"), _without_close_following(), "seed=0")
    report = run.report
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and "puddle" not in report["regions_entered"]
    assert any(e.startswith("no progress: ") for _, e in report["events"])
    assert unmet_expectations(run.mission, report) == []


def test_with_no_recovery_a_stall_ends_stuck_with_its_reason(mission_runs):
    """The honest ending: the first stall, with no recovery allowed, ends ``stuck`` (15 s
    after the robot stopped making progress), not ``timeout`` at 120 s."""
    run = mission_runs(str(HERE / "unseen-beside-the-feet.yaml"), _without_close_following(_with_recoveries(0)),
                       "seed=0")  # a seed that stalls, as in the test above
    report = run.report
    assert report["outcome"] == "stuck"
    assert report["reason"].startswith("moved less than 0.5 m in 15 s at (")
    assert "after 0 recoveries (last event: ground near (" in report["reason"]
    assert report["sim_time_s"] < 60.0


def test_a_segmenters_halo_does_not_wall_the_robot_in(mission_runs):
    """The paper mission with the learned segmenter: its halo of plant labels around the bush
    joins the bush's region. The lethal press (C = 1) speaks only for the cells sure of their
    class, so the halo stays questionable, a press there finds hard ground, and the robot goes
    round (before: the whole region lethal to within 0.2 m of the world's edge, ``no_path``)."""
    run = mission_runs("plants-on-soft-soil")
    assert run.mission.plugins.segmenter.use == "learned"  # as it ships
    report = run.report
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and report["safety_violations"] == []
    bush = [p for p in report["probes"] if p["region"] == "bush"]
    assert bush and all(p["collapsibility"] >= 0.8 for p in bush)
    assert "bush" not in report["regions_entered"] and "deep-water" not in report["regions_entered"]


def test_with_the_halo_labelled_and_every_cell_spread_to_the_robot_is_walled_in(mission_runs):
    """The contrast: the learned segmenter's unsure pixels taken as labelled (``min_confidence``
    and ``boundary_px`` 0) and a lethal press given every cell of its region
    (``spread_confidence`` null): the halo turns lethal with the bush, as before either rule.
    Either rule alone lets the robot round (docs/segmenters.md, docs/terrain.md)."""
    run = mission_runs("plants-on-soft-soil", "plugins.segmenter.use=learned", "plugins.segmenter.with.min_confidence=0",
                       "plugins.segmenter.with.boundary_px=0", "probing.spread_confidence=null")
    assert run.report["outcome"] == "no_path"
    assert "the goal lies outside it" in run.report["reason"]


def test_a_turn_beside_a_block_does_not_swing_the_legs_into_it(mission_runs):
    """A 0.6 m block 0.4 m beside the way round a bush: stopped beside it, the robot once turned
    on the spot and its rear thigh, 0.48 m from the base centre, struck the block's corner. Two
    rules keep its legs off it now: a turn that would sweep the body's box over relief is
    refused (logged once, with the relief cell), and the planner pays to keep the body's swept
    radius from lethal ground where there is room (``ROOM_COST``), so the robot seldom stops
    that close. Nothing but its feet touches the world."""
    run = mission_runs(str(HERE / "turn-beside-a-block.yaml"))
    report = run.report
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and report["regions_entered"] == [] and report["safety_violations"] == []
    refusals = [e for _, e in report["events"] if e.startswith("refused at") and "sweep the body over relief" in e]
    for refusal in refusals:  # any relief it names is the block's corner (3.5, -2.39), as the map reads it
        x, y = (float(v) for v in refusal.rsplit("(", 1)[1].rstrip(")").split(", "))
        assert abs(x - 3.5) < 0.15 and abs(y + 2.39) < 0.15
    assert unmet_expectations(run.mission, report) == []


def _closest_approach(run, centre: tuple[float, float]) -> float:
    """m: the least distance of the base centre, tick by tick, from ``centre``."""
    xy = np.array([s.xy for s in run.snapshots])
    return float(np.hypot(xy[:, 0] - centre[0], xy[:, 1] - centre[1]).min())


def test_a_rock_field_on_the_line_is_walked_round(mission_runs):
    """10 cm rocks in a 1.2 m circle across the line: the step gate reads them as ground the
    trot cannot walk, and the robot goes round without a probe (its base centre stays more than
    1 m from the field's centre, its feet on the field's rim at most)."""
    run = mission_runs(str(HERE / "rock-field-on-the-line.yaml"))
    report = run.report
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and report["safety_violations"] == [] and report["probes"] == []
    assert _closest_approach(run, (5.0, 0.0)) > 1.0
    assert unmet_expectations(run.mission, report) == []


def test_without_the_step_gate_the_robot_walks_onto_the_rocks_and_falls(mission_runs):
    """The contrast, ``terrain.geometry.critical_step: null``: slope and roughness alone read
    the field as walkable, the robot walks straight in and falls among the rocks."""
    run = mission_runs(str(HERE / "rock-field-on-the-line.yaml"), "terrain.geometry.critical_step=null")
    assert run.report["outcome"] == "fell"
    x, y = run.report["falls"][0]["at"]
    assert np.hypot(x - 5.0, y) < 1.2
