"""Optimal grid path planners: ``dijkstra`` (the paper's) and ``astar``.

Both search the 8-connected graph of :mod:`terraprobe.plugins.planners.grid_graph` with
``scipy.sparse.csgraph.dijkstra`` (compiled); A* is Dijkstra on reduced weights
``w + h(v) - h(u)`` with ``h`` = octile distance x the smallest cell cost (admissible and
consistent: no 8-connected path is shorter than the octile distance, and every cell costs at least
that much per metre), so it returns the same optimal cost while expanding fewer nodes.

Early exit: csgraph cannot stop at a target, but it stops at a distance ``limit``. A cheap upper
bound on the optimal cost (the straight Bresenham line when it is free, and a path found on a
coarse max-pooled grid, see :func:`coarse_upper_bound`) becomes that limit, so Dijkstra explores
only nodes no farther than the bound and A* only nodes with ``g + h`` below it.

Costs are in metre-equivalents: step length (m) x mean per-metre cost of the two cells.

The costmap's grid may change between calls (a growing map, :mod:`terraprobe.terrain.growth`):
every call reads its geometry afresh, and the weight cache is keyed by the grid's shape and origin.
Start and goal must lie on the grid (the ``plan-path`` behaviour hands a far goal's nearest point
on the map instead).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.errors import GoalBlockedError, NoPathError, StartBlockedError
from terraprobe.plugins.planners import grid_graph as gg
from terraprobe.plugins.planners.simplify import simplify_path
from terraprobe.plugins_api import PathPlanner, PluginContext, as_params
from terraprobe.terrain.costmap import Costmap
from terraprobe.types import Path


class GridPlannerParams(BaseModel):
    """``with:`` parameters of the ``dijkstra`` and ``astar`` planners."""

    model_config = ConfigDict(extra="forbid")

    allow_unknown: bool = True
    """Route through unobserved cells (at the costmap's cost); False treats them as lethal."""
    allow_questionable: bool = True
    """Route through questionable regions of unknown collapsibility; False treats them as lethal."""
    simplify: bool = False
    """Shortcut the cell path with straight segments that cross no lethal cell and cost no more."""
    coarse_factor: int = Field(default=5, ge=0, le=15)
    """Block size (cells, odd, >= 3) of the coarse search that bounds the cost for early exit;
    0 disables it."""
    cache: bool = True
    """Keep the last edge weights and update only the box of cells whose cost changed."""


class GridPlanner(PathPlanner):
    """Shared machinery; subclasses set :attr:`heuristic`."""

    Params: ClassVar[type[BaseModel]] = GridPlannerParams
    name: ClassVar[str] = "grid"
    heuristic: ClassVar[bool] = False
    #: Grids with fewer cells than this skip the coarse bound (the full search is already cheap).
    coarse_min_cells: ClassVar[int] = 40_000

    def __init__(self, params: GridPlannerParams | dict | None = None, context: PluginContext | None = None):
        self.params = as_params(GridPlannerParams, params)
        self._cache: dict | None = None
        self._buffers: tuple[np.ndarray, np.ndarray] | None = None  # reused weight buffers

    # ------------------------------------------------------------------------------------------
    def plan(self, costmap: Costmap, start: tuple[float, float], goal: tuple[float, float]) -> Path:
        geo = costmap.geometry
        res = float(geo.resolution)
        cost = self._effective_cost(costmap)
        s = self._cell(costmap, start, "start", StartBlockedError, cost)
        g = self._cell(costmap, goal, "goal", GoalBlockedError, cost)
        shape = cost.shape
        ny = shape[1]
        if s == g:
            pts = geo.cell_to_world(np.array([s]))
            return Path(pts, 0.0, {"planner": self.name, "expanded": 1, "cells": np.array([s]), "graph_cost": 0.0})

        finite = cost[np.isfinite(cost)]
        cmin = float(finite.min())
        if cmin <= 0:
            raise ValueError(f"{self.name}: costmap costs must be > 0 (per-metre multipliers >= 1); found {cmin}")
        hscale = cmin  # h = octile distance x the smallest cell cost: admissible and consistent

        upper = self._upper_bound(cost, s, g, res, cmin)
        potential = gg.octile_field(shape, g, res) * hscale if self.heuristic else None
        weights = self._weights(cost, geo, g if self.heuristic else None, hscale, potential)
        sn, gn = s[0] * ny + s[1], g[0] * ny + g[1]
        if math.isfinite(upper):
            offset = float(potential[s]) if potential is not None else 0.0
            limit = (upper - offset) * (1 + 1e-9) + 1e-9
        else:
            limit = np.inf
        if np.isfinite(limit) or not self.heuristic:
            result = gg.search(weights, shape, sn, limit)
            if not np.isfinite(result.dist[gn]) and np.isfinite(limit):
                result = gg.search(weights, shape, sn, np.inf)  # never expected: the bound is a real path
        else:
            result = self._deepening(cost, weights, shape, s, g, float(potential[s]), res)
        if not np.isfinite(result.dist[gn]):
            raise NoPathError(
                f"{self.name}: no path from start {_fmt(start)} to goal {_fmt(goal)} that avoids lethal "
                f"cells (the start's reachable area holds {result.reached} cells; the goal lies outside it)"
            )
        nodes = gg.walk_back(result.pred, sn, gn)
        cells = np.stack([nodes // ny, nodes % ny], axis=1)
        graph_cost = gg.cells_cost(cost, cells, res)
        meta = {
            "planner": self.name,
            "expanded": result.reached,
            "cells": cells,
            "graph_cost": graph_cost,
            "upper_bound": upper,
        }
        if self.params.simplify:
            pts, path_cost = simplify_path(cost, geo, cells)
            meta["simplified"] = True
            return Path(pts, path_cost, meta)
        return Path(geo.cell_to_world(cells), graph_cost, meta)

    # ------------------------------------------------------------------------------------------
    def _deepening(self, cost, weights, shape, s, g, h_start: float, res: float) -> gg.SearchResult:
        """A* without a known bound: csgraph only stops at a distance limit, so grow the limit
        (x4) until the goal is reached; a connectivity check first answers "no path" at once."""
        from scipy import ndimage

        labels, _ = ndimage.label(np.isfinite(cost), structure=np.ones((3, 3), dtype=bool))
        sn, gn = s[0] * shape[1] + s[1], g[0] * shape[1] + g[1]
        if labels[s] != labels[g]:
            raise NoPathError(
                f"{self.name}: no path from start cell {s} to goal cell {g} that avoids lethal cells "
                f"(the start's reachable area holds {int(np.count_nonzero(labels == labels[s]))} cells; "
                "the goal lies outside it)"
            )
        limit = max(0.5 * h_start, 10.0 * res)
        for _ in range(8):
            result = gg.search(weights, shape, sn, limit)
            if np.isfinite(result.dist[gn]):
                return result
            limit *= 4.0
        return gg.search(weights, shape, sn, np.inf)

    def _effective_cost(self, costmap: Costmap) -> np.ndarray:
        cost = np.asarray(costmap.cost)
        if cost.shape != tuple(costmap.geometry.shape):
            raise ValueError(f"{self.name}: cost layer has shape {cost.shape}, the geometry {costmap.geometry.shape}")
        block = None
        if not self.params.allow_unknown and costmap.unknown is not None:
            block = np.asarray(costmap.unknown, dtype=bool)
        if not self.params.allow_questionable and costmap.questionable is not None:
            q = np.asarray(costmap.questionable, dtype=bool)
            block = q if block is None else (block | q)
        nan = np.isnan(cost)
        if nan.any():  # NaN is "no cost": never route through it
            block = nan if block is None else (block | nan)
        if block is not None and block.any():
            cost = np.where(block, np.float32(np.inf), cost)
        return cost

    def _cell(self, costmap: Costmap, xy, what: str, error: type[Exception], cost: np.ndarray) -> tuple[int, int]:
        xy = np.asarray(xy, dtype=np.float64).reshape(-1)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            raise error(f"{self.name}: {what} must be a finite (x, y) position in m; found {xy.tolist()}")
        ij = costmap.geometry.world_to_cell(xy[None, :])[0]
        if not costmap.geometry.inside(ij[None, :])[0]:
            b = costmap.geometry.bounds
            raise error(
                f"{self.name}: {what} {_fmt(xy)} lies outside the map "
                f"(x in [{b[0]:.2f}, {b[2]:.2f}], y in [{b[1]:.2f}, {b[3]:.2f}] m)"
            )
        i, j = int(ij[0]), int(ij[1])
        if not np.isfinite(cost[i, j]):
            why = "lethal"
            if costmap.unknown is not None and costmap.unknown[i, j] and not self.params.allow_unknown:
                why = "unknown (allow_unknown is false)"
            elif costmap.questionable is not None and costmap.questionable[i, j] and not self.params.allow_questionable:
                why = "questionable (allow_questionable is false)"
            raise error(f"{self.name}: {what} {_fmt(xy)} lies in a {why} cell ({i}, {j})")
        return i, j

    def _upper_bound(self, cost: np.ndarray, s: tuple[int, int], g: tuple[int, int], res: float, cmin: float) -> float:
        """A real path's cost (inf when none was found cheaply): the line, else a coarse plan.

        Dijkstra explores every node cheaper than the bound, A* every node with g + h below it.
        Even corner to corner the coarse plan pays for itself: it costs less than the nodes it
        spares the search (``plan_400_ms`` of ``terraprobe bench perf --only plan``)."""
        upper = gg.cells_cost(cost, gg.line_cells(s, g), res)
        f = self.params.coarse_factor
        if f < 3 or (cost.size < self.coarse_min_cells and not self.heuristic):
            return upper
        goal_octile = _octile(s, g)
        if upper <= 1.2 * res * goal_octile * cmin:
            return upper  # the free straight line is already tight
        factors = (f | 1, 3) if self.heuristic else (f | 1,)
        for factor in dict.fromkeys(factors):  # a finer grid when gaps are narrower than a block
            bound = gg.coarse_upper_bound(cost, s, g, res, factor)
            if math.isfinite(bound):
                return min(upper, bound)
        return upper

    def _weights(self, cost: np.ndarray, geo, goal, hscale: float, potential) -> np.ndarray:
        """Edge weights of ``cost`` over grid ``geo``, from the cache where the grid (a growing
        map's window moves and grows), the goal and the heuristic scale are the same."""
        res = float(geo.resolution)
        key = (cost.shape, geo.origin, res, goal, hscale)
        c = self._cache
        if self.params.cache and c is not None and c["key"] == key:
            changed = c["cost"] != cost
            if not changed.any():
                return c["weights"]
            rows = np.flatnonzero(changed.any(axis=1))
            cols = np.flatnonzero(changed.any(axis=0))
            r0, r1, c0, c1 = rows[0] - 1, rows[-1] + 2, cols[0] - 1, cols[-1] + 2
            if (r1 - r0) * (c1 - c0) < 0.3 * cost.size:
                gg.update_edge_weights(c["weights"], cost, res, slice(r0, r1), slice(c0, c1), potential)
                c["cost"][...] = cost
                return c["weights"]
        size = 8 * cost.size
        if self._buffers is None or self._buffers[0].size != size:
            self._buffers = (np.empty(size), np.empty(size))
        out, scratch = self._buffers
        weights = gg.edge_weights(cost, res, potential, out=out, scratch=scratch)
        if self.params.cache:
            self._cache = {"key": key, "cost": np.array(cost, copy=True), "weights": weights}
        return weights


class DijkstraPlanner(GridPlanner):
    """Dijkstra's algorithm over the 8-connected costmap graph (the paper's planner)."""

    name = "dijkstra"
    heuristic = False


class AStarPlanner(GridPlanner):
    """A* with the octile-distance heuristic (x the smallest cell cost): same cost, fewer nodes."""

    name = "astar"
    heuristic = True


def _octile(a: tuple[int, int], b: tuple[int, int]) -> float:
    """Octile distance between two cells, in cells."""
    di, dj = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(di, dj) + (math.sqrt(2.0) - 1.0) * min(di, dj)


def _fmt(xy) -> str:
    x, y = (float(v) for v in np.asarray(xy, dtype=float).reshape(-1)[:2])
    return f"({x:.3f}, {y:.3f}) m"
