"""Benchmark metrics against values worked out by hand."""

from __future__ import annotations

import json

import pytest

from terraprobe.benchmarks import metrics as M


def row(outcome="reached", path=10.0, oracle=10.0, **kw):
    base = {"scenario": "s000", "policy": "default", "seed": 1, "outcome": outcome, "expected": "reached",
            "falls": 0, "entered_lethal": [], "path_m": path, "oracle_path_m": oracle, "probes": 0,
            "regions_met": 0, "probe_time_s": 0.0, "mission_time_s": 30.0, "safety_violations": 0,
            "wall_time_s": 5.0, "reason": "", "error": None}
    base.update(kw)
    return base


def test_wilson_intervals_match_the_textbook():
    # z = 1.96: 0 of 10 -> [0, 0.2775]; 5 of 10 -> [0.2366, 0.7634]; 10 of 10 -> [0.7225, 1]
    assert M.wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert M.wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert M.wilson(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert M.wilson(0, 0) == (0.0, 1.0)


def test_spl_is_habitats():
    rows = [row(path=12.5), row(outcome="fell", path=3.0), row(path=9.0)]
    # 10 / 12.5 = 0.8; a failure 0; a walk shorter than the oracle's path counts 1
    assert [M.spl_term(r) for r in rows] == pytest.approx([0.8, 0.0, 1.0])
    assert M.policy_summary(rows, seed=0)["spl"] == pytest.approx(0.6)


def test_rates_probes_per_region_and_intervals():
    rows = [
        row(probes=2, regions_met=1, probe_time_s=8.0),
        row(outcome="fell", falls=1, entered_lethal=["plants-1"], regions_met=1),
        row(outcome="no_path", probes=1, regions_met=2, probe_time_s=4.0),
        row(outcome="no_path", expected="no_path", oracle=None, probes=1, regions_met=1),
    ]
    s = M.policy_summary(rows, seed=0)
    assert s["runs"] == 4
    assert s["success_rate"] == 0.5  # the first, and the unsolvable scene's no_path
    assert s["fall_rate"] == 0.25 and s["lethal_entry_rate"] == 0.25
    assert s["no_path_rate"] == pytest.approx(1 / 3, abs=1e-4)  # over the three solvable runs
    assert s["probes_per_region"] == pytest.approx(4 / 5)
    assert s["probe_time_s"] == 3.0
    assert s["ci95"]["fall_rate"] == pytest.approx(list(M.wilson(1, 4)), abs=1e-4)
    lo, hi = s["ci95"]["probe_time_s"]
    assert 0.0 <= lo <= 3.0 <= hi <= 8.0


def test_bootstrap_is_seeded():
    values = [1.0, 2.0, 5.0, 7.0, 11.0]
    assert M.bootstrap_mean(values, 3) == M.bootstrap_mean(values, 3)
    lo, hi = M.bootstrap_mean(values, 3)
    assert min(values) <= lo < sum(values) / 5 < hi <= max(values)


def test_outputs_follow_the_results_schema(tmp_path):
    rows = [row(), row(policy="vision-only", outcome="fell", falls=1, reason="trunk dropped to 0.22 m")]
    results = M.summarize(rows, 42, "paper", 1, ["default", "vision-only"], tmp_path / "runs")
    paths = M.write_outputs(results, tmp_path)
    data = json.loads(paths["json"].read_text())
    assert data["seed"] == 42 and data["family"] == "paper" and data["scenarios"] == 1
    for name in ("runs", "success_rate", "fall_rate", "lethal_entry_rate", "timeout_rate", "no_path_rate", "spl",
                 "probes_per_region", "probe_time_s", "mission_time_s", "wall_time_s", "ci95"):
        assert name in data["policies"]["default"]
    for name in ("scenario", "policy", "seed", "outcome", "falls", "entered_lethal", "path_m", "oracle_path_m",
                 "probes", "wall_time_s", "error"):
        assert name in data["runs"][0]
    assert data["failures"]["vision-only"][0]["cause"] == "trunk dropped to # m"
    assert data["failures"]["vision-only"][0]["map"].endswith("s000-vision-only/map.png")
    assert paths["csv"].read_text().splitlines()[0].startswith("scenario,policy,seed,outcome")
    assert paths["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "vision-only" in M.table(results)
