"""Path-planning timing: corner to corner on 400 x 400 and 1000 x 1000 cell costmaps at 0.05 m.

Maps (seeded, the same every run): free ground at cost 1, semi-traversable patches at cost 1.5-5,
random lethal blocks (0.15-1.5 m on a side), and three lethal walls across the map, each with one
1 m gap (the gaps are kept clear), so the path must weave. Start and goal are the centres of the
two opposite corner cells. Each figure is the median wall time (ms) of ``repeats`` calls of
``plan()`` on one planner instance built with ``cache: false`` (every call recomputes all edge
weights: the figure a changed costmap pays), after one warm-up call that builds the cached graph
structure. ``*_warm_ms`` repeats a call on an unchanged costmap with the default ``cache: true``
(weights reused: what an unchanged map costs on replanning).

Run: ``.venv/bin/python -m terraprobe.benchmarks.plan_perf`` (prints the JSON figures).
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

from terraprobe.plugins.planners import AStarPlanner, DijkstraPlanner, GridPlannerParams
from terraprobe.terrain import Costmap, GridGeometry

RESOLUTION = 0.05  # m


def benchmark_costmap(n: int, seed: int = 0) -> Costmap:
    """The ``n`` x ``n`` benchmark map (0.05 m cells, origin (0, 0))."""
    rng = np.random.default_rng(seed)
    cost = np.ones((n, n), dtype=np.float32)
    for _ in range(n // 16):  # semi-traversable patches
        i, j = rng.integers(0, n, 2)
        s = int(rng.integers(10, max(11, n // 8)))
        cost[i : i + s, j : j + s] = np.float32(1.5 + 3.5 * rng.random())
    for _ in range(n // 8):  # lethal blocks
        i, j = rng.integers(0, n, 2)
        s = int(rng.integers(3, max(4, n // 30)))
        cost[i : i + s, j : j + s] = np.inf
    gap = int(round(1.0 / RESOLUTION))
    for k, frac in enumerate((0.25, 0.5, 0.75)):  # walls across x, alternating gaps
        w = int(frac * n)
        g0 = int(n * (0.8 if k % 2 == 0 else 0.1))
        cost[w : w + 4, :] = np.inf
        cost[w - 10 : w + 14, g0 : g0 + gap] = 1.0
    cost[:5, :5] = 1.0
    cost[-5:, -5:] = 1.0
    lethal = ~np.isfinite(cost)
    z = np.zeros((n, n), dtype=bool)
    return Costmap(GridGeometry((0.0, 0.0), RESOLUTION, (n, n)), cost, lethal, z, z.copy())


def _time(planner, costmap: Costmap, repeats: int) -> tuple[float, dict]:
    n = costmap.geometry.shape[0]
    start = (0.5 * RESOLUTION, 0.5 * RESOLUTION)
    goal = ((n - 0.5) * RESOLUTION, (n - 0.5) * RESOLUTION)
    path = planner.plan(costmap, start, goal)  # warm-up: graph structure, buffers
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        path = planner.plan(costmap, start, goal)
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), path.meta


def run(repeats: int = 5) -> dict[str, float]:
    """Median ms of one corner-to-corner plan on 400 x 400 and 1000 x 1000 maps (see module doc)."""
    out: dict[str, float] = {}
    for n in (400, 1000):
        cm = benchmark_costmap(n)
        for label, cls in (("", DijkstraPlanner), ("_astar", AStarPlanner)):
            ms, meta = _time(cls(GridPlannerParams(cache=False)), cm, repeats)
            out[f"plan_{n}{label}_ms"] = round(ms, 2)
            out[f"plan_{n}{label}_expanded"] = float(meta["expanded"])
            warm, _ = _time(cls(GridPlannerParams(cache=True)), cm, repeats)
            out[f"plan_{n}{label}_warm_ms"] = round(warm, 2)
        out[f"plan_{n}_cost"] = round(float(meta["graph_cost"]), 4)
    return out


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
