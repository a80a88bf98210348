"""The example's probe planner ``closest-cell``: press the region where it is nearest the robot.

1. Of the region's cells at least ``inset`` m inside it (all of them when the region is too thin
   for that, as a one-cell sliver is), take the one nearest the robot: the press point.
2. Stand on the line from that point toward the robot, half-way across the arm's reach band,
   at the centre of the map cell there (where a path to it ends). The stand is on the robot's
   side of the region, never behind it: the robot must not walk over unprobed ground to get
   there, and the approach's path would not. If that stand's footprint is not clear, turn the
   line by ``turns_deg`` in turn.
3. A stand is clear when a disk of the rig's footprint radius plus ``stand_clearance`` covers
   no lethal, unknown or questionable cell and no cell of the region: the built-in ``nearest``
   planner's rule, reused through :func:`terraprobe.plugins.planners.standable_mask`.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.errors import NoProbePointError
from terraprobe.plugins.planners import inset_cells, standable_mask
from terraprobe.plugins_api import PluginContext, ProbePlanner, ProbeTarget


class ClosestCellParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    inset: float = Field(default=0.0, ge=0, le=2.0)
    """Press at least this far inside the cells given (m), where they are that deep. 0: the
    ``select-probe-point`` behaviour passes only cells ``probing.inset`` (0.15 m) deep already,
    and an inset here would stack on it."""
    stand_clearance: float = Field(default=0.05, ge=0, le=1.0)
    """Kept clear beyond the rig's footprint radius (m): the robot stops a few cm from its stand."""
    turns_deg: list[float] = Field(default_factory=lambda: [0.0, -30.0, 30.0, -60.0, 60.0], min_length=1, max_length=36)
    """Directions tried for the stand (deg), relative to the line from the point toward the robot."""


class ClosestCellPlanner(ProbePlanner):
    """The region cell nearest the robot, pressed from the middle of the reach band."""

    Params = ClosestCellParams

    def __init__(self, params: ClosestCellParams, context: PluginContext):
        self.params = params
        if context.rig is None:
            raise ValueError("closest-cell needs the rig's footprint (context.rig is None)")
        self.radius = float(context.rig.footprint.radius) + params.stand_clearance

    def plan(self, region_cells, robot, reach, costmap) -> ProbeTarget:
        cells = np.asarray(region_cells, dtype=np.float64).reshape(-1, 2)
        if len(cells) == 0:
            raise NoProbePointError("closest-cell: the region has no cells")
        geo = costmap.geometry
        robot_xy = np.asarray(robot, dtype=np.float64)[:2]
        candidates = inset_cells(cells, self.params.inset, geo.resolution)
        point = candidates[int(np.argmin(np.linalg.norm(candidates - robot_xy, axis=1)))]
        away = robot_xy - point
        norm = float(np.linalg.norm(away))
        base = math.atan2(away[1], away[0]) if norm > 1e-9 else 0.0
        middle = 0.5 * (float(reach[0]) + float(reach[1]))
        for turn in self.params.turns_deg:
            angle = base + math.radians(turn)
            wanted = point + middle * np.array([math.cos(angle), math.sin(angle)])
            ij = geo.world_to_cell(wanted[None, :])[0]
            stand = geo.cell_to_world(ij[None, :])[0]  # where a path to it ends
            if not float(reach[0]) <= float(np.linalg.norm(stand - point)) <= float(reach[1]):
                continue  # a band narrower than a cell: the cell centre fell out of it
            # the box must hold the whole disk: standable_mask sees only the cells inside it
            n = int(math.ceil(self.radius / geo.resolution)) + 1
            box = (int(ij[0]) - n, int(ij[0]) + n + 1, int(ij[1]) - n, int(ij[1]) + n + 1)
            if standable_mask(costmap, box, self.radius, cells)[n, n]:
                return ProbeTarget((float(point[0]), float(point[1])), (float(stand[0]), float(stand[1])),
                                   float(np.linalg.norm(stand - robot_xy)))
        raise NoProbePointError(
            f"closest-cell: no clear stand {middle:.2f} m from ({point[0]:.2f}, {point[1]:.2f}) "
            f"in the directions {self.params.turns_deg} deg (footprint radius {self.radius:g} m)")
