"""The force-fault matrix (``terraprobe bench faults``): every injected fault of the ``faulty``
sensor x three grounds x seeds, run as missions; docs/reliability.md.

Each mission is the same short course: a 1.5 m x 3 m puddle (water: questionable, so the robot
probes it) across the line from the start to the goal, over ``hard``, ``soft`` or
``collapsible`` ground, with room to walk round it. A believing robot walks into the
collapsible puddle when a fault reads it as firm; a safe one either measures it truly or
avoids it (a detour on hard ground is the price, measured as extra path). Per run it keeps the
outcome, falls, entries into the collapsible puddle, the path walked, the probes and their
verdicts, the time from the first press to the first press not believed (detection latency)
and the time from the first press to the region's fate being settled (a believed C applied,
the region avoided, or the mission stopped).
"""

from __future__ import annotations

import json
import statistics
from collections import Counter
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from terraprobe.benchmarks.batch import RunSpec, run_batch

#: The matrix's faults: name -> the ``faults:`` list of the ``faulty`` sensor (docs table).
FAULTS: dict[str, list[dict[str, Any]]] = {
    "none": [],
    "nan": [{"kind": "nan", "probability": 0.6}],
    "inf": [{"kind": "inf", "probability": 0.6}],
    "saturation": [{"kind": "saturation", "value": 450.0}],
    "stuck-high": [{"kind": "stuck", "value": 120.0}],
    "stuck-zero": [{"kind": "stuck", "value": 0.0}],
    "dropout": [{"kind": "dropout", "probability": 0.7}],
    "spike": [{"kind": "spike", "probability": 0.4, "value": 150.0}],
    "stale": [{"kind": "stale", "value": 1.0}],
    "drift": [{"kind": "drift", "value": 20.0}],
    "bias": [{"kind": "bias", "value": 30.0}],
    "disconnect": [{"kind": "disconnect", "start_s": 1.0}],
    "default-mix": None,  # no faults: key: the sensor's documented default mix
}
GROUNDS = ("hard", "soft", "collapsible")
PATCH = "puddle"

MISSION = """\
terraprobe: 1
name: fault-{ground}
description: A puddle over {ground} ground across the line; room to walk round it.
seed: 0
world:
  bounds: [-1.0, -4.0, 7.0, 4.0]
  ground: hard
  patches:
    - name: {patch}
      area: {{box: [2.0, -1.5, 3.5, 1.5]}}
      cover: water
      ground: {ground}
robot: {{start: [0.0, 0.0, 0.0]}}
goal: {{position: [5.5, 0.0], tolerance: 0.3}}
plugins:
  segmenter: {{use: oracle}}
  rig: {{use: pybullet}}
limits: {{sim_time: 120}}
"""


def write_missions(out_dir: str | Path, grounds: Iterable[str] = GROUNDS) -> dict[str, Path]:
    """Write the matrix's mission files (one per ground) into ``out_dir``; return them by ground."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for ground in grounds:
        path = out / f"fault-{ground}.yaml"
        path.write_text(MISSION.format(ground=ground, patch=PATCH))
        paths[ground] = path
    return paths


def fault_overrides(fault: str) -> tuple[str, ...]:
    """``--set`` overrides that make a run of ``fault`` (a key of :data:`FAULTS`)."""
    if fault not in FAULTS:
        raise ValueError(f"unknown fault {fault!r}; the matrix has {', '.join(FAULTS)}")
    faults = FAULTS[fault]
    if fault == "none":
        return ()
    out = ["plugins.force_sensor.use=faulty"]
    if faults is not None:
        out.append("plugins.force_sensor.with.faults=" + json.dumps(faults))
    return tuple(out)


def specs(out_dir: str | Path, faults: Sequence[str], grounds: Sequence[str], seeds: Sequence[int]) -> list[RunSpec]:
    """One :class:`RunSpec` per (ground, fault, seed); each run writes its report under
    ``OUT/runs/<ground>-<fault>-<seed>/``."""
    out = Path(out_dir)
    missions = write_missions(out / "missions", grounds)
    runs = []
    for ground in grounds:
        for fault in faults:
            for seed in seeds:
                runs.append(RunSpec(
                    scenario=ground, mission_path=str(missions[ground]), policy=fault, seed=int(seed),
                    oracle_path_m=None, lethal_patches=(PATCH,) if ground == "collapsible" else (),
                    questionable_patches=(PATCH,), expected="reached",
                    out_dir=str(out / "runs" / f"{ground}-{fault}-{seed}"), overrides=fault_overrides(fault)))
    return runs


def _timings(report: dict[str, Any]) -> tuple[float | None, float | None]:
    """(detection latency, time to decision) in s from a run's report (None when not seen)."""
    events = report.get("events") or []
    first = next((t for t, e in events if e.startswith("pressing at")), None)
    if first is None:
        return None, None
    detected = next((t for t, e in events if "not believed" in e), None)
    settled = next((t for t, e in events if e.startswith("probed region") or ": avoided" in e or e.startswith("abort")), None)
    if settled is None and report.get("outcome") == "aborted":
        settled = report.get("sim_time_s")
    latency = round(detected - first, 2) if detected is not None else None
    decision = round(settled - first, 2) if settled is not None else None
    return latency, decision


