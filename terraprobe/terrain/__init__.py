"""Terrain analysis: grid maps, elevation, geometry, semantics, collapsibility, traversability."""

from terraprobe.terrain.costmap import Costmap, cost_from_traversability
from terraprobe.terrain.grid import GridGeometry, GridMap

__all__ = ["Costmap", "GridGeometry", "GridMap", "cost_from_traversability"]
