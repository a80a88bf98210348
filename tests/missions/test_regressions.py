"""Regression missions for the failure classes found on generated scenes (tests/missions/regressions)."""

from __future__ import annotations

from pathlib import Path

import pytest

from terraprobe.expectations import unmet_expectations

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


def _with_recoveries(n: int) -> str:
    """A ``tree=`` override: the default tree with ``n`` recoveries at one place."""
    import json

    from terraprobe.behaviours.trees import default_tree

    tree = json.dumps(default_tree())
    return "tree=" + tree.replace('"no-progress"', '{"behaviour": "no-progress", "with": {"recoveries": %d}}' % n)


def test_a_robot_stalled_beside_unseen_ground_backs_up_and_goes_on(mission_runs):
    """Before the progress checker this mission stood 0.4 m from ground its camera never saw
    until the 120 s limit (``timeout``); now it backs up, sees it, and walks round."""
    run = mission_runs(str(HERE / "unseen-beside-the-feet.yaml"))
    report = run.report
    assert report["outcome"] == "reached", report["reason"]
    assert report["falls"] == [] and "puddle" not in report["regions_entered"]
    assert any(e.startswith("no progress: ") for _, e in report["events"])
    assert unmet_expectations(run.mission, report) == []


def test_with_no_recovery_a_stall_ends_stuck_with_its_reason(mission_runs):
    """The honest ending: the first stall, with no recovery allowed, ends ``stuck`` (15 s
    after the robot stopped making progress), not ``timeout`` at 120 s."""
    run = mission_runs(str(HERE / "unseen-beside-the-feet.yaml"), _with_recoveries(0))
    report = run.report
    assert report["outcome"] == "stuck"
    assert report["reason"].startswith("moved less than 0.5 m in 15 s at (")
    assert "after 0 recoveries (last event: ground near (" in report["reason"]
    assert report["sim_time_s"] < 60.0
