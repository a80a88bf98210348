"""``terraprobe bench generate`` and ``terraprobe bench missions --generate``: scenarios, a batch
of runs under each policy, and the results (docs/benchmark.md)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from terraprobe.benchmarks import batch, metrics, scenarios
from terraprobe.benchmarks.policies import POLICIES


def parse_sizes(text: str) -> tuple[float, float]:
    """``"10,60"`` -> (10.0, 60.0); ``"20"`` -> (20.0, 20.0)."""
    parts = [float(p) for p in text.split(",") if p.strip()]
    if len(parts) not in (1, 2):
        raise ValueError(f"--sizes takes MIN,MAX (m), found {text!r}")
    return (parts[0], parts[-1])


def parse_policies(text: str | None) -> list[str]:
    names = list(POLICIES) if not text else [p.strip() for p in text.split(",") if p.strip()]
    unknown = [n for n in names if n not in POLICIES]
    if unknown:
        raise ValueError(f"unknown policy {unknown[0]!r}; expected some of {', '.join(POLICIES)}")
    return names


def generate_to(out: str | Path, n: int, seed: int, family: str, sizes: tuple[float, float], segmenter: str) -> list[Path]:
    """Write ``n`` scenarios to ``out`` (also ``out/scenarios.json``); return the mission files."""
    return scenarios.write(scenarios.generate(n, seed, family, sizes, segmenter), out)


def cmd_generate(args: Any) -> int:
    paths = generate_to(args.out, args.n, args.seed, args.family, parse_sizes(args.sizes), args.segmenter)
    print(f"{len(paths)} {args.family} scenarios (seed {args.seed}) -> {args.out}")
    return 0


def cmd_missions_generated(args: Any) -> int:
    out = Path(args.out)
    policies = parse_policies(args.policies)
    scenario_dir = out / "scenarios"
    generate_to(scenario_dir, args.generate, args.seed, args.family, parse_sizes(args.sizes), args.segmenter)
    specs = batch.specs_for(scenario_dir, policies, out / "runs", args.wall_limit)
    count = args.generate
    if args.report_only:  # the rows so far, over the scenarios every policy has finished
        wanted = {s.key for s in specs}
        rows = [r for r in batch.ResultStore(out, resume=True).rows if (r["scenario"], r["policy"], int(r["seed"])) in wanted]
        complete = {sc for sc in {r["scenario"] for r in rows} if {r["policy"] for r in rows if r["scenario"] == sc} >= set(policies)}
        rows = [r for r in rows if r["scenario"] in complete]
        count = len(complete)
    else:
        rows = batch.run_batch(specs, out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                               progress=not args.json)
    results = metrics.summarize(rows, args.seed, args.family, count, policies, out / "runs")
    paths = metrics.write_outputs(results, out)
    if args.json:
        import json

        print(json.dumps({k: v for k, v in results.items() if k != "runs"}, indent=1))
    else:
        print(metrics.table(results))
        for name, failed in results["failures"].items():
            if not failed:
                continue
            print(f"\n{name}: {len(failed)} runs failed or entered lethal ground, by cause")
            groups: dict[tuple[str, str], list[dict]] = {}
            for f in failed:
                groups.setdefault((f["outcome"], f["cause"]), []).append(f)
            for (outcome, cause), runs in sorted(groups.items(), key=lambda kv: -len(kv[1])):
                where = ", ".join(f"{r['scenario']}" + (f" (entered {'+'.join(r['entered_lethal'])})" if r["entered_lethal"] else "")
                                  for r in runs[:8])
                more = f", ... {len(runs) - 8} more" if len(runs) > 8 else ""
                print(f"  {len(runs):3d} x {outcome}: {cause[:80]}\n        {where}{more}")
        print("\n" + "  ".join(f"{k}: {v}" for k, v in paths.items()), file=sys.stderr)
    return 0
