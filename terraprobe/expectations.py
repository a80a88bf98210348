"""Checking a run's report against the mission's ``expect:`` section."""

from __future__ import annotations

from typing import Any

from terraprobe.schema import Mission


def unmet_expectations(mission: Mission, report: dict[str, Any]) -> list[str]:
    """Every expectation of ``mission.expect`` that ``report`` does not meet (empty: all met)."""
    expect = mission.expect
    unmet: list[str] = []
    if expect.outcome is not None and report["outcome"] != expect.outcome:
        unmet.append(f"outcome {report['outcome']!r} ({report['reason']}), expected {expect.outcome!r}")
    probed = {p["region"] for p in report["probes"] if p.get("valid")}
    for name in expect.probed:
        if name not in probed:
            unmet.append(f"patch {name!r} was not probed (probed: {sorted(p for p in probed if p)})")
    entered = set(report["regions_entered"])
    for name in expect.entered:
        if name not in entered:
            unmet.append(f"patch {name!r} was never entered")
    for name in expect.avoided:
        if name in entered:
            unmet.append(f"patch {name!r} was entered but should have been avoided")
    edge = mission.terrain.resolution
    for name, (low, high) in expect.collapsibility.items():
        measured = [p for p in report["probes"] if p.get("region") == name and p.get("collapsibility") is not None]
        judged = [p["collapsibility"] for p in measured if not on_edge(p, edge)]
        if not judged:
            unmet.append(f"no collapsibility measured on {name!r}" if not measured else
                         f"no collapsibility measured inside {name!r}: every press lay within {edge:g} m of its edge "
                         f"({[p['collapsibility'] for p in measured]})")
        elif not all(low <= c <= high for c in judged):
            unmet.append(f"collapsibility of {name!r} was {judged}, expected within [{low}, {high}]")
    return unmet


def on_edge(probe: dict[str, Any], edge_m: float) -> bool:
    """Whether a press lay within ``edge_m`` (m) of its patch's true border (the report's
    ``edge_m``, from the rig's ground truth). Such a press measures the border, where the tip
    (2 cm) meets the ground on either side: a pit's hard rim reads C = 0, and it says nothing
    of the patch's ground. Presses without ``edge_m`` (a rig without ground truth) count as
    inside."""
    depth = probe.get("edge_m")
    return depth is not None and depth < edge_m
