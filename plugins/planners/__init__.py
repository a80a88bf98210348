"""Built-in path planners (``dijkstra``, ``astar``) and probe planner (``nearest``).

Registered through the same hooks a third-party plugin uses (DESIGN section 6); the factories
are the planner classes, called as ``factory(params, context)`` with ``params`` an instance of
their ``Params`` model.

``downsample``, ``inset_cells`` and ``standable_mask`` are the ``nearest`` planner's rules as
plain functions, for a third-party probe planner to reuse (docs/plugins.md).
"""

from __future__ import annotations

from terraprobe.hookspecs import hookimpl
from terraprobe.plugins.planners.grid_planners import (
    AStarPlanner,
    DijkstraPlanner,
    GridPlanner,
    GridPlannerParams,
)
from terraprobe.plugins.planners.probe import NearestParams, NearestProbePlanner, downsample, inset_cells, standable_mask
from terraprobe.plugins.planners.simplify import segment_cost, simplify_path

__all__ = [
    "AStarPlanner",
    "DijkstraPlanner",
    "GridPlanner",
    "GridPlannerParams",
    "NearestParams",
    "NearestProbePlanner",
    "downsample",
    "inset_cells",
    "segment_cost",
    "simplify_path",
    "standable_mask",
]


@hookimpl
def terraprobe_path_planners():
    return {"dijkstra": DijkstraPlanner, "astar": AStarPlanner}


@hookimpl
def terraprobe_probe_planners():
    return {"nearest": NearestProbePlanner}
