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
