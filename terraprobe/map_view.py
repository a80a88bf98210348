"""The maps as the mission plans on them: the terrain mapper plus the mission's own overlays.

The mapper (``terraprobe.terrain``) knows what the camera and the probe measured. A mission adds
three boolean overlay layers on the same geometry: cells the legs have stood on, ground the camera
failed to see from close by (``blind``) and cells of regions the tree gave up on (``avoided``).
:class:`MapView` keeps them aligned with a growing map, turns them into the costmap the planners
read, and counts changes (``version``, ``revision``) so that derived results can be cached.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy import ndimage

from terraprobe.navigation import disk_offsets
from terraprobe.terrain import Costmap, TerrainMapper
from terraprobe.terrain.grid import regrid_array

#: Extra clearance (m) the planner keeps from lethal cells beyond the footprint, so that the
#: few centimetres by which the gait strays from the path never put a foot on them.
PLANNING_MARGIN = 0.1

#: m: a give-up near a point avoids the unprobed cells this close to it: the arm's reach (0.7 m)
#: and the footprint (0.3 m), the ground a stand near there would have pressed.
GIVE_UP_RADIUS = 1.0


def _untimed(fn: Callable[..., Any], *args: Any) -> Any:
    return fn(*args)


class MapView:
    """The mapper's maps with the mission's overlays, and the costmap planning reads.

    ``footprint_radius`` (m) inflates lethal cells; ``turn_room`` (m, the body's swept radius)
    is how far from walls (a step the legs cannot take) planning pays to keep, where it can, so
    that the robot can turn on the spot; ``coverage`` (m, ``probing.coverage``) is how far a
    press speaks (None: its whole region); ``timed`` runs map work and counts its wall time
    (:meth:`terraprobe.calls.PluginCaller.timed`)."""

    def __init__(self, mapper: TerrainMapper, footprint_radius: float, coverage: float | None = None,
                 timed: Callable[..., Any] = _untimed, turn_room: float = 0.0) -> None:
        self.mapper = mapper
        self.footprint_radius = float(footprint_radius)
        self.turn_room = float(turn_room)
        self.coverage = coverage
        self.timed = timed
        geo = mapper.map.geometry
        self._geometry = geo  # the geometry the overlays cover
        #: Cells the legs have carried the robot on (written by the safety monitor).
        self.stood_on = np.zeros(geo.shape, dtype=bool)
        #: Unobserved cells the camera failed to see from close by: lethal for planning.
        self.blind = np.zeros(geo.shape, dtype=bool)
        #: The cells each avoided region held when the tree gave up on it (see :meth:`avoided_mask`).
        self.avoided = np.zeros(geo.shape, dtype=bool)
        #: Region id -> why the tree gave up on it.
        self.avoid_regions: dict[int, str] = {}
        #: Mission time (s) of the capture of the newest frame integrated into the maps (None:
        #: none yet). The runner stops the base while it is older than ``limits.max_frame_age``.
        self.last_frame_stamp: float | None = None
        #: Why the newest frames were not integrated (missing, frozen, no depth), or None.
        self.perception_problem: str | None = None
        #: Counts the map changes a path must answer at once (probe results, avoided regions,
        #: ground found blind); new frames do not count (the planner replans for them on its own
        #: period).
        self.revision = 0
        #: Counts every change of what the behaviours derive from the maps (costmap, safety
        #: layer): a result computed at one version and robot state holds until either changes.
        self.version = 0
        self._costmap: Costmap | None = None

    @property
    def geometry(self):
        """The map's geometry now (:class:`terraprobe.terrain.grid.GridGeometry`)."""
        return self.mapper.map.geometry

    def follow(self) -> None:
        """A growing map moved its window (the geometry changed): move the overlays with it, cell
        values at the same world positions (cells that left the window are forgotten: ground
        stood on there is observed too, and ground found blind is found again), and forget what
        was derived from the old window."""
        geo = self.mapper.map.geometry
        if geo == self._geometry:
            return
        self.stood_on = regrid_array(self.stood_on, self._geometry, geo, False)
        self.blind = regrid_array(self.blind, self._geometry, geo, False)
        self.avoided = regrid_array(self.avoided, self._geometry, geo, False)
        self._geometry = geo
        self._costmap = None
        self.version += 1

    def invalidate(self) -> None:
        """Forget the cached costmap and what was derived from the maps (after the maps, the
        cells stood on or the avoided regions changed)."""
        self.follow()
        self._costmap = None
        self.version += 1

    def touch(self) -> None:
        """An overlay the costmap does not read (cells stood on) changed: bump :attr:`version`."""
        self.version += 1

    def revise(self) -> None:
        """The map changed in a way the current path must answer at once (see ``revision``)."""
        self.revision += 1
        self.invalidate()

    def avoid_region(self, region_id: int, why: str, near: tuple[float, float] | None = None) -> None:
        """Make region ``region_id`` lethal for planning and unsafe for the footprint
        (:meth:`avoided_mask` says which cells that covers as the regions change): its cells
        no press speaks for; with ``near`` (m), only those within :data:`GIVE_UP_RADIUS` of it
        (a try that failed there speaks for the ground a stand near there would have reached)."""
        self.follow()
        self.avoid_regions[region_id] = why
        if region_id in self.mapper.regions:
            cells = self.mapper.unprobed_cells(region_id)  # the cells the give-up is about
            reach = GIVE_UP_RADIUS
            if near is not None and self.coverage is not None and len(cells):
                d = self.mapper.map.geometry.cell_to_world(cells) - np.asarray(near, dtype=np.float64)
                cells = cells[np.einsum("ij,ij->i", d, d) <= reach * reach]
            if len(cells) == 0:  # a region a press spoke for everywhere: all of it
                cells = self.mapper.regions.cell_indices(region_id)
            self.avoided[cells[:, 0], cells[:, 1]] = True
        self.revise()

    def avoided_mask(self) -> np.ndarray:
        """Boolean grid of the questionable cells to avoid because the tree gave up on their
        region: the cells no press spoke for when it gave up; and, while no press has spoken
        for any of the region (or one spoke for all of it), every cell it grows to (the give-up
        stands for ground still unknown). Cells of a partly pressed region seen later are left
        to ``detect-questionable``: a press may reach them from a stand the first try had not.
        A press speaks for its own ground, not for cells nobody could probe: an unreachable speck
        that joins a probed bush does not make the ground the bush's press cleared lethal."""
        region = self.mapper.map["region"]
        regions = self.mapper.regions
        ids = [r for r in {regions.resolve(r) for r in self.avoid_regions} if r is not None]
        whole = [r for r in ids if regions.region(r).collapsibility is None or None in regions.region(r).probes]
        mask = self.avoided & (region > 0)
        if whole:
            mask |= np.isin(region, whole)
        return mask

    def apply_probe(self, region_id: int, collapsibility: float, at: tuple[float, float] | None = None) -> None:
        """Fuse a press's collapsibility into region ``region_id`` of the map (paper Alg. 1): into
        its cells near the press point ``at`` (m), or all of them with None
        (:meth:`TerrainMapper.apply_probe`)."""
        self.timed(self.mapper.apply_probe, region_id, collapsibility, at)
        self.revise()

    def costmap(self) -> Costmap:
        """The mapper's costmap, with regions the robot must avoid made lethal (cached)."""
        self.follow()
        if self._costmap is None:
            self._costmap = self.timed(self._compute_costmap)
        return self._costmap

    def _compute_costmap(self) -> Costmap:
        """The mapper's costmap inflated by the footprint plus the planning margin, with cells
        the camera failed to see from close by and avoided regions made lethal."""
        inflation = self.footprint_radius + PLANNING_MARGIN
        cm = self.mapper.costmap(inflation, self.turn_room)
        blind = self.blind & ~self.mapper.observed
        if blind.any():
            # inflated like every lethal cell (footprint plus planning margin): a plan that grazes
            # ground found blind is one the step check refuses, and the robot would stand before it
            blind = ndimage.binary_dilation(blind, structure=self.disk(inflation))
            cm = cm.copy()  # the mapper's costmap is live: never write into it
            cm.cost[blind] = np.inf
            cm.lethal |= blind
        if self.avoid_regions:
            cm = cm.copy()
            # inflated like every lethal cell: a plan that grazes an avoided region is one the
            # footprint check refuses, and the robot would stand before it
            avoid = ndimage.binary_dilation(self.avoided_mask(), structure=self.disk(inflation))
            cm.cost[avoid] = np.inf
            cm.lethal |= avoid
        return cm

    def disk(self, radius: float | None = None) -> np.ndarray:
        """Boolean structuring element of a disk of ``radius`` m (default the footprint's)."""
        offsets = disk_offsets(self.footprint_radius if radius is None else radius, self.mapper.map.geometry.resolution)
        n = int(np.abs(offsets).max())
        disk = np.zeros((2 * n + 1, 2 * n + 1), dtype=bool)
        disk[offsets[:, 0] + n, offsets[:, 1] + n] = True
        return disk
