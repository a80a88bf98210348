"""The benchmark's baseline trees on the paper's mission (real pybullet physics): ``periodic``
presses the path every 2 m whatever the camera sees and so misses the bush; ``oracle`` knows
every region's ground and walks round the bush and the water without a probe."""

from __future__ import annotations

import pytest

from terraprobe.testing import TRUE_LABELS
from tests.missions.conftest import run_mission

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_periodic_presses_every_two_metres_and_walks_into_the_bush(tmp_path):
    run = run_mission("plants-on-soft-soil", tmp_path, [TRUE_LABELS, "tree=periodic"])
    report = run.report
    first = report["probes"][0]
    # straight down y = 0 from x = 0: 2 m walked, then a point 0.55 m further along the path
    assert 2.3 <= first["at"][0] <= 2.8 and abs(first["at"][1]) < 0.1
    assert first["region"] is None and first["collapsibility"] < 0.2  # plain hard ground: C about 0
    # the bush begins at x = 4.0: the next press is due at about x = 4.6, inside it
    assert report["outcome"] == "fell" and "bush" in report["regions_entered"]


def test_oracle_walks_round_what_would_collapse_without_probing(tmp_path):
    run = run_mission("plants-on-soft-soil", tmp_path, [TRUE_LABELS, "tree=oracle"])
    report = run.report
    assert report["outcome"] == "reached" and report["probes"] == []
    assert "bush" not in report["regions_entered"] and "deep-water" not in report["regions_entered"]
    revealed = [e for _, e in report["events"] if e.startswith("oracle: region") and " has C " in e]
    # the bush and the deep water give way (C 1); a sliver of plant labels beside the bush, on
    # the hard ground there, may read C 0 before it grows into the bush and is avoided
    assert sum(e.endswith("C 1.0") for e in revealed) >= 2
