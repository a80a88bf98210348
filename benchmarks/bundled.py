"""``terraprobe bench missions``: run missions and tabulate success, falls, probes and time."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from terraprobe.expectations import unmet_expectations
from terraprobe.report import Outcome


def run_mission(name: str, out_dir: Path, tree: str | None = None, registry=None) -> tuple[dict[str, Any], list[str]]:
    """Run one mission to its end; return its report and its unmet expectations."""
    from terraprobe.loader import load_mission
    from terraprobe.plugin_manager import load_registry
    from terraprobe.runner import MissionRunner

    registry = registry or load_registry()
    loaded = load_mission(name, [f"tree={tree}"] if tree else [], registry)
    runner = MissionRunner(loaded, registry, out_dir=out_dir)
    try:
        runner.setup()
        runner.run()
    except Exception as exc:  # one broken mission must not hide the others' results
        runner.outcome, runner.reason = Outcome.ERROR, f"{type(exc).__name__}: {exc}"
    report = runner.finish()
    unmet = unmet_expectations(loaded.mission, report) if tree is None else []
    return report, unmet


def run_missions(args) -> int:
    from terraprobe.loader import bundled_missions
    from terraprobe.plugin_manager import load_registry

    registry = load_registry()
    names = args.missions or list(bundled_missions())
    rows = []
    for name in names:
        report, unmet = run_mission(name, Path(args.out) / Path(name).stem, args.tree, registry)
        rows.append({
            "mission": report["mission"], "outcome": report["outcome"], "as_expected": not unmet,
            "falls": len(report["falls"]), "probes": len(report["probes"]),
            "sim_time_s": report["sim_time_s"], "wall_time_s": report["wall_time_s"],
            "distance_m": report["distance_m"], "unmet": unmet,
        })
        if not args.json:
            mark = "ok " if not unmet else "MISS"
            print(f"{mark} {report['mission']:<24} {report['outcome']:<8} falls {len(report['falls'])}  probes {len(report['probes'])}  "
                  f"sim {report['sim_time_s']:6.1f} s  wall {report['wall_time_s']:6.1f} s")
            for line in unmet:
                print(f"     - {line}")
    summary = {
        "missions": rows,
        "success_rate": sum(r["outcome"] == "reached" for r in rows) / max(len(rows), 1),
        "as_expected": sum(r["as_expected"] for r in rows),
        "falls": sum(r["falls"] for r in rows),
        "probes": sum(r["probes"] for r in rows),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    return 0 if all(r["as_expected"] for r in rows) else 1
