"""From a mission to its terrain mapper: the map's geometry (the simulated world's bounds at
``terrain.resolution``) and the mapper's own config (:class:`terraprobe.terrain.MapperConfig`)."""

from __future__ import annotations

from types import MappingProxyType

from terraprobe.schema import Mission
from terraprobe.terrain.config import GeometryWeights, MapperConfig
from terraprobe.terrain.grid import GridGeometry
from terraprobe.terrain.mapper import TerrainMapper


def mapper_config(mission: Mission) -> MapperConfig:
    """The mapper's config from ``mission.terrain`` and ``mission.probing``."""
    t, g = mission.terrain, mission.terrain.geometry
    return MapperConfig(
        semantic_traversability=MappingProxyType(dict(t.semantic_traversability)),
        questionable=tuple(mission.probing.questionable),
        geometry=GeometryWeights(g.w_roughness, g.w_slope, g.critical_roughness, g.critical_slope, g.window),
        lethal_below=t.lethal_below,
        local_size=t.local_size,
    )


def mapper_for(mission: Mission) -> TerrainMapper:
    """A mapper over ``mission.world.bounds`` at ``mission.terrain.resolution`` (m)."""
    geometry = GridGeometry.from_bounds(tuple(mission.world.bounds), mission.terrain.resolution)
    return TerrainMapper(geometry, mapper_config(mission))
