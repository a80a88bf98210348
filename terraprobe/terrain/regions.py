"""Questionable regions: connected components of cells where a questionable class is known.

One label per class (a plants region never contains water cells), 8-connectivity
(``scipy.ndimage.label`` with a 3x3 structure). The ``region`` layer holds the id of every cell's
region (int32, 0 = none). Updates are incremental: only the box a frame changed (plus one cell) is
relabelled, and each new component is matched to the ids it overlaps:

- no old id: a new region, with the next id (ids only ever increase, so smaller = older);
- one old id: the region grew (or shrank) and keeps its id and its probe result;
- several old ids: the regions merged; the **oldest** (smallest) id survives. A probe result
  survives the merge; if both were probed, the merged region keeps the **higher** collapsibility
  (the less traversable, safer reading: a region is only as safe as its worst probed part);
- a region that lost cells is checked over its own box; if it fell apart, its largest part keeps
  the id and the other parts get new ids with the same class and probe result.

Work per update is bounded by the changed box and the boxes of the regions it touches, never by
the map size.

On a growing map (:mod:`.growth`) the registry follows the window (:meth:`Regions.moved`): region
boxes are in window cells and may reach beyond the window, over cells archived in tiles; every
look at a region's cells (mask, merge, split check) covers the part inside the window. A region
whose in-window cells all vanished is dropped only when none of it lies beyond the window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from terraprobe.terrain.box import EMPTY, Box
from terraprobe.terrain.grid import GridGeometry

_EIGHT = np.ones((3, 3), dtype=bool)

#: Cluster tolerance (cells): cells of one class closer than 2 * GAP_CELLS + 1 cells join one
#: region, as Euclidean cluster extraction does on the paper's segmented cloud. Occlusion leaves
#: small gaps in what the camera sees of one bush; without a tolerance each piece would be a
#: region of its own, probed again.
GAP_CELLS = 2


def components(mask: np.ndarray) -> tuple[np.ndarray, int]:
    """Label the cells of ``mask`` into clusters: 8-connected after bridging gaps of up to
    ``2 * GAP_CELLS`` cells; only the cells of ``mask`` carry labels (every bridged component
    grew from cells of ``mask``, so no label is left empty)."""
    bridged = ndimage.binary_dilation(mask, structure=_EIGHT, iterations=GAP_CELLS) if GAP_CELLS else mask
    lab, n = ndimage.label(bridged, structure=_EIGHT)
    lab[~mask] = 0
    return lab, n


@dataclass
class Region:
    """A questionable region: its class, a box holding all its cells, its probe result."""

    id: int
    cls: str
    box: Box
    collapsibility: float | None = None  # fused probe result, None until probed
    collapsibility_variance: float | None = None
    #: Each press's point (x, y; m, map frame) and C, or None for a result given to every cell
    #: of the region (the mapper's ``probe_coverage`` says how far a point speaks for).
    probes: list[tuple[float, float, float] | None] = field(default_factory=list)


@dataclass(frozen=True)
class RegionInfo:
    """What :meth:`Regions.info` reports."""

    id: int
    cls: str
    collapsibility: float | None
    size: int  # cells


class Regions:
    """The region registry over one grid; ``layer`` is the map's ``region`` layer (int32)."""

    def __init__(self, geometry: GridGeometry, layer: np.ndarray, classes: tuple[str, ...]):
        self.geometry = geometry
        self.layer = layer
        self.classes = tuple(classes)  # questionable classes; code k + 1 <-> classes[k]
        self._regions: dict[int, Region] = {}
        self._next_id = 1
        self._reseed: set[int] = set()
        self._merged_into: dict[int, int] = {}  # id of a region merged away -> the id it joined

    # --- queries -----------------------------------------------------------------------------
    def ids(self) -> list[int]:
        """Ids of the current regions, oldest first."""
        return sorted(self._regions)

    def resolve(self, region_id: int) -> int | None:
        """The current id of a region that may since have merged into an older one; None when it
        has vanished (all its cells left the questionable classes)."""
        seen = 0
        while region_id in self._merged_into and seen < 10_000:
            region_id = self._merged_into[region_id]
            seen += 1
        return region_id if region_id in self._regions else None

    def __contains__(self, region_id: int) -> bool:
        return region_id in self._regions

    def region(self, region_id: int) -> Region:
        try:
            return self._regions[region_id]
        except KeyError:
            raise KeyError(f"no region {region_id}; regions are {self.ids()}") from None

    def moved(self, geometry: GridGeometry, layer: np.ndarray, shift: tuple[int, int]) -> None:
        """The map's window moved: ``layer`` is the new ``region`` layer over ``geometry``, and a
        cell (i, j) before is (i + di, j + dj) now (``shift``)."""
        self.geometry, self.layer = geometry, layer
        for r in self._regions.values():
            r.box = r.box.moved(*shift)

    def adopt(self, box: Box) -> set[int]:
        """Cells of ``box`` came back from a growing map's archive: ids of regions that merged
        into others while those cells were away take the current id (one that vanished, none).
        Returns the current ids present in ``box``."""
        view = self.layer[self._in_window(box).slices]
        ids = np.unique(view)
        present: set[int] = set()
        for rid in ids[ids > 0].tolist():
            now = self.resolve(rid)
            if now != rid:
                view[view == rid] = 0 if now is None else now
            if now is not None:
                present.add(now)
        return present

    def _in_window(self, box: Box) -> Box:
        return box.intersect(Box.full(self.layer.shape))

    def mask(self, region_id: int) -> tuple[Box, np.ndarray]:
        """The region's box (its part inside the map) and the boolean mask of its cells there."""
        box = self._in_window(self.region(region_id).box)
        return box, self.layer[box.slices] == region_id

    def cell_indices(self, region_id: int) -> np.ndarray:
        """(N, 2) int cell indices of the region."""
        box, m = self.mask(region_id)
        ii, jj = np.nonzero(m)
        return np.stack([ii + box.i0, jj + box.j0], axis=1)

    def cells(self, region_id: int) -> np.ndarray:
        """(N, 2) cell centres (m, map frame) of the region."""
        return self.geometry.cell_to_world(self.cell_indices(region_id))

    def info(self, region_id: int) -> RegionInfo:
        r = self.region(region_id)
        return RegionInfo(r.id, r.cls, r.collapsibility, int(self.mask(region_id)[1].sum()))

    def at(self, xy: np.ndarray) -> int | np.ndarray:
        """Region id (0 = none or outside the map) at a position (2,) or positions (N, 2) (m)."""
        pts = np.asarray(xy, dtype=float)
        ij = self.geometry.world_to_cell(np.atleast_2d(pts))
        ok = self.geometry.inside(ij)
        out = np.zeros(len(ij), dtype=np.int64)
        out[ok] = self.layer[ij[ok, 0], ij[ok, 1]]
        return int(out[0]) if pts.ndim == 1 else out

    # --- updates -----------------------------------------------------------------------------
    def pop_reseed(self) -> set[int]:
        """Ids of regions whose probe result changed by a merge since the last call (their cells
        should all take the region's result)."""
        out, self._reseed = self._reseed, set()
        return {r for r in out if r in self._regions}

    def set_probe(self, region_id: int, collapsibility: float, variance: float,
                  press: tuple[float, float, float] | None = None) -> None:
        """The region's fused result, and the press that gave it (point x, y in m and its C;
        None: a result for every cell)."""
        r = self.region(region_id)
        r.collapsibility, r.collapsibility_variance = float(collapsibility), float(variance)
        r.probes.append(press)

    def update(self, codes: np.ndarray, box: Box) -> tuple[Box, set[int]]:
        """Relabel ``box`` from ``codes`` (int array over ``box``: 0 none, k + 1 = ``classes[k]``).

        ``box`` must reach one cell beyond every changed cell (so components that continue
        outside it meet their old ids on its rim). Returns the box of all cells whose id changed
        and the ids of the regions that must re-apply their probe result to their cells
        (grown, merged with a different result, or split off).
        """
        if box.empty:
            return EMPTY, set()
        view = self.layer[box.slices]
        old = view.copy()
        new = np.zeros_like(old)
        changed = EMPTY
        touched: set[int] = set()
        alias: dict[int, int] = {}

        def resolve(rid: int) -> int:
            while rid in alias:
                rid = alias[rid]
            return rid

        for k, cls in enumerate(self.classes):
            lab, n = components(codes == k + 1)
            if n == 0:
                continue
            # (component, old id) pairs of this class
            sel = (lab > 0) & (old > 0)
            pairs = np.unique(lab[sel].astype(np.int64) * (self._next_id + 1) + old[sel])
            overlaps: dict[int, set[int]] = {}
            for p in pairs:
                comp, rid = divmod(int(p), self._next_id + 1)
                if rid in self._regions and self._regions[rid].cls == cls:
                    overlaps.setdefault(comp, set()).add(rid)
            objects = ndimage.find_objects(lab)
            for comp in range(1, n + 1):
                ids = {resolve(r) for r in overlaps.get(comp, ())}
                sl = objects[comp - 1]
                comp_box = Box(box.i0 + sl[0].start, box.i0 + sl[0].stop, box.j0 + sl[1].start, box.j0 + sl[1].stop)
                if not ids:
                    target = self._new_region(cls, comp_box)
                else:
                    target = min(ids)
                    for other in sorted(ids - {target}):
                        changed = changed.union(self._merge(target, other, box, new))
                        alias[other] = target
                        self._merged_into[other] = target
                        touched.add(target)
                    self._regions[target].box = self._regions[target].box.union(comp_box)
                sub = lab[sl] == comp
                new[sl][sub] = target
                touched.add(target)
        view[...] = new
        diff = new != old
        if diff.any():
            ii, jj = np.nonzero(diff)
            changed = changed.union(Box(box.i0 + int(ii.min()), box.i0 + int(ii.max()) + 1,
                                        box.j0 + int(jj.min()), box.j0 + int(jj.max()) + 1))
        # regions that lost cells here may have split or vanished
        lost = np.unique(old[(old > 0) & (new != old)])
        for rid in lost.tolist():
            rid = resolve(int(rid))
            if rid in self._regions:
                split_box, parts = self._check_split(rid)
                changed = changed.union(split_box)
                touched.update(parts)
        return changed, {t for t in touched if t in self._regions}

    def _new_region(self, cls: str, box: Box) -> int:
        rid = self._next_id
        self._next_id += 1
        self._regions[rid] = Region(rid, cls, box)
        return rid

    def _merge(self, target: int, other: int, box: Box, new: np.ndarray) -> Box:
        """Move region ``other`` into ``target`` (older); returns the box of relabelled cells."""
        t, o = self._regions[target], self._regions.pop(other)
        sl = self._in_window(o.box).slices
        cells = self.layer[sl] == other
        self.layer[sl][cells] = target
        new[new == other] = target
        t.box = t.box.union(o.box)
        t.probes.extend(o.probes)
        if o.collapsibility is not None and (t.collapsibility is None or o.collapsibility > t.collapsibility):
            if t.collapsibility is not None:
                self._reseed.add(target)  # two results: the higher one now holds for all cells
            t.collapsibility, t.collapsibility_variance = o.collapsibility, o.collapsibility_variance
        elif o.collapsibility is not None and o.collapsibility != t.collapsibility:
            self._reseed.add(target)
        return self._in_window(o.box)

    def _check_split(self, rid: int) -> tuple[Box, set[int]]:
        """Re-check the connectivity of region ``rid`` over its box; split or drop it if needed."""
        r = self._regions[rid]
        here = self._in_window(r.box)
        whole = here == r.box  # no part of the region lies beyond the map's window
        sl = here.slices
        m = self.layer[sl] == rid
        lab, n = components(m)
        if n == 0:
            if whole:
                del self._regions[rid]
            return EMPTY, set()
        objects = ndimage.find_objects(lab)
        boxes = [Box(here.i0 + s[0].start, here.i0 + s[0].stop, here.j0 + s[1].start, here.j0 + s[1].stop)
                 for s in objects]
        if n == 1 or not whole:
            if whole:
                r.box = boxes[0]  # shrink to fit
            return EMPTY, set()  # a region reaching beyond the window may join up out there
        sizes = np.bincount(lab.ravel(), minlength=n + 1)[1:]
        keep = int(np.argmax(sizes)) + 1
        r.box = boxes[keep - 1]
        parts = set()
        view = self.layer[sl]
        for comp in range(1, n + 1):
            if comp == keep:
                continue
            nid = self._new_region(r.cls, boxes[comp - 1])
            nr = self._regions[nid]
            nr.collapsibility, nr.collapsibility_variance = r.collapsibility, r.collapsibility_variance
            nr.probes = list(r.probes)
            view[lab == comp] = nid
            parts.add(nid)
        whole = EMPTY
        for b in boxes:
            whole = whole.union(b)
        return whole, parts
