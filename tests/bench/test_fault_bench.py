"""The force-fault matrix on its smallest useful slice (real pybullet physics): a sensor stuck at
120 N over the collapsible puddle, against the fault-free run."""

from __future__ import annotations

import json

import pytest

from terraprobe.benchmarks.fault_bench import FAULTS, fault_overrides, format_table, run_matrix

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_overrides_name_the_faulty_sensor():
    assert fault_overrides("none") == ()
    assert fault_overrides("default-mix") == ("plugins.force_sensor.use=faulty",)
    use, faults = fault_overrides("stuck-high")
    assert use == "plugins.force_sensor.use=faulty"
    assert json.loads(faults.split("=", 1)[1]) == FAULTS["stuck-high"]
    with pytest.raises(ValueError, match="unknown fault 'gremlin'"):
        fault_overrides("gremlin")


def test_stuck_sensor_over_collapsible_ground_is_not_believed(tmp_path):
    table = run_matrix(tmp_path, faults=["stuck-high"], grounds=["collapsible"], seeds=[0], workers=2, progress=False)
    stuck, clean = table["stuck-high"]["collapsible"], table["none"]["collapsible"]
    for cell in (stuck, clean):
        assert cell["runs"] == 1 and cell["falls"] == 0 and cell["lethal_entries"] == 0
        assert cell["outcomes"] == {"reached": 1}  # round the puddle, measured or avoided
    assert stuck["reasons"] == {"free-air": 3}  # three presses, each failing the free-air check
    assert stuck["latency"]["median"] > 0 and stuck["decision"]["median"] >= stuck["latency"]["median"]
    assert clean["latency"] is None and clean["reasons"] == {}
    report = json.loads((tmp_path / "runs" / "collapsible-stuck-high-0" / "report.json").read_text())
    assert [p["valid"] for p in report["probes"]] == [False, False, False]
    assert any("could not be probed (reads 120.0 N with the tip in free air" in e for _, e in report["events"])
    assert "| stuck-high | collapsible | 1 | 0 | 0 |" in format_table(table)
