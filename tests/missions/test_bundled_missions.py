"""Every bundled mission does what its description says (its ``expect:`` section)."""

from __future__ import annotations

import pytest

from terraprobe.expectations import unmet_expectations
from terraprobe.loader import bundled_missions

pytestmark = [pytest.mark.sim, pytest.mark.slow]


@pytest.mark.parametrize("name", list(bundled_missions()))
def test_bundled_mission_meets_its_expectations(mission_runs, name):
    run = mission_runs(name)
    assert run.mission.description, "every bundled mission states what should happen"
    assert run.mission.expect.outcome is not None
    assert unmet_expectations(run.mission, run.report) == []
    assert run.report["falls"] == []
    assert run.report["safety_violations"] == []
