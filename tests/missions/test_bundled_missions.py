"""Every bundled mission does what its description says (its ``expect:`` section)."""

from __future__ import annotations

import numpy as np
import pytest

from terraprobe.expectations import unmet_expectations
from terraprobe.loader import bundled_missions

pytestmark = [pytest.mark.sim, pytest.mark.slow]


@pytest.mark.parametrize("name", list(bundled_missions()))
def test_bundled_mission_meets_its_expectations(mission_runs, name):
    run = mission_runs(name)
    assert run.mission.description, "every bundled mission states what should happen"
    assert run.mission.expect.outcome is not None
    assert run.mission.plugins.segmenter.use in ("learned", "hsv"), "a real segmenter, not the true labels"
    assert unmet_expectations(run.mission, run.report) == []
    assert run.report["falls"] == []
    assert run.report["safety_violations"] == []


def test_same_mission_and_seed_give_the_same_run(mission_runs, tmp_path):
    first = mission_runs("soft-but-walkable")
    again = mission_runs("soft-but-walkable", "seed=0")  # a second, separate run of the same seed
    assert again is not first
    a = np.array([s.xy for s in first.snapshots])
    b = np.array([s.xy for s in again.snapshots])
    assert a.shape == b.shape and np.array_equal(a, b)
    strip = lambda r: {k: v for k, v in r.items() if k != "wall_time_s"}  # noqa: E731
    assert strip(first.report) == strip(again.report)
