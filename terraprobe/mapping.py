"""From a mission to its terrain mapper: the map's geometry and the mapper's own config
(:class:`terraprobe.terrain.MapperConfig`).

The map's extent comes from the rig (:meth:`terraprobe.schema.Mission.map_bounds`: the simulated
rig's world bounds), never from a simulator import. Bounds make the map when that is reasonable:
a fixed grid over them at ``terrain.resolution`` when it has at most :data:`FIXED_MAP_MAX_CELLS`
cells (every bundled and generated mission). Wider worlds (the simulated rig allows 1 km sides)
get a growing map (:mod:`terraprobe.terrain.growth`): its first window covers the robot's start,
it grows and rolls with what the camera sees, and it never reaches beyond the bounds, because for
the simulated rig nothing exists there. A mission without bounds (a real robot) gets a growing
map with no bounds, its lattice anchored at the start: the dense window the mapper works on is
capped at :data:`terraprobe.terrain.growth.MAX_WINDOW_CELLS` cells a side (25.6 m at 0.05 m) and
rolls beyond that, and what it leaves behind is archived by tile, so memory grows with the area
seen, not with the distance walked.
"""

from __future__ import annotations

from types import MappingProxyType

from terraprobe.schema import Bounds, Mission
from terraprobe.terrain.config import GeometryWeights, MapperConfig
from terraprobe.terrain.grid import GridGeometry
from terraprobe.terrain.growth import MapGrowth
from terraprobe.terrain.mapper import TerrainMapper

#: The largest fixed map (cells): 2000 x 2000, a 100 m x 100 m world at 0.05 m (about 250 MB of
#: layers). A world with more cells gets a growing map.
FIXED_MAP_MAX_CELLS = 4_000_000


def mapper_config(mission: Mission) -> MapperConfig:
    """The mapper's config from ``mission.terrain`` and ``mission.probing``."""
    t, g = mission.terrain, mission.terrain.geometry
    return MapperConfig(
        semantic_traversability=MappingProxyType(dict(t.semantic_traversability)),
        questionable=tuple(mission.probing.questionable),
        geometry=GeometryWeights(g.w_roughness, g.w_slope, g.critical_roughness, g.critical_slope, g.window,
                                 g.critical_step),
        lethal_below=t.lethal_below,
        local_size=t.local_size,
        probe_coverage=mission.probing.coverage,
        spread_confidence=mission.probing.spread_confidence,
        intermediate_coverage=mission.probing.intermediate_coverage,
        probe_inset=mission.probing.inset,
        confirm_depth=mission.probing.confirm_depth,
        vegetation=tuple(t.vegetation),
    )


def growing_mapper(start_xy: tuple[float, float], resolution: float, config: MapperConfig | None = None,
                   bounds: tuple[float, float, float, float] | None = None) -> TerrainMapper:
    """A growing map at ``resolution`` (m) whose first window covers ``start_xy`` (m): within
    ``bounds`` (xmin, ymin, xmax, ymax; m) or, with None, unbounded (its lattice anchored at the
    start)."""
    if bounds is None:
        growth = MapGrowth((float(start_xy[0]), float(start_xy[1])), float(resolution))
    else:
        growth = MapGrowth.within(tuple(bounds), float(resolution))
    return TerrainMapper(growth.initial(tuple(start_xy)), config, growth=growth)


def mapper_for(mission: Mission, bounds: Bounds | None = None) -> TerrainMapper:
    """The mission's mapper at ``mission.terrain.resolution`` (m) over ``bounds`` (xmin, ymin,
    xmax, ymax; m; default: the rig's :meth:`~terraprobe.schema.Mission.map_bounds`): fixed when
    that grid is small enough, else growing within them; with no bounds at all, growing from the
    start without bounds (module docstring)."""
    if bounds is None:
        bounds = mission.map_bounds()
    if bounds is None:
        return growing_mapper(tuple(mission.robot.start[:2]), mission.terrain.resolution, mapper_config(mission))
    bounds = tuple(bounds)
    geometry = GridGeometry.from_bounds(bounds, mission.terrain.resolution)
    if geometry.shape[0] * geometry.shape[1] <= FIXED_MAP_MAX_CELLS:
        return TerrainMapper(geometry, mapper_config(mission))
    return growing_mapper(tuple(mission.robot.start[:2]), mission.terrain.resolution, mapper_config(mission), bounds)
