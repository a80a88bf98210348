"""``terraprobe bench perf``: performance figures as one JSON object.

Each benchmark module in ``terraprobe.benchmarks`` has ``run(repeats) -> dict[str, float]`` that
returns medians over repeated runs. Timings are measured here, never asserted in tests.
"""

from __future__ import annotations

import importlib
import os
import platform
import time
from collections.abc import Callable

#: name -> module of ``terraprobe.benchmarks``; figures each gives.
PERF_SUITES: dict[str, str] = {
    "terrain": "terraprobe.benchmarks.terrain_perf",
    "plan": "terraprobe.benchmarks.plan_perf",
    "segment": "terraprobe.benchmarks.segment_perf",
    "sim": "terraprobe.benchmarks.sim_perf",
    "mission": "terraprobe.benchmarks.mission_perf",
    "batch": "terraprobe.benchmarks.batch_perf",
}


def perf(
    only: list[str] | None = None,
    repeats: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, object]:
    """Run the perf suites (all, or those named in ``only``) and gather their figures."""
    result: dict[str, object] = {
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    skipped: dict[str, str] = {}
    for suite, module_name in PERF_SUITES.items():
        if only and suite not in only:
            continue
        if progress:
            progress(f"bench {suite} ...")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            skipped[suite] = f"not available: {exc}"
            continue
        started = time.perf_counter()
        try:
            figures = module.run(repeats) if repeats else module.run()
        except Exception as exc:  # a failing suite must not hide the others' figures
            skipped[suite] = f"{type(exc).__name__}: {exc}"
            continue
        result.update(figures)
        result[f"bench_{suite}_wall_s"] = round(time.perf_counter() - started, 2)
    if skipped:
        result["skipped"] = skipped
    return result
