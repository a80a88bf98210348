"""Batch figures: the same small batch on one local worker and on two.

``bench_batch_1_s`` / ``bench_batch_2_s``: wall seconds of a batch of six short generated `paper`
scenarios (6 to 8 m courses, seed 0) under the default policy, on a pool of one and of two
worker processes; ``bench_batch_speedup_2``: their ratio (the goal is >= 1.8 on two free cores).
Runs are independent processes, so the ratio measures what the pool loses to starting and
joining them and to runs of unequal length at the end of the batch. Medians of ``repeats`` (1).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

N_SCENARIOS = 6
SIZES = (6.0, 8.0)


def _batch_seconds(root: Path, workers: int, out: Path) -> float:
    from terraprobe.benchmarks import batch

    specs = batch.specs_for(root, ["default"], None)
    started = time.perf_counter()
    batch.run_batch(specs, out, workers=workers, progress=False)
    return time.perf_counter() - started


def run(repeats: int = 1) -> dict[str, float]:
    from terraprobe.benchmarks import scenarios

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "scenarios"
        scenarios.write(scenarios.generate(N_SCENARIOS, 0, "paper", sizes=SIZES), root)
        one, two = [], []
        for k in range(repeats):
            one.append(_batch_seconds(root, 1, Path(tmp) / f"one-{k}"))
            two.append(_batch_seconds(root, 2, Path(tmp) / f"two-{k}"))
    t1, t2 = statistics.median(one), statistics.median(two)
    return {"bench_batch_1_s": round(t1, 2), "bench_batch_2_s": round(t2, 2), "bench_batch_speedup_2": round(t1 / t2, 3)}
