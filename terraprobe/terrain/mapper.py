"""The terrain mapper: one RGB-D frame (plus its segmentation) through every terrain layer.

``integrate`` runs, on the box of the cells the frame touched (plus each step's margin), never on
the whole map: depth -> points (:mod:`.projection`) -> per-cell heights fused into ``elevation``
(:mod:`.elevation`, paper Eq. 1) -> ``slope`` / ``roughness`` (:mod:`.geometry`) -> class fractions
fused into ``semantic/<class>`` (:mod:`.semantics`) -> questionable ``region`` ids
(:mod:`.regions`) -> collapsibility of probed regions passed to new cells (:mod:`.collapsibility`)
-> ``step`` (:mod:`.step`) -> ``traversability`` (paper Algorithm 1, :mod:`.traversability`, with
the step gate). ``costmap`` brings the costmap
up to date over the boxes changed since its last call (plus the footprint radius).

The map is either **fixed** (one geometry for the whole run: cells outside it do not exist and
points that fall outside are dropped; :func:`terraprobe.mapping.mapper_for` gives a simulated
mission with moderate bounds its bounds) or **growing** (``growth``, :mod:`.growth`): a dense
window that grows, then rolls, to hold each frame, over an archive of the tiles it left, so memory
follows the area seen. A frame first moves the window if it must, then runs the same steps on the
window; the region registry, the pending boxes and the costmap follow the move. Every consumer
reads ``mapper.map`` (or ``geometry``, ``costmap(...)``) afresh and sees one consistent window;
a consumer that keeps per-cell state compares the geometry with the one it last saw.

Layers (DESIGN section 3), all ``(nx, ny)`` over the current geometry: ``elevation`` (m),
``elevation_variance`` (m^2), ``observed`` (bool), ``slope`` (rad), ``slope_variance`` (rad^2),
``roughness`` (m), ``roughness_variance`` (m^2), ``step`` (m, :mod:`.step`), ``semantic/<class>`` (probability),
``semantic_variance/<class>``, ``region`` (int32, 0 = none), ``collapsibility``,
``collapsibility_variance``, ``traversability``, ``traversability_variance`` (unitless).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from terraprobe.terrain.box import EMPTY, Box
from terraprobe.terrain.collapsibility import (
    COLLAPSIBILITY_MEASUREMENT_VARIANCE,
    PROBES_AGREE,
    check_collapsibility,
    press_cells,
    seed_cells,
)
from terraprobe.terrain.config import FIRM_BELOW, NECK_CELLS, NECK_RIM_CELLS, SPREAD_RIM_CELLS, MapperConfig
from terraprobe.terrain.costmap import Costmap
from terraprobe.terrain.elevation import cell_heights, fuse_elevation, point_height_variance
from terraprobe.terrain.fusion import fuse
from terraprobe.terrain.geometry import ground_plane_fit, window_cells
from terraprobe.terrain.grid import GridGeometry, GridMap
from terraprobe.terrain.growth import GrowingGrid, MapGrowth, MapMemory, Moved
from terraprobe.terrain.projection import depth_to_points
from terraprobe.terrain.regions import GAP_CELLS, Region, Regions
from terraprobe.terrain.semantics import (
    class_fractions,
    fuse_semantics,
    layer_name,
    semantic_known,
    variance_layer_name,
)
from terraprobe.terrain.step import SEE_THROUGH_EVIDENCE, see_through_fringe, step_height
from terraprobe.terrain.traversability import costmap_layers, geometric_traversability, hierarchical_traversability
from terraprobe.types import SEMANTIC_CLASSES, RGBDFrame, Segmentation

_FLOAT_LAYERS = (
    "elevation", "elevation_variance", "slope", "slope_variance", "roughness", "roughness_variance",
    "step", "collapsibility", "collapsibility_variance", "traversability", "traversability_variance",
)


def _room(window: int) -> int:
    """Cells a frame's box is grown by before a growing map makes room for it, so that every
    step's reach beyond the frame (the plane fit's two half windows of ``window`` cells, the
    regions' 1 + 2 GAP_CELLS rim) stays off the window's edge."""
    return max(2 * (window // 2), 1 + 2 * GAP_CELLS) + 1


class TerrainMapper:
    """Global terrain layers over a fixed or growing grid, updated frame by frame (see the module
    doc). ``geometry`` is the (first) grid; ``growth`` makes the map grow from it (its lattice must
    hold ``geometry``, e.g. ``growth.initial(start_xy)``)."""

    def __init__(
        self,
        geometry: GridGeometry,
        config: MapperConfig | None = None,
        classes: tuple[str, ...] = SEMANTIC_CLASSES,
        growth: MapGrowth | None = None,
    ):
        self.config = config if config is not None else MapperConfig()
        self.map = GridMap(geometry)
        self._grid = None if growth is None else GrowingGrid(self.map, growth)
        for name in _FLOAT_LAYERS:
            self.map.add(name)
        self.map.add("observed", fill=False, dtype=bool)
        self.map.add("region", fill=0, dtype=np.int32)
        self._semantic: list[str] = []
        for cls in classes:
            if cls != "none":
                self._add_class(cls)
        for cls in (*self.config.questionable, *self.config.semantic_traversability):
            self._add_class(cls)
        self.regions = Regions(geometry, self.map["region"], tuple(self.config.questionable))
        self.window = window_cells(self.config.geometry.window, geometry.resolution)
        self._cost: Costmap | None = None
        self._cost_radius: tuple[float, float] | None = None  # (footprint radius, room), m
        self._cost_fresh = False
        self._pending = EMPTY  # cells whose traversability changed since the last costmap

    @property
    def geometry(self) -> GridGeometry:
        """The current grid (a growing map's changes when a frame moves its window)."""
        return self.map.geometry

    @property
    def growth(self) -> MapGrowth | None:
        """How the map grows; None for a fixed map."""
        return None if self._grid is None else self._grid.growth

    def memory(self) -> MapMemory:
        """Cells and bytes the terrain layers hold (window plus archived tiles; the costmap
        adds 7 bytes a window cell)."""
        if self._grid is not None:
            return self._grid.memory()
        shape = self.geometry.shape
        return MapMemory(shape[0] * shape[1], self.map.nbytes, 0, 0, 0)

    def overview(self, name: str = "traversability", max_cells: int = 4_000_000) -> GridMap:
        """Layer ``name`` over all that the map holds (a growing map's archive too), sampled
        down to at most ``max_cells`` cells: what a picture of the whole run shows. A fixed map
        small enough gives its own layer at full resolution."""
        if self._grid is not None:
            return self._grid.overview(name, max_cells)
        geo = self.geometry
        step = max(1, int(math.ceil(math.sqrt(geo.shape[0] * geo.shape[1] / max(max_cells, 1)))))
        values = self.map[name][::step, ::step]
        out = GridMap(GridGeometry(geo.origin, geo.resolution * step, values.shape))
        out.add(name, fill=self.map.fill_of(name), dtype=values.dtype)[...] = values
        return out

    @property
    def observed(self) -> np.ndarray:
        """(nx, ny) bool: cells with at least one elevation measurement."""
        return self.map["observed"]

    def _add_class(self, cls: str) -> None:
        if cls in self._semantic or cls == "none":
            return
        self._semantic.append(cls)
        self.map.add(layer_name(cls))
        self.map.add(variance_layer_name(cls))

    # --- one frame ---------------------------------------------------------------------------
    def integrate(self, frame: RGBDFrame, seg: Segmentation | None = None) -> None:
        """Fuse one frame (and its aligned label image, if any) into every layer up to
        traversability. Invalid depth and points outside the map are ignored."""
        geo = self.geometry
        shape = (frame.intrinsics.height, frame.intrinsics.width)
        if seg is not None and np.shape(seg.labels) != shape:
            raise ValueError(f"segmentation is {np.shape(seg.labels)}, the depth image {shape}")
        points, depth, pixel = depth_to_points(frame)
        if len(points) == 0:
            return
        res = np.float32(geo.resolution)
        fi = np.floor((points[:, 0] - np.float32(geo.origin[0])) / res)
        fj = np.floor((points[:, 1] - np.float32(geo.origin[1])) / res)
        if self._grid is not None:
            shift = self._make_room(fi, fj)
            if shift is not None:  # the same cells, counted from the new window's corner
                fi += np.float32(shift[0])
                fj += np.float32(shift[1])
                geo = self.geometry
        ok = (fi >= 0) & (fi < geo.shape[0]) & (fj >= 0) & (fj < geo.shape[1]) & np.isfinite(points[:, 2])
        if not ok.all():
            points, depth, pixel, fi, fj = points[ok], depth[ok], pixel[ok], fi[ok], fj[ok]
        if len(points) == 0:
            return
        i, j = fi.astype(np.int64), fj.astype(np.int64)
        box = Box.of_cells(i, j)
        bw = box.shape[1]
        cell = (i - box.i0) * bw + (j - box.j0)
        n_cells = box.shape[0] * bw

        # elevation (Eq. 1 with the sensor model's variance)
        pvar = point_height_variance(points[:, 2], depth, float(frame.camera_pose[2][3]))
        count, mean, var = cell_heights(cell, points[:, 2], pvar, n_cells)
        sl = box.slices
        fuse_elevation(self.map["elevation"][sl], self.map["elevation_variance"][sl],
                       mean.reshape(box.shape), var.reshape(box.shape))
        self.map["observed"][sl] |= (count > 0).reshape(box.shape)

        # semantics and regions (first: the step leaves out cells the classes speak for)
        dirty = EMPTY
        if seg is not None:
            dirty = self._integrate_semantics(seg, pixel, cell, count, box)

        # geometry over the box grown by the half window; it reads a half window more
        h = self.window // 2
        upd = box.grow(h, geo.shape)
        data = upd.grow(h, geo.shape)
        elevation, variance = self.map["elevation"][data.slices], self.map["elevation_variance"][data.slices]
        evidence = self.vegetation(data)
        fit = ground_plane_fit(elevation, geo.resolution, self.window, variance, evidence)
        inner = upd.within(data)
        for name, arr in zip(("slope", "roughness", "slope_variance", "roughness_variance"), fit):
            self.map[name][upd.slices] = arr[inner]
        exclude = see_through_fringe(evidence)
        step = step_height(elevation, variance, self.window, geo.resolution, fit.gradient_x, fit.gradient_y, exclude)
        self.map["step"][upd.slices] = step[inner]
        self._update_traversability(dirty.union(upd))

    # --- a growing map ---------------------------------------------------------------------
    def _make_room(self, fi: np.ndarray, fj: np.ndarray) -> tuple[int, int] | None:
        """Move a growing map's window, if needed, to hold the cells ``(fi, fj)`` (float cell
        indices of the frame's points in the current window; NaN for none) plus every step's
        margin. Returns the move's shift (window cell (i, j) before is (i + di, j + dj) after),
        or None when the window stayed."""
        lo_i, hi_i, lo_j, hi_j = fi.min(), fi.max(), fj.min(), fj.max()
        if not np.isfinite([lo_i, hi_i, lo_j, hi_j]).all():
            ok = np.isfinite(fi) & np.isfinite(fj)
            if not ok.any():
                return None
            lo_i, hi_i, lo_j, hi_j = fi[ok].min(), fi[ok].max(), fj[ok].min(), fj[ok].max()
        m = _room(self.window)
        need = Box(int(lo_i) - m, int(hi_i) + 1 + m, int(lo_j) - m, int(hi_j) + 1 + m)
        moved = self._grid.hold(need)
        if moved is None:
            return None
        self._follow(moved)
        return moved.shift

    def _follow(self, moved: Moved) -> None:
        """Carry the mapper's own state across a window move: region boxes, pending boxes, the
        costmap (rebuilt on its next call), and the probe results of regions whose archived cells
        came back."""
        geo = self.geometry
        whole = Box.full(geo.shape)
        self.regions.moved(geo, self.map["region"], moved.shift)
        self._pending = self._pending.moved(*moved.shift).intersect(whole)
        self._cost = None  # the window changed: rebuild it over the new window on the next call
        self._cost_fresh = False
        region = self.map["region"]
        for box in moved.restored:
            for rid in sorted(self.regions.adopt(box)):  # ids merged away meanwhile: the current ones
                r = self.regions.region(rid)
                if r.collapsibility is not None:  # cells that were away inherit the current result
                    self._seed(r, box, region[box.slices] == rid, overwrite=True)
                    self._update_traversability(box)

    def walls(self, box: Box | None = None) -> np.ndarray:
        """Bool per cell of ``box`` (the whole map when None): a step the legs cannot take
        (``step`` above ``critical_step``; none without the gate): what the body, not only the
        feet, must keep off. Vegetation cells have no step."""
        sl = box.slices if box is not None else (slice(None), slice(None))
        critical = self.config.geometry.critical_step
        if critical is None:
            return np.zeros(self.map["observed"][sl].shape, dtype=bool)
        with np.errstate(invalid="ignore"):
            return self.map["step"][sl] > critical

    def vegetation(self, box: Box | None = None) -> np.ndarray:
        """Bool per cell of ``box`` (the whole map when None): evidence of a ``vegetation`` class
        of at least :data:`SEE_THROUGH_EVIDENCE`, where heights are the cover's (blade tops),
        not the ground's."""
        sl = box.slices if box is not None else (slice(None), slice(None))
        out = np.zeros(self.map["observed"][sl].shape, dtype=bool)
        with np.errstate(invalid="ignore"):
            for cls in self.config.vegetation:
                if cls in self._semantic:
                    out |= self.map[layer_name(cls)][sl] >= SEE_THROUGH_EVIDENCE
        return out

    def _integrate_semantics(self, seg: Segmentation, pixel: np.ndarray, cell: np.ndarray,
                             count: np.ndarray, box: Box) -> Box:
        labels = np.asarray(seg.labels).reshape(-1)[pixel]
        wanted = [k for k, name in enumerate(seg.classes) if name != "none"]
        for k in wanted:
            self._add_class(seg.classes[k])
        if seg.sure is not None:  # a questionable class only where the segmenter is sure of it
            labels = np.where(np.asarray(seg.sure, dtype=bool).reshape(-1)[pixel], labels, 0)
        fractions = class_fractions(cell, labels, count, wanted)
        for k in wanted:
            name = seg.classes[k]
            fuse_semantics(self.map[layer_name(name)][box.slices], self.map[variance_layer_name(name)][box.slices],
                           fractions[k].reshape(box.shape))
        rim = box.grow(1 + 2 * GAP_CELLS, self.geometry.shape)  # reach old ids across a gap
        return self.relabel(self._region_codes(rim), rim)

    def relabel(self, codes: np.ndarray, box: Box) -> Box:
        """Relabel the regions over ``box`` from ``codes`` (:meth:`Regions.update`) and give
        probed regions' results to the cells their presses speak for; returns the box whose
        traversability must be updated."""
        changed, touched = self.regions.update(codes, box)
        dirty = box.union(changed)
        if self.config.spread_confidence is not None:
            # cells grow surer frame by frame: a lethal press's reach over them is looked at again
            touched = set(touched) | {rid for rid in self.regions.ids() if self._spreads(rid, dirty)}
        return dirty.union(self._seed_regions(touched, dirty))

    def _spreads(self, rid: int, box: Box) -> bool:
        """Whether region ``rid`` has a press that found lethal ground and overlaps ``box``."""
        r = self.regions.region(rid)
        return (not r.box.intersect(box).empty
                and any(p is not None and 1.0 - p[2] <= self.config.lethal_below for p in r.probes))

    def _region_codes(self, box: Box) -> np.ndarray:
        """Per cell of ``box``: 0, or k + 1 where questionable class k is known (most probable)."""
        codes = np.zeros(box.shape, dtype=np.int8)
        best = np.full(box.shape, -1.0, dtype=np.float32)
        for k, cls in enumerate(self.regions.classes):
            p = self.map[layer_name(cls)][box.slices]
            known = semantic_known(p, self.map[variance_layer_name(cls)][box.slices]) & (p > best)
            codes[known] = k + 1
            best[known] = p[known]
        return codes

    def _seed_regions(self, ids: set[int], near: Box) -> Box:
        """Give probed regions' results to their cells without one (merges: to all their cells)."""
        out = EMPTY
        reseed = self.regions.pop_reseed()
        for rid in sorted(ids | reseed):
            if rid not in self.regions:
                continue
            r = self.regions.region(rid)
            if r.collapsibility is None:
                continue
            box = (r.box if rid in reseed else r.box.intersect(near)).intersect(Box.full(self.geometry.shape))
            if box.empty:
                continue
            self._seed(r, box, self.map["region"][box.slices] == rid, overwrite=rid in reseed)
            out = out.union(box)
        return out

    def _seed(self, r: Region, box: Box, cells: np.ndarray, overwrite: bool) -> None:
        """Give probed region ``r``'s result to ``cells`` (bool over ``box``) without one (all
        of them if ``overwrite``): the region's fused result where a press spoke for the whole
        region (or ``probe_coverage`` is None); else, per cell, the worst (highest) C of the
        presses within reach of it (:meth:`_reach`; an unconfirmed reading in doubt,
        :meth:`_doubtful`, counts as lethal, 1 - ``lethal_below``, except on the ground a
        confirmed press that agrees with it speaks for); where none is, the worst press that made its
        ground lethal (1 - C at or below ``lethal_below``: believing it costs a detour, never a
        fall), as the paper gives a press the whole region; and nothing where there is neither
        (a region is judged walkable only where a press says so)."""
        coll, cvar = self.map["collapsibility"][box.slices], self.map["collapsibility_variance"][box.slices]
        if self.config.probe_coverage is None or None in r.probes:
            seed_cells(coll, cvar, cells, r.collapsibility, r.collapsibility_variance, overwrite=overwrite)
            return
        target = cells if overwrite else cells & ~np.isfinite(coll)
        if not target.any():
            return
        worst = np.full(box.shape, np.nan, dtype=np.float32)
        # depths matter only where a reading may be in doubt (_reach): spare the distance transform
        depths = (self._press_depths(r.id, r.probes) if not all(self._lethal(p[2]) for p in r.probes)
                  else [0.0] * (len(r.probes) + 1))
        region = None  # the region's box and cells, once a press needs them
        reaches = [self._reach(r.probes, k, depths) for k in range(len(r.probes))]
        doubt = self._awaiting(r.probes, depths, reaches)
        nears = []
        for k, (x, y, c) in enumerate(r.probes):
            near = target & self._within_coverage(box, (x, y), reaches[k])
            if near.any() and not self._lethal(c):
                if region is None:
                    region = self.regions.mask(r.id)
                near &= self._press_ground(region, (x, y), reaches[k], box)
            nears.append(near)
        for k, (x, y, c) in enumerate(r.probes):
            near = nears[k]
            if doubt[k]:
                # doubt is not walkable: lethal until confirmed; but not where a confirmed press
                # that agrees with it speaks (the same ground, measured again)
                for j, (_, _, other) in enumerate(r.probes):
                    if not doubt[j] and not self._lethal(other) and abs(other - c) <= PROBES_AGREE:
                        near = near & ~nears[j]
                c = max(c, 1.0 - self.config.lethal_below)
            worst[near] = np.fmax(worst[near], c)
        lethal = [(x, y, c) for x, y, c in r.probes if self._lethal(c)]
        if lethal:
            rest = target & np.isnan(worst) & self._lethal_spread(r, [(x, y) for x, y, _ in lethal], box)
            worst[rest] = max(c for _, _, c in lethal)
        take = np.isfinite(worst)
        coll[take] = worst[take]
        cvar[take] = COLLAPSIBILITY_MEASUREMENT_VARIANCE

    def _lethal_spread(self, r: Region, points: list[tuple[float, float]], over: Box) -> np.ndarray | bool:
        """Bool over ``over`` (a part of ``r``'s box): the cells of ``r`` that lethal presses at
        ``points`` (m) speak for beyond their coverage: cells whose fused class probability is
        at least ``spread_confidence``, joined (8-connected) through such cells to the cells the
        presses cover, with the region's cells within :data:`SPREAD_RIM_CELLS` of them (joining
        through those too). True (every cell) when ``spread_confidence`` is None."""
        confidence = self.config.spread_confidence
        if confidence is None:
            return True
        box, cells = self.regions.mask(r.id)
        covered = np.zeros(box.shape, dtype=bool)
        for at in points:
            covered |= cells & self._within_coverage(box, at)
        with np.errstate(invalid="ignore"):
            sure = cells & (self.map[layer_name(r.cls)][box.slices] >= confidence)
        # sure ground and the cells within SPREAD_RIM_CELLS of it: a patch's edge cells, and the
        # odd cell inside it where the camera saw soil between the stems, fuse lower
        near_sure = ndimage.binary_dilation(sure | covered, structure=np.ones((3, 3), dtype=bool),
                                            iterations=SPREAD_RIM_CELLS)
        labels, _ = ndimage.label(near_sure, structure=np.ones((3, 3), dtype=bool))
        keep = np.unique(labels[covered])
        spread = np.isin(labels, keep[keep > 0]) & cells
        return spread[over.i0 - box.i0:over.i1 - box.i0, over.j0 - box.j0:over.j1 - box.j0]

    def _press_ground(self, region: tuple[Box, np.ndarray], at: tuple[float, float], radius: float,
                      over: Box) -> np.ndarray:
        """Bool over ``over``: the cells of ``region`` (its box and cells, :meth:`Regions.mask`)
        within ``radius`` (m) of ``at`` (m) that are the ground a press there lies on, the
        ground a press that does not read lethal speaks for: joined to it (8-connected),
        inside that disk, through cells whose square of 2 * :data:`NECK_CELLS` + 1 cells lies
        in the region within the disk (holes of one cell closed), with the cells of the
        square of 2 * :data:`NECK_RIM_CELLS` + 1 cells round them. Where no cell's square
        lies in the disk's part of the region, every cell joined to the press through it."""
        geo = self.geometry
        out = np.zeros(over.shape, dtype=bool)
        rbox, cells = region
        ci, cj = (int(v) for v in geo.world_to_cell(np.array([[at[0], at[1]]], dtype=np.float64))[0])
        n = int(math.ceil(radius / geo.resolution)) + 1
        disk_box = Box(ci - n, ci + n + 1, cj - n, cj + n + 1).intersect(rbox)
        if disk_box.empty:
            return out
        disk = cells[disk_box.i0 - rbox.i0:disk_box.i1 - rbox.i0, disk_box.j0 - rbox.j0:disk_box.j1 - rbox.j0]
        disk = disk & self._within_coverage(disk_box, at, radius)
        if not disk.any():
            return out
        # square filters: the binary erosions and dilations, a tenth of their cost
        closed = disk | ndimage.minimum_filter(ndimage.maximum_filter(disk, size=3, mode="constant"), size=3,
                                               mode="constant", cval=True)
        wide = ndimage.minimum_filter(closed, size=2 * NECK_CELLS + 1, mode="constant", cval=False)
        labels, _ = ndimage.label(wide if wide.any() else closed, structure=np.ones((3, 3), dtype=bool))
        # the press's ground: the wide part nearest the press's cell (its own, when it lies on it)
        pi = min(max(ci - disk_box.i0, 0), disk.shape[0] - 1)
        pj = min(max(cj - disk_box.j0, 0), disk.shape[1] - 1)
        label = labels[pi, pj]
        if label == 0:
            _, (ni, nj) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
            label = labels[ni[pi, pj], nj[pi, pj]]
        ground = disk & ndimage.maximum_filter(labels == label, size=2 * NECK_RIM_CELLS + 1, mode="constant")
        both = disk_box.intersect(over)
        if not both.empty:
            out[both.i0 - over.i0:both.i1 - over.i0, both.j0 - over.j0:both.j1 - over.j0] = \
                ground[both.i0 - disk_box.i0:both.i1 - disk_box.i0, both.j0 - disk_box.j0:both.j1 - disk_box.j0]
        return out

    def _lethal(self, c: float) -> bool:
        """Whether a press reading C makes its ground lethal (1 - C at or below ``lethal_below``)."""
        return 1.0 - c <= self.config.lethal_below

    def _doubtful(self, c: float, depth: float, deepest: float) -> bool:
        """Whether a press reading C, ``depth`` m inside its region (whose deepest cell lies
        ``deepest`` m in), is in doubt (and the intermediate rule is on): an intermediate
        reading, neither firm nor lethal; or a firm one from a press at the region's rim,
        shallower than ``probe_inset`` (or than the region goes, for a thinner region), where the
        tip may rest on the ground beside the patch (a pit's rim reads hard). A lethal reading is
        never in doubt: believing it costs a detour, never a fall. With ``confirm_depth`` None
        the depths are all 0 and only intermediate readings are in doubt."""
        if self.config.intermediate_coverage is None or self._lethal(c):
            return False
        if c > FIRM_BELOW:
            return True
        return depth < min(float(self.config.probe_inset), deepest) - 1e-9

    def _reach(self, probes: list, k: int, depths: list[float]) -> float:
        """How far (m) press ``k`` of ``probes`` speaks: ``probe_coverage`` when its reading is
        not in doubt (:meth:`_doubtful`: lethal, or firm from a press deep enough inside the
        region), or when another press within ``probe_coverage`` of it agrees with it (within
        :data:`PROBES_AGREE`) and one of the two is deep enough (``depths``, m inside the region,
        the region's deepest last: :meth:`_confirms`); else ``intermediate_coverage``."""
        coverage, doubt = float(self.config.probe_coverage), self.config.intermediate_coverage
        x, y, c = probes[k]
        if doubt is None or not self._doubtful(c, depths[k], depths[-1]):
            return coverage
        for j, other in enumerate(probes):
            if j != k and other is not None and math.hypot(other[0] - x, other[1] - y) <= coverage \
                    and abs(other[2] - c) <= PROBES_AGREE and self._confirms(max(depths[k], depths[j]), depths):
                return coverage
        return min(float(doubt), coverage)

    def _confirms(self, depth: float, depths: list[float]) -> bool:
        """Whether a pair of agreeing presses whose deeper one lies ``depth`` m inside the region
        confirms an intermediate reading: ``confirm_depth`` or deeper, or as deep as the region
        goes (``depths[-1]`` holds its deepest cell's depth, :meth:`_press_depths`)."""
        need = self.config.confirm_depth
        return need is None or depth >= min(float(need), depths[-1]) - 1e-9

    def region_depth(self, region_id: int) -> tuple[Box, np.ndarray]:
        """The region's box and, per cell of it, how deep the cell lies inside the region (m:
        from its centre to the nearest cell centre outside the region; 0 outside it)."""
        box, cells = self.regions.mask(region_id)
        if box.empty:
            return box, np.zeros(box.shape, dtype=np.float64)
        depth = ndimage.distance_transform_edt(np.pad(cells, 1))[1:-1, 1:-1]
        return box, depth * self.geometry.resolution

    def _press_depths(self, region_id: int, probes: list,
                      depth_of: tuple[Box, np.ndarray] | None = None) -> list[float]:
        """How deep (m) each press of ``probes`` lies inside region ``region_id`` now, then the
        depth of the region's deepest cell (m), from ``depth_of`` (:meth:`region_depth`, worked
        out when None); zeros when ``confirm_depth`` is None (unused)."""
        if self.config.confirm_depth is None:
            return [0.0] * (len(probes) + 1)
        box, depth = self.region_depth(region_id) if depth_of is None else depth_of
        out = []
        for p in probes:
            ij = None if p is None else self.geometry.world_to_cell(np.array([[p[0], p[1]]]))[0]
            inside = ij is not None and box.i0 <= ij[0] < box.i1 and box.j0 <= ij[1] < box.j1
            out.append(float(depth[ij[0] - box.i0, ij[1] - box.j0]) if inside else 0.0)
        return out + [float(depth.max()) if depth.size else 0.0]

    def needs_deep_press(self, region_id: int, depth_of: tuple[Box, np.ndarray] | None = None) -> bool:
        """Whether region ``region_id`` holds a reading in doubt (:meth:`_doubtful`: an
        intermediate one, or a firm one from its rim) that no press has confirmed
        (:meth:`_reach`) and that only a deep press can confirm (it lies shallower than
        ``confirm_depth`` itself): its next press should be a deep one. ``depth_of``: the
        region's :meth:`region_depth`, if the caller has it."""
        r = self.regions.region(region_id)
        probes = [p for p in r.probes if p is not None]
        if (self.config.probe_coverage is None or self.config.confirm_depth is None
                or self.config.intermediate_coverage is None or all(self._lethal(p[2]) for p in probes)):
            return False
        depths = self._press_depths(region_id, probes, depth_of)
        waiting = [k for k, awaits in enumerate(self._awaiting(probes, depths)) if awaits]
        return bool(waiting) and not any(self._confirms(depths[k], depths) for k in waiting)

    def _awaiting(self, probes: list, depths: list[float], reaches: list[float] | None = None) -> list[bool]:
        """Per press of ``probes``: whether its reading is in doubt (:meth:`_doubtful`) and no
        press has confirmed it yet (it speaks for less than ``probe_coverage``: ``reaches``, m,
        from :meth:`_reach`, worked out when None)."""
        coverage = float(self.config.probe_coverage)
        if reaches is None:
            reaches = [self._reach(probes, k, depths) for k in range(len(probes))]
        return [self._doubtful(p[2], depths[k], depths[-1]) and reaches[k] < coverage for k, p in enumerate(probes)]

    def _within_coverage(self, box: Box, at: tuple[float, float], radius: float | None = None) -> np.ndarray:
        """Bool over ``box``: cell centres within ``radius`` (m; default ``probe_coverage``) of
        ``at`` (m)."""
        geo = self.geometry
        radius = float(self.config.probe_coverage if radius is None else radius)
        x = geo.origin[0] + (np.arange(box.i0, box.i1) + 0.5) * geo.resolution - at[0]
        y = geo.origin[1] + (np.arange(box.j0, box.j1) + 0.5) * geo.resolution - at[1]
        return x[:, None] ** 2 + y[None, :] ** 2 <= radius * radius

    def _update_traversability(self, box: Box) -> None:
        if box.empty:
            return
        sl = box.slices
        g = self.config.geometry
        score = np.full(box.shape, np.nan, dtype=np.float32)
        score_var = np.full(box.shape, np.nan, dtype=np.float32)
        for cls, value in self.config.semantic_traversability.items():
            if cls not in self._semantic:
                continue
            p, v = self.map[layer_name(cls)][sl], self.map[variance_layer_name(cls)][sl]
            known = semantic_known(p, v)
            if not known.any():
                continue
            take = known & ~(score <= value)  # lower score wins where two are known
            score[take] = value
            score_var[take] = v[take]
        geometric = geometric_traversability(self.map["roughness"][sl], self.map["slope"][sl], g.w_roughness,
                                             g.critical_roughness, g.w_slope, g.critical_slope)
        geometric_var = ((g.w_roughness / g.critical_roughness) ** 2 * self.map["roughness_variance"][sl]
                         + (g.w_slope / g.critical_slope) ** 2 * self.map["slope_variance"][sl])
        t, v = hierarchical_traversability(self.map["collapsibility"][sl], score, geometric,
                                           self.map["collapsibility_variance"][sl], score_var, geometric_var)
        # the step gate, whatever the plane says, and beyond Algorithm 1, whose class and probe
        # branches never look at geometry: a step in the ground's own heights (vegetation cells
        # have none) is a wall whatever the cell's class or press read, a block standing in
        # water, a rock in a puddle
        t = np.where(self.walls(box), np.float32(0.0), t)
        self.map["traversability"][sl] = t
        self.map["traversability_variance"][sl] = v
        self._pending = self._pending.union(box)
        self._cost_fresh = False

    # --- probing -----------------------------------------------------------------------------
    def apply_probe(self, region_id: int, collapsibility: float, at: tuple[float, float] | None = None) -> None:
        """Fuse a press's collapsibility (paper Eq. 5 value in [0, 1]) into region ``region_id``.

        The press speaks for the region's cells within ``config.probe_coverage`` (m) of its
        point ``at`` (m, map frame), now and as the region grows, and, when it makes its ground
        lethal, also for the sure cells joined to it that no other press speaks for
        (:meth:`_lethal_spread`); a reading in doubt (intermediate, or firm from the region's rim:
        :meth:`_doubtful`), until a second press agrees with it, only for ``intermediate_coverage``
        and as lethal (:meth:`_reach`, :meth:`_seed`); with ``at`` None, or
        ``probe_coverage`` None, for every cell of the region (the paper's rule). Cells take the
        low constant variance. A press that agrees with what a cell holds (within
        :data:`PROBES_AGREE`) is the same ground measured again and is fused with it (Eq. 1);
        one that disagrees says the ground is not all alike, and the worse (higher) C wins. The
        region's own result (the report's) follows the same rule."""
        c = check_collapsibility(collapsibility)
        r = self.regions.region(region_id)
        box, cells = self.regions.mask(region_id)
        whole = at is None or self.config.probe_coverage is None
        coll, cvar = self.map["collapsibility"][box.slices], self.map["collapsibility_variance"][box.slices]
        if whole:
            press_cells(coll, cvar, cells, c)
        else:
            at = (float(at[0]), float(at[1]))
            probes = [p for p in r.probes if p is not None] + [(at[0], at[1], c)]
            depths = self._press_depths(region_id, probes)
            reach = self._reach(probes, len(probes) - 1, depths)
            near = cells & self._within_coverage(box, at, reach)
            if not self._lethal(c):  # believing a lethal reading costs a detour, never a fall
                near &= self._press_ground((box, cells), at, reach, box)
            press_cells(coll, cvar, near, c)
            # with a reading in doubt in the region its cells are worked out afresh from all
            # the presses after set_probe below (doubt, until confirmed, reads as lethal)
            doubt = any(self._doubtful(p[2], depths[k], depths[-1]) for k, p in enumerate(probes))
            if not doubt and self._lethal(c):  # lethal: also the cells no press speaks for
                # ... that are as sure of their class, joined to the pressed ground
                seed_cells(coll, cvar, cells & ~near & self._lethal_spread(r, [at], box), c,
                           COLLAPSIBILITY_MEASUREMENT_VARIANCE)
        if r.collapsibility is None:
            mean, var = c, COLLAPSIBILITY_MEASUREMENT_VARIANCE
        elif abs(c - r.collapsibility) <= PROBES_AGREE:
            m, v = fuse(np.float64(r.collapsibility), np.float64(r.collapsibility_variance), c,
                        COLLAPSIBILITY_MEASUREMENT_VARIANCE)
            mean, var = float(m), float(v)
        else:
            mean, var = max(c, r.collapsibility), COLLAPSIBILITY_MEASUREMENT_VARIANCE
        self.regions.set_probe(region_id, mean, var, None if whole else (at[0], at[1], c))
        if not whole and doubt:
            self._seed(self.regions.region(region_id), box, cells, overwrite=True)
        self._update_traversability(box)

    def probed_cells(self) -> np.ndarray:
        """Bool per cell: a press speaks for it (its ``collapsibility`` is known)."""
        return np.isfinite(self.map["collapsibility"])

    def unprobed_cells(self, region_id: int) -> np.ndarray:
        """(N, 2) int indices of the cells of region ``region_id`` no press speaks for."""
        ij = self.regions.cell_indices(region_id)
        return ij[~np.isfinite(self.map["collapsibility"][ij[:, 0], ij[:, 1]])]

    def probe_candidates(self, region_id: int) -> np.ndarray:
        """(N, 2) int indices of the cells of region ``region_id`` worth pressing next: those no
        press speaks for, at least ``probe_inset`` m deep inside the region (all of them when
        none is that deep: a thin strip, or the rim left round ground pressed already, where a
        firm reading is doubt, :meth:`_doubtful`); while a reading in doubt awaits a deep press
        (:meth:`needs_deep_press`), only those ``confirm_depth`` deep (or as deep as the region
        goes): a shallower press could not confirm it. Empty when there is none."""
        ij = self.unprobed_cells(region_id)
        if len(ij) == 0:
            return ij
        box, depth = self.region_depth(region_id)
        d = depth[ij[:, 0] - box.i0, ij[:, 1] - box.j0]
        if self.needs_deep_press(region_id, (box, depth)):
            return ij[d >= min(float(self.config.confirm_depth), float(depth.max())) - 1e-9]
        deep = d >= self.config.probe_inset - 1e-9
        return ij[deep] if deep.any() else ij

    # --- outputs -----------------------------------------------------------------------------
    def costmap(self, footprint_radius_m: float, room_m: float = 0.0) -> Costmap:
        """The costmap for a robot of footprint radius ``footprint_radius_m`` (m), paying
        :data:`~terraprobe.terrain.traversability.ROOM_COST` more within ``room_m`` (m) of a wall
        (:meth:`walls`) beyond it (the room to turn on the spot).

        Cached: repeated calls between two ``integrate`` calls cost nothing. The arrays are the
        mapper's own and are updated in place (only where something changed) by later calls; use
        :meth:`Costmap.copy` to keep a snapshot. It covers the current geometry: after a growing
        map's window moved, the next call returns a new costmap over the new window (built once
        over the whole window) and the old object is no longer updated.
        """
        radius = float(footprint_radius_m)
        if not (math.isfinite(radius) and radius >= 0):
            raise ValueError(f"footprint_radius_m must be a finite distance >= 0 m, got {footprint_radius_m!r}")
        geo = self.geometry
        room = float(room_m)
        if self._cost is None or self._cost_radius != (radius, room):
            shape = geo.shape
            self._cost = Costmap(geo, np.empty(shape, np.float32), np.empty(shape, bool),
                                 np.empty(shape, bool), np.empty(shape, bool), radius)
            self._cost_radius = (radius, room)
            self._pending = Box.full(shape)
        elif self._cost_fresh:
            return self._cost
        rc = radius / geo.resolution
        margin = int(math.ceil(max(rc, room / geo.resolution)))
        out = self._pending.grow(margin, geo.shape)
        if not out.empty:
            data = out.grow(margin, geo.shape)
            layers = costmap_layers(self.map["traversability"][data.slices], self.map["region"][data.slices],
                                    np.isfinite(self.map["collapsibility"][data.slices]), rc, self.config.lethal_below,
                                    room / geo.resolution, self.walls(data) if room > 0 else None)
            inner = out.within(data)
            for dst, src in zip((self._cost.cost, self._cost.lethal, self._cost.unknown, self._cost.questionable),
                                layers):
                dst[out.slices] = src[inner]
        self._pending = EMPTY
        self._cost_fresh = True
        return self._cost

    def local_window(self, centre_xy: np.ndarray, size_m: float | None = None) -> GridMap:
        """A copy of every layer over the ``size_m`` x ``size_m`` window (m, default
        ``config.local_size``) centred on ``centre_xy`` (m), cell-aligned with the global map;
        parts outside the map are unknown (NaN, ``region`` 0, ``observed`` False)."""
        geo = self.geometry
        if size_m is None:
            size_m = self.config.local_size
        n = max(1, int(round(size_m / geo.resolution)))
        ci, cj = geo.world_to_cell(np.asarray(centre_xy, dtype=float).reshape(1, 2))[0]
        i0, j0 = int(ci) - n // 2, int(cj) - n // 2
        want = Box(i0, i0 + n, j0, j0 + n)
        have = want.intersect(Box.full(geo.shape))
        origin = (geo.origin[0] + i0 * geo.resolution, geo.origin[1] + j0 * geo.resolution)
        local = GridMap(GridGeometry(origin, geo.resolution, (n, n)))
        for name, layer in self.map.layers.items():
            fill = 0 if layer.dtype.kind in "iu" else (False if layer.dtype == bool else np.nan)
            dst = local.add(name, fill=fill, dtype=layer.dtype)
            if not have.empty:
                dst[have.within(want)] = layer[have.slices]
        return local

