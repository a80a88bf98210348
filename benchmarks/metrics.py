"""The mission benchmark's metrics per policy, their 95 % intervals, and its outputs.

Per policy, over its runs (docs/benchmark.md defines each):

* ``success_rate``: the run ended as its scenario expects (``reached``; ``no_path`` where no
  safe way exists); ``fall_rate``; ``lethal_entry_rate`` (the robot entered a collapsible or pit
  patch); ``timeout_rate``; ``stuck_rate``; ``error_rate``; ``no_path_rate`` (``no_path`` on
  solvable scenes, over the solvable runs);
* ``spl``: Habitat's success weighted by path length, ``S * l / max(l, p)`` with ``l`` the
  oracle path (scenario truth) and ``p`` the path walked, over the solvable runs;
* ``probes_per_region``: probes over questionable patches met (the sums over the runs);
* ``probe_time_s``, ``mission_time_s``, ``wall_time_s``: means over the runs.

Rates get Wilson score intervals; means and SPL a percentile bootstrap (2000 resamples, seeded
by the batch seed, so the same rows give the same intervals).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

Z95 = 1.959963984540054  # the 97.5 % quantile of the standard normal
BOOTSTRAP_RESAMPLES = 2000
RATES = ("success_rate", "fall_rate", "lethal_entry_rate", "timeout_rate", "stuck_rate", "error_rate", "no_path_rate")
CSV_COLUMNS = ("scenario", "policy", "seed", "outcome", "expected", "falls", "entered_lethal", "path_m",
               "oracle_path_m", "probes", "regions_met", "probe_time_s", "mission_time_s",
               "safety_violations", "wall_time_s", "reason", "error")


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion (both ends in [0, 1]); (0, 1) when n is 0."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def bootstrap_mean(values: Sequence[float], seed: int, resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[float, float]:
    """Percentile bootstrap 95 % interval of the mean; (nan, nan) for no values."""
    v = np.asarray(values, dtype=float)
    if len(v) == 0:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, len(v), size=(resamples, len(v)))].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return (float(lo), float(hi))


def spl_term(row: dict[str, Any]) -> float:
    """One run's SPL term: ``S * l / max(l, p)`` (0 for a failed run)."""
    l, p = row["oracle_path_m"], row["path_m"]
    if row["outcome"] != "reached" or l is None:
        return 0.0
    return float(l) / max(float(l), float(p), 1e-9)


def succeeded(row: dict[str, Any]) -> bool:
    return row["outcome"] == row.get("expected", "reached")


def policy_summary(rows: Sequence[dict[str, Any]], seed: int) -> dict[str, Any]:
    """The metrics of one policy's rows (results.json's ``policies[NAME]``)."""
    n = len(rows)
    solvable = [r for r in rows if r["oracle_path_m"] is not None]
    counts = {
        "success_rate": (sum(succeeded(r) for r in rows), n),
        "fall_rate": (sum(r["falls"] > 0 or r["outcome"] == "fell" for r in rows), n),
        "lethal_entry_rate": (sum(bool(r["entered_lethal"]) for r in rows), n),
        "timeout_rate": (sum(r["outcome"] == "timeout" for r in rows), n),
        "stuck_rate": (sum(r["outcome"] == "stuck" for r in rows), n),
        "error_rate": (sum(r["outcome"] in ("error", "aborted") for r in rows), n),
        "no_path_rate": (sum(r["outcome"] == "no_path" for r in solvable), len(solvable)),
    }
    out: dict[str, Any] = {"runs": n}
    ci: dict[str, list[float]] = {}
    for name, (k, m) in counts.items():
        out[name] = round(k / m, 4) if m else None
        ci[name] = [round(v, 4) for v in wilson(k, m)]
    spl = [spl_term(r) for r in solvable]
    out["spl"] = round(float(np.mean(spl)), 4) if spl else None
    ci["spl"] = [round(v, 4) for v in bootstrap_mean(spl, seed)] if spl else [None, None]
    met = sum(r["regions_met"] for r in rows)
    out["probes_per_region"] = round(sum(r["probes"] for r in rows) / met, 3) if met else None
    for name in ("probe_time_s", "mission_time_s", "wall_time_s"):
        values = [float(r[name]) for r in rows]
        out[name] = round(float(np.mean(values)), 2) if values else None
        ci[name] = [round(v, 2) for v in bootstrap_mean(values, seed)] if values else [None, None]
    out["safety_violation_runs"] = sum(r["safety_violations"] > 0 for r in rows)
    out["ci95"] = ci
    return out


def failures(rows: Sequence[dict[str, Any]], runs_dir: str | Path | None) -> list[dict[str, Any]]:
    """Every run that did not succeed, grouped by outcome then by reason, with its map.png."""
    bad = [r for r in rows if not succeeded(r) or r["falls"] or r["entered_lethal"]]
    bad.sort(key=lambda r: (r["outcome"], _cause(r["reason"]), r["scenario"]))
    out = []
    for r in bad:
        item = {k: r[k] for k in ("scenario", "policy", "seed", "outcome", "reason", "entered_lethal", "path_m")}
        item["cause"] = _cause(r["reason"])
        if runs_dir is not None:
            item["map"] = str(Path(runs_dir) / f"{r['scenario']}-{r['policy']}" / "map.png")
        out.append(item)
    return out


