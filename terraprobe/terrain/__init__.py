"""Terrain analysis: grid maps, elevation, geometry, semantics, collapsibility, traversability.

Haddeler et al. 2022, sections 4 and 5.1: depth -> elevation (Eq. 1 fusion) -> slope and roughness
-> semantics -> questionable regions -> collapsibility (Eq. 5) -> traversability (Algorithm 1) ->
costmap. :class:`TerrainMapper` ties the steps together frame by frame, over a fixed grid or a
growing one (:class:`MapGrowth`: a dense window over sparse tiles, :mod:`.growth`).
"""

from terraprobe.terrain.box import Box
from terraprobe.terrain.collapsibility import (
    COLLAPSIBILITY_MEASUREMENT_VARIANCE,
    check_collapsibility,
    collapsibility,
    fuse_probe,
    press_cells,
)
from terraprobe.terrain.costmap import Costmap, cost_from_traversability
from terraprobe.terrain.elevation import HEIGHT_VARIANCE_FLOOR, cell_heights, point_height_variance
from terraprobe.terrain.fusion import fuse, fuse_into
from terraprobe.terrain.geometry import MIN_VALID_FRACTION, PlaneFit, ground_plane_fit, plane_fit, window_cells
from terraprobe.terrain.grid import GridGeometry, GridMap, regrid_array
from terraprobe.terrain.growth import GrowingGrid, MapGrowth, MapMemory
from terraprobe.terrain.mapper import TerrainMapper
from terraprobe.terrain.projection import (
    D435_BASELINE_M,
    D435_DEPTH_FOCAL_PX,
    D435_SUBPIXEL_PX,
    depth_sigma,
    depth_to_points,
    depth_variance,
    optical_pose,
)
from terraprobe.terrain.regions import Region, RegionInfo, Regions
from terraprobe.terrain.semantics import (
    SEMANTIC_KNOWN_PROBABILITY,
    SEMANTIC_KNOWN_VARIANCE,
    SEMANTIC_MEASUREMENT_VARIANCE,
    SEMANTIC_VARIANCE_FLOOR,
    class_fractions,
    semantic_known,
)
from terraprobe.terrain.tiles import TileStore
from terraprobe.terrain.traversability import (
    UNKNOWN_COST,
    costmap_from_traversability,
    geometric_traversability,
    hierarchical_traversability,
    inflate,
)

__all__ = [
    "COLLAPSIBILITY_MEASUREMENT_VARIANCE",
    "D435_BASELINE_M",
    "D435_DEPTH_FOCAL_PX",
    "D435_SUBPIXEL_PX",
    "HEIGHT_VARIANCE_FLOOR",
    "MIN_VALID_FRACTION",
    "SEMANTIC_KNOWN_PROBABILITY",
    "SEMANTIC_KNOWN_VARIANCE",
    "SEMANTIC_MEASUREMENT_VARIANCE",
    "SEMANTIC_VARIANCE_FLOOR",
    "UNKNOWN_COST",
    "Box",
    "Costmap",
    "GridGeometry",
    "GridMap",
    "GrowingGrid",
    "MapGrowth",
    "MapMemory",
    "PlaneFit",
    "Region",
    "RegionInfo",
    "Regions",
    "TerrainMapper",
    "TileStore",
    "cell_heights",
    "check_collapsibility",
    "class_fractions",
    "collapsibility",
    "cost_from_traversability",
    "costmap_from_traversability",
    "depth_sigma",
    "depth_to_points",
    "depth_variance",
    "fuse",
    "fuse_into",
    "fuse_probe",
    "press_cells",
    "geometric_traversability",
    "ground_plane_fit",
    "hierarchical_traversability",
    "inflate",
    "optical_pose",
    "plane_fit",
    "point_height_variance",
    "regrid_array",
    "semantic_known",
    "window_cells",
]
