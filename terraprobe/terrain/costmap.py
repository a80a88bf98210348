"""The planners' view of the traversability map.

``cost`` is the per-metre cost of crossing a cell: 1 on fully traversable ground, growing as
traversability falls (:func:`cost_from_traversability`), ``inf`` on lethal cells (traversability
at or below ``lethal_below``, inflated by the robot's footprint). Unobserved cells are *not* free:
the planner may route through them at ``unknown_cost`` (the camera sees them before the robot gets
there), but the runner's safety check never lets the footprint enter one (DESIGN section 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from terraprobe.terrain.grid import GridGeometry


@dataclass
class Costmap:
    """Per-cell cost (1/m multiplier, ``inf`` = lethal) plus the masks it was made from."""

    geometry: GridGeometry
    cost: np.ndarray  # (nx, ny) float32, >= 1 or inf
    lethal: np.ndarray  # (nx, ny) bool, after inflation
    unknown: np.ndarray  # (nx, ny) bool, no traversability estimate yet
    questionable: np.ndarray  # (nx, ny) bool, questionable class with unknown collapsibility
    #: m: how far ``lethal`` was grown from the untraversable cells (the footprint radius plus
    #: any planning margin): a cell outside ``lethal`` lies at least this far from all of them.
    inflation: float = 0.0

    def copy(self) -> "Costmap":
        """A snapshot: :meth:`TerrainMapper.costmap` returns live arrays, updated in place by the
        mapper's next ``integrate``; copy to keep one."""
        return Costmap(self.geometry, self.cost.copy(), self.lethal.copy(), self.unknown.copy(),
                       self.questionable.copy(), self.inflation)

    def cost_at(self, xy: np.ndarray) -> np.ndarray:
        """Cost at (N, 2) positions (m); inf outside the map."""
        ij = self.geometry.world_to_cell(np.atleast_2d(xy))
        ok = self.geometry.inside(ij)
        out = np.full(len(ij), np.inf)
        out[ok] = self.cost[ij[ok, 0], ij[ok, 1]]
        return out

    def path_cost(self, points: np.ndarray) -> float:
        """Cost of following (N, 2) ``points`` (m): each segment's length times the mean of its
        end cells' costs, as the grid planners count it; inf when a point is lethal."""
        points = np.asarray(points, dtype=np.float64)
        if len(points) < 2:
            return 0.0
        c = self.cost_at(points)
        if not np.isfinite(c).all():
            return float("inf")
        lengths, means = self._segments(points, c)
        return float(lengths @ means)

    def cumulative_cost(self, points: np.ndarray) -> np.ndarray:
        """(N,) cost from the first of (N, 2) ``points`` (m) to each, counted as
        :meth:`path_cost` does; inf from a lethal point on (NaN where a repeated point sits on
        one)."""
        points = np.asarray(points, dtype=np.float64)
        with np.errstate(invalid="ignore"):
            lengths, means = self._segments(points, self.cost_at(points))
            return np.concatenate([[0.0], np.cumsum(lengths * means)])

    @staticmethod
    def _segments(points: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each segment's length (m) and the mean of its end cells' per-metre costs ``c``."""
        d = np.diff(points, axis=0)
        return np.sqrt((d * d).sum(axis=1)), 0.5 * (c[:-1] + c[1:])

    def is_lethal(self, xy: np.ndarray) -> np.ndarray:
        """Whether (N, 2) positions (m) are lethal or outside the map."""
        return ~np.isfinite(self.cost_at(xy))


def cost_from_traversability(traversability: np.ndarray, weight: float = 4.0) -> np.ndarray:
    """Per-metre cost 1 + weight (1 - T): 1 on T = 1, 1 + weight on T = 0 (T in [0, 1])."""
    return (1.0 + weight * (1.0 - np.clip(traversability, 0.0, 1.0))).astype(np.float32)