def _cause(reason: str) -> str:
    """A reason without its numbers: runs that failed the same way share it."""
    import re

    return re.sub(r"-?\d+(\.\d+)?", "#", reason or "")[:120]


def summarize(rows: Sequence[dict[str, Any]], seed: int, family: str, scenarios: int,
              policies: Sequence[str], runs_dir: str | Path | None = None) -> dict[str, Any]:
    """results.json's content (DESIGN section 8)."""
    by_policy = {p: [r for r in rows if r["policy"] == p] for p in policies}
    ordered = sorted(rows, key=lambda r: (r["scenario"], list(policies).index(r["policy"]) if r["policy"] in policies else 99))
    return {
        "seed": seed, "family": family, "scenarios": scenarios,
        "policies": {p: policy_summary(rs, seed) for p, rs in by_policy.items()},
        "failures": {p: failures(rs, runs_dir) for p, rs in by_policy.items()},
        "runs": [{k: r.get(k) for k in CSV_COLUMNS} for r in ordered],
    }


def table(results: dict[str, Any]) -> str:
    """The terminal table: one line a policy, rates as percentages with their intervals."""
    def pct(p: dict[str, Any], key: str) -> str:
        v, (lo, hi) = p[key], p["ci95"][key]
        return "-" if v is None else f"{100 * v:5.1f} [{100 * lo:4.1f}-{100 * hi:5.1f}]"

    head = f"{'policy':<14} {'runs':>4}  {'success %':<19} {'falls %':<19} {'lethal %':<19} {'timeout %':<19} {'no_path %':<19} {'SPL':>5}  {'probes/reg':>10} {'probe s':>7} {'mission s':>9} {'wall s':>6}"
    lines = [f"family {results['family']}, {results['scenarios']} scenarios, seed {results['seed']}", head, "-" * len(head)]
    for name, p in results["policies"].items():
        spl = "-" if p["spl"] is None else f"{p['spl']:.3f}"
        ppr = "-" if p["probes_per_region"] is None else f"{p['probes_per_region']:.2f}"
        lines.append(f"{name:<14} {p['runs']:>4}  {pct(p, 'success_rate'):<19} {pct(p, 'fall_rate'):<19} {pct(p, 'lethal_entry_rate'):<19} "
                     f"{pct(p, 'timeout_rate'):<19} {pct(p, 'no_path_rate'):<19} {spl:>5}  {ppr:>10} {p['probe_time_s'] or 0:7.1f} "
                     f"{p['mission_time_s'] or 0:9.1f} {p['wall_time_s'] or 0:6.1f}")
    return "\n".join(lines)


def write_outputs(results: dict[str, Any], out_dir: str | Path) -> dict[str, Path]:
    """results.json, runs.csv and (with matplotlib) results.png in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "results.json", "csv": out / "runs.csv"}
    paths["json"].write_text(json.dumps(results, indent=1) + "\n")
    with paths["csv"].open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        for r in results["runs"]:
            writer.writerow({k: (";".join(v) if isinstance(v, list) else ("" if v is None else v)) for k, v in r.items()})
    try:
        paths["png"] = plot(results, out / "results.png")
    except ImportError:
        pass  # matplotlib is in the bench extra
    return paths


def plot(results: dict[str, Any], path: str | Path) -> Path:
    """Success, fall and lethal-entry rates and SPL per policy, with 95 % intervals as error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(results["policies"])
    panels = (("success_rate", "success"), ("fall_rate", "falls"), ("lethal_entry_rate", "entered lethal ground"), ("spl", "SPL"))
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.4), sharey=True)
    x = np.arange(len(names))
    colours = plt.get_cmap("tab10")(np.arange(len(names)) % 10)
    for ax, (key, title) in zip(axes, panels):
        vals = np.array([np.nan if results["policies"][n][key] is None else results["policies"][n][key] for n in names], dtype=float)
        ci = np.array([[np.nan if v is None else v for v in results["policies"][n]["ci95"][key]] for n in names], dtype=float)
        err = np.abs(np.stack([vals - ci[:, 0], ci[:, 1] - vals]))
        bars = ax.bar(x, np.nan_to_num(vals), color=colours, yerr=np.nan_to_num(err), capsize=3, edgecolor="black", linewidth=0.5)
        ax.bar_label(bars, labels=["-" if np.isnan(v) else f"{v:.2f}" for v in vals], fontsize=7, padding=2)
        ax.set_title(title, fontsize=10)
        ax.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("rate (95 % CI)")
    fig.suptitle(f"{results['scenarios']} generated '{results['family']}' scenarios (seed {results['seed']})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return Path(path)
