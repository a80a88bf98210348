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


def matrix_specs(names: list[str], segmenters: list[str], seeds: list[int], out_dir: Path,
                 wall_limit_s: float) -> list:
    """One batch run per (mission, segmenter, seed): the mission file with
    ``plugins.segmenter.use`` and ``seed`` set, named ``<mission>``, policy ``<segmenter>``."""
    from terraprobe.benchmarks.batch import RunSpec
    from terraprobe.loader import find_mission

    specs = []
    for name in names:
        path = str(find_mission(name))
        stem = Path(path).stem
        for seg in segmenters:
            for seed in seeds:
                specs.append(RunSpec(scenario=stem, mission_path=path, policy=seg, seed=seed, oracle_path_m=None,
                                     expected="", out_dir=str(out_dir / "runs" / f"{stem}-{seg}-{seed}"),
                                     wall_limit_s=wall_limit_s, overrides=(f"plugins.segmenter.use={seg}",)))
    return specs


def run_matrix(args, names: list[str]) -> int:
    """``bench missions --segmenters A,B --seeds 0,1,2``: every mission under every segmenter
    and seed, against its ``expect:`` (a batch: ``--workers``, ``--resume``, runs.jsonl)."""
    from terraprobe.benchmarks.batch import run_batch

    segmenters = [s.strip() for s in args.segmenters.split(",") if s.strip()]
    seeds = [int(s) for s in (args.seeds or "0").split(",") if s.strip()]
    out = Path(args.out)
    specs = matrix_specs(names, segmenters, seeds, out, args.wall_limit)
    rows = run_batch(specs, out, workers=args.workers, resume=args.resume, progress=not args.json)
    rows.sort(key=lambda r: (r["scenario"], r["policy"], int(r["seed"])))
    met = [r for r in rows if r["outcome"] != "error" and not r.get("unmet")]
    summary = {
        "runs": len(rows), "as_expected": len(met), "falls": sum(r["falls"] for r in rows),
        "safety_violations": sum(r["safety_violations"] for r in rows),
        "errors": sum(r["outcome"] == "error" for r in rows),
        "missions": [{k: r.get(k) for k in ("scenario", "policy", "seed", "outcome", "falls", "safety_violations",
                                            "probes", "mission_time_s", "unmet", "reason")} for r in rows],
    }
    (out / "matrix.json").write_text(json.dumps(summary, indent=1))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for r in rows:
            unmet = r.get("unmet") or ([r["reason"]] if r["outcome"] == "error" else [])
            mark = "ok " if not unmet else "MISS"
            print(f"{mark} {r['scenario']:<24} {r['policy']:<8} seed {int(r['seed']):<3} {r['outcome']:<8} falls {r['falls']}  "
                  f"violations {r['safety_violations']}  probes {r['probes']}  sim {r['mission_time_s']:6.1f} s")
            for line in unmet:
                print(f"     - {line}")
        print(f"\n{len(met)}/{len(rows)} as expected, {summary['falls']} falls, {summary['safety_violations']} safety violations"
              f" -> {out / 'matrix.json'}")
    return 0 if len(met) == len(rows) else 1


def run_missions(args) -> int:
    from terraprobe.loader import bundled_missions
    from terraprobe.plugin_manager import load_registry

    names = args.missions or list(bundled_missions())
    if getattr(args, "segmenters", None):
        return run_matrix(args, names)
    registry = load_registry()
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
