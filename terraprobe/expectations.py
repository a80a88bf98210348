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
    for name, (low, high) in expect.collapsibility.items():
        values = [p["collapsibility"] for p in report["probes"] if p.get("region") == name and p.get("collapsibility") is not None]
        if not values:
            unmet.append(f"no collapsibility measured on {name!r}")
        elif not all(low <= c <= high for c in values):
            unmet.append(f"collapsibility of {name!r} was {values}, expected within [{low}, {high}]")
    return unmet
