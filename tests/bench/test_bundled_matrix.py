"""``bench missions --segmenters A,B --seeds ...``: every mission under every segmenter and seed,
as a batch, checked against its ``expect:``."""

from __future__ import annotations

import json

import pytest

from terraprobe.benchmarks.bundled import matrix_specs
from terraprobe.cli import main


def test_one_run_per_mission_segmenter_and_seed(tmp_path):
    specs = matrix_specs(["shallow-water-shortcut", "hidden-pit"], ["hsv", "learned"], [0, 1, 2], tmp_path, 60.0)
    assert len(specs) == 2 * 2 * 3
    assert len({s.key for s in specs}) == 12  # (mission, segmenter, seed) names each run once
    first = specs[0]
    assert (first.scenario, first.policy, first.seed) == ("shallow-water-shortcut", "hsv", 0)
    assert first.overrides == ("plugins.segmenter.use=hsv",)
    assert first.out_dir == str(tmp_path / "runs" / "shallow-water-shortcut-hsv-0")


@pytest.mark.sim
@pytest.mark.slow
def test_the_matrix_runs_and_checks_expectations(tmp_path, capsys):
    assert main(["bench", "missions", "shallow-water-shortcut", "--segmenters", "oracle", "--seeds", "3",
                 "--workers", "1", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "matrix.json").read_text())
    assert summary["runs"] == summary["as_expected"] == 1 and summary["falls"] == 0
    (row,) = summary["missions"]
    assert (row["scenario"], row["policy"], row["seed"], row["outcome"]) == ("shallow-water-shortcut", "oracle", 3, "reached")
    report = json.loads((tmp_path / "runs" / "shallow-water-shortcut-oracle-3" / "report.json").read_text())
    assert report["seed"] == 3 and report["outcome"] == "reached"
    assert "1/1 as expected" in capsys.readouterr().out
    # an existing batch is not overwritten without --resume
    assert main(["bench", "missions", "shallow-water-shortcut", "--segmenters", "oracle", "--out", str(tmp_path)]) == 2
