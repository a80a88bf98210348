"""Mission figures: the default tree's own cost per tick, and the paper mission's real-time factor.

``tick_overhead_ms``: what the tree and the behaviours' own logic cost per tick, without
perception: along the paper mission's first ``ticks`` ticks, after each live tick the tree is
ticked twice more at the same state (the rig not stepped) with ``perceive`` standing in as
SUCCESS (no new frame); wall time minus the time inside plugin calls and map updates
(``services.calls.work_time_s``: planning, sensing, costmap and safety-layer updates), median of those
ticks. ``tick_overhead_live_ms``: the same subtraction on the live ticks themselves, where
rendering, mapping and physics run between and inside them and leave the CPU caches cold (a
trivial ten-node py_trees tree costs several times as much right after such work as warm).
``mission_rtf``: simulated seconds per wall second for the paper's simulation mission with
everything on (camera at 5 Hz rendered by the rig's camera processes, mapping, planning,
probing, rerun recording) and the true labels (:data:`TRUE_LABELS`: the figure without the
network's cost, comparable with earlier rounds), median of ``repeats`` runs (3);
``mission_rtf_learned`` the mission as it ships, with the learned segmenter
(``plugins.segmenter.use=learned``), which segments, and so maps, at the paper's 2 Hz (its
``rate_hz``) beside the 5 Hz camera and tree; ``mission_rtf_learned_5hz`` the same with every
5 Hz frame segmented and mapped (:data:`LEARNED_5HZ`). The tick overheads, which leave perception out, run with the true labels too.
"""

from __future__ import annotations

import tempfile
import time

import numpy as np
import py_trees


#: The true labels in place of the segmenter the mission names (``terraprobe.testing.TRUE_LABELS``).
TRUE_LABELS: tuple[str, ...] = ("plugins.segmenter.use=oracle",)
#: The learned segmenter as it ships (2 Hz).
LEARNED: tuple[str, ...] = ("plugins.segmenter.use=learned",)
#: The learned segmenter taking every frame of the 5 Hz camera.
LEARNED_5HZ: tuple[str, ...] = (*LEARNED, "plugins.segmenter.with.rate_hz=null")


def _runner(mission: str, out_dir: str | None, record: bool, overrides: tuple[str, ...] = ()):
    from terraprobe.loader import load_mission
    from terraprobe.plugin_manager import load_registry
    from terraprobe.runner import MissionRunner

    registry = load_registry(autoload=False)
    loaded = load_mission(mission, list(overrides), registry)
    runner = MissionRunner(loaded, registry, out_dir=out_dir, record=record)
    runner.setup()
    return runner


def _own_time(runner) -> float:
    """Seconds of one ``tree.tick()`` outside plugin calls and map updates."""
    before = runner.services.calls.work_time_s
    started = time.perf_counter()
    runner.tree.tick()
    return time.perf_counter() - started - (runner.services.calls.work_time_s - before)


def tick_overheads_ms(ticks: int = 60, repeats: int = 2) -> tuple[float, float]:
    """(without perception, live): medians in ms, see the module docstring."""
    runner = _runner("plants-on-soft-soil", None, False, TRUE_LABELS)
    perceive = [n for n in runner.tree.root.iterate() if n.name == "perceive"]
    live, steady = [], []
    try:
        for _ in range(ticks):
            if runner.outcome is not None:
                break
            live.append(_own_time(runner))
            own = [node.update for node in perceive]  # the runner's checked update
            for node in perceive:
                node.update = lambda: py_trees.common.Status.SUCCESS
            try:
                steady.extend(_own_time(runner) for _ in range(repeats))
            finally:
                for node, update in zip(perceive, own):
                    node.update = update  # back to perceive's own update
            runner.rig.step(runner.mission.limits.period)
    finally:
        runner.close()
    return float(np.median(steady) * 1000.0), float(np.median(live) * 1000.0)


def mission_rtf(overrides: tuple[str, ...] = ()) -> tuple[float, str]:
    """(simulated s / wall s, outcome) for the paper's simulation mission, recording on, with
    ``overrides`` (``--set`` strings) applied."""
    with tempfile.TemporaryDirectory() as tmp:
        runner = _runner("plants-on-soft-soil", tmp, True, overrides)
        started = time.perf_counter()
        try:
            runner.run()
        finally:
            wall = time.perf_counter() - started
            report = runner.finish()
    return report["sim_time_s"] / wall, report["outcome"]


def run(repeats: int = 3) -> dict[str, float | str]:
    runs = [tick_overheads_ms() for _ in range(max(1, repeats))]
    rtfs, learned, every, outcome, learned_outcome, every_outcome = [], [], [], "", "", ""
    for _ in range(max(1, repeats)):  # alternating, so all see the same machine load
        rtf, outcome = mission_rtf(TRUE_LABELS)
        rtfs.append(rtf)
        rtf, learned_outcome = mission_rtf(LEARNED)
        learned.append(rtf)
        rtf, every_outcome = mission_rtf(LEARNED_5HZ)
        every.append(rtf)
    return {
        "tick_overhead_ms": round(float(np.median([r[0] for r in runs])), 4),
        "tick_overhead_live_ms": round(float(np.median([r[1] for r in runs])), 4),
        "mission_rtf": round(float(np.median(rtfs)), 2),
        "mission_outcome": outcome,
        "mission_rtf_learned": round(float(np.median(learned)), 2),
        "mission_outcome_learned": learned_outcome,
        "mission_rtf_learned_5hz": round(float(np.median(every)), 2),
        "mission_outcome_learned_5hz": every_outcome,
    }


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run()))