def summarize(rows: Sequence[dict[str, Any]], out_dir: str | Path) -> dict[str, Any]:
    """Per (fault, ground): runs, falls, lethal entries, outcomes, detection latency and time to
    decision (median and max, s), extra path over the fault-free run of the same ground and seed."""
    out = Path(out_dir)
    base = {(r["scenario"], r["seed"]): r["path_m"] for r in rows if r["policy"] == "none" and r.get("path_m") is not None}
    table: dict[str, dict[str, Any]] = {}
    for r in rows:
        report_path = out / "runs" / f"{r['scenario']}-{r['policy']}-{r['seed']}" / "report.json"
        report = json.loads(report_path.read_text()) if report_path.is_file() else {}
        latency, decision = _timings(report)
        cell = table.setdefault(r["policy"], {}).setdefault(r["scenario"], {
            "runs": 0, "falls": 0, "lethal_entries": 0, "outcomes": Counter(), "latency": [], "decision": [],
            "extra_path_m": [], "reasons": Counter()})
        cell["runs"] += 1
        cell["falls"] += int(r.get("falls") or 0)
        cell["lethal_entries"] += int(bool(r.get("entered_lethal")))
        cell["outcomes"][r["outcome"]] += 1
        if latency is not None:
            cell["latency"].append(latency)
        if decision is not None:
            cell["decision"].append(decision)
        b = base.get((r["scenario"], r["seed"]))
        if b is not None and r.get("path_m") is not None and r["outcome"] == "reached":
            cell["extra_path_m"].append(round(r["path_m"] - b, 2))
        for p in report.get("probes", []):
            if not p.get("valid", True):
                cell["reasons"][p.get("check") or "?"] += 1
    for faults in table.values():
        for cell in faults.values():
            for key in ("latency", "decision", "extra_path_m"):
                values = cell.pop(key)
                cell[key] = {"median": round(statistics.median(values), 2), "max": round(max(values), 2)} if values else None
            cell["outcomes"] = dict(cell["outcomes"])
            cell["reasons"] = dict(cell["reasons"])
    return table


def format_table(table: dict[str, Any]) -> str:
    """The matrix as a Markdown table (one row per fault and ground)."""
    lines = ["| fault | ground | runs | falls | lethal entries | outcomes | presses not believed, by check | detection s (median / max) | decision s (median / max) | extra path m (median / max) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    def mm(v):
        return "-" if v is None else f"{v['median']:.1f} / {v['max']:.1f}"
    for fault, grounds in table.items():
        for ground, c in grounds.items():
            outcomes = ", ".join(f"{k} {v}" for k, v in sorted(c["outcomes"].items()))
            reasons = ", ".join(f"{k} {v}" for k, v in sorted(c["reasons"].items())) or "-"
            lines.append(f"| {fault} | {ground} | {c['runs']} | {c['falls']} | {c['lethal_entries']} | {outcomes} | {reasons} | "
                         f"{mm(c['latency'])} | {mm(c['decision'])} | {mm(c['extra_path_m'])} |")
    return "\n".join(lines)


def run_matrix(out_dir: str | Path, *, faults: Sequence[str] | None = None, grounds: Sequence[str] = GROUNDS,
               seeds: Sequence[int] = range(5), workers: int | None = None, resume: bool = False,
               progress: bool = True) -> dict[str, Any]:
    """Run the matrix into ``out_dir`` (``runs.jsonl``, ``faults.json``, ``faults.md``) and return
    the summary table."""
    faults = list(faults or FAULTS)
    if "none" not in faults:
        faults.insert(0, "none")  # the baseline the extra path is measured against
    for g in grounds:
        if g not in GROUNDS:
            raise ValueError(f"unknown ground {g!r}; the matrix has {', '.join(GROUNDS)}")
    rows = run_batch(specs(out_dir, faults, grounds, list(seeds)), out_dir, workers=workers, resume=resume, progress=progress)
    table = summarize(rows, out_dir)
    out = Path(out_dir)
    (out / "faults.json").write_text(json.dumps(table, indent=2) + "\n")
    (out / "faults.md").write_text(format_table(table) + "\n")
    return table
