"""Mission figures: the default tree's own cost per tick, and the paper mission's real-time factor.

``tick_overhead_ms``: wall time of ``tree.tick()`` minus the time spent inside plugin calls and
map updates (perception, planning, sensing): what the tree and the behaviours' own logic cost.
``mission_rtf``: simulated seconds per wall second for the paper's simulation mission with
everything on (camera at 5 Hz, segmenter, mapping, planning, probing, rerun recording).
"""

from __future__ import annotations

import tempfile
import time

import numpy as np


def _runner(mission: str, out_dir: str | None, record: bool):
    from terraprobe.loader import load_mission
    from terraprobe.plugin_manager import load_registry
    from terraprobe.runner import MissionRunner

    registry = load_registry(autoload=False)
    loaded = load_mission(mission, [], registry)
    runner = MissionRunner(loaded, registry, out_dir=out_dir, record=record)
    runner.setup()
    return runner


def tick_overhead_ms(ticks: int = 60) -> float:
    """Median over ticks of (tree tick wall time - plugin and map time), in ms."""
    runner = _runner("plants-on-soft-soil", None, False)
    samples = []
    try:
        for _ in range(ticks):
            if runner.outcome is not None:
                break
            before = runner.services.work_time_s
            started = time.perf_counter()
            runner.tree.tick()
            elapsed = time.perf_counter() - started
            samples.append(elapsed - (runner.services.work_time_s - before))
            runner.rig.step(1.0 / runner.mission.limits.rate)
    finally:
        runner.close()
    return float(np.median(samples) * 1000.0)


def mission_rtf() -> tuple[float, str]:
    """(simulated s / wall s, outcome) for the paper's simulation mission, recording on."""
    with tempfile.TemporaryDirectory() as tmp:
        runner = _runner("plants-on-soft-soil", tmp, True)
        started = time.perf_counter()
        try:
            runner.run()
        finally:
            wall = time.perf_counter() - started
            report = runner.finish()
    return report["sim_time_s"] / wall, report["outcome"]


def run(repeats: int = 1) -> dict[str, float | str]:
    overheads = [tick_overhead_ms() for _ in range(max(1, repeats))]
    rtfs, outcome = [], ""
    for _ in range(max(1, repeats)):
        rtf, outcome = mission_rtf()
        rtfs.append(rtf)
    return {
        "tick_overhead_ms": round(float(np.median(overheads)), 4),
        "mission_rtf": round(float(np.median(rtfs)), 2),
        "mission_outcome": outcome,
    }


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run()))
