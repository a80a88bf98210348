"""Built-in path planners (``dijkstra``, ``astar``) and probe planner (``nearest``).

Registered through the same hooks a third-party plugin uses (DESIGN section 6); the factories
are the planner classes, called as ``factory(params, context)`` with ``params`` an instance of
their ``Params`` model.
"""

from __future__ import annotations

from terraprobe.hookspecs import hookimpl
from terraprobe.plugins.planners.grid_planners import (
    AStarPlanner,
    DijkstraPlanner,
    GridPlanner,
    GridPlannerParams,
)
from terraprobe.plugins.planners.probe import NearestParams, NearestProbePlanner, downsample, standable_mask
from terraprobe.plugins.planners.simplify import segment_cost, simplify_path

__all__ = [
    "AStarPlanner",
    "DijkstraPlanner",
    "GridPlanner",
    "GridPlannerParams",
    "NearestParams",
    "NearestProbePlanner",
    "downsample",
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
