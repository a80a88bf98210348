"""A map that grows with what is seen: a dense window that grows, then rolls, over sparse tiles.

A robot has no world bounds, and a map sized from a bounding box costs memory for every cell of
the box. A growing map instead keeps

* a **dense window** (a :class:`~terraprobe.terrain.grid.GridMap`: one geometry, named layers),
  the only part the mapper's steps and every consumer (costmap, regions, planners, safety checks,
  pictures) see. It lies on a fixed cell lattice (anchor ``origin``, ``resolution``), its corner on
  a tile boundary. When a frame lands outside it, it **grows** by whole tiles to hold the frame;
  once a side would pass ``max_cells`` cells it **rolls** instead (grid_map's rolling window),
  keeping a quarter of its side behind the frame and the rest ahead;
* a **tile archive** (:class:`~terraprobe.terrain.tiles.TileStore`) of what the window left
  behind: each tile it leaves is kept if any layer holds something there, and is copied back
  when the window returns over it.

Memory is therefore the window (at most ``max_cells^2`` cells) plus the tiles seen, so it grows
with the area seen, not with the distance walked or a bounding box: a 200 m diagonal walk keeps a
strip of tiles, not the 200 m x 200 m square. Per-frame work is unchanged (the mapper still works
on the box a frame touched); a roll costs one copy of the window, once every few metres walked.

``limits`` (lattice cells ``[0, nx) x [0, ny)``) bounds the map where cells beyond do not exist
(a simulated world); ``None`` leaves it unbounded.

Units: ``origin`` m (map frame, the corner of lattice cell (0, 0)), ``resolution`` m per cell,
``tile_cells`` and ``max_cells`` cells; boxes here are in lattice cells unless said otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from terraprobe.terrain.box import EMPTY, Box
from terraprobe.terrain.grid import GridGeometry, GridMap
from terraprobe.terrain.tiles import TileStore

#: Side of a tile (cells): 64 cells are 3.2 m at 0.05 m, the unit of growth, rolling and archive.
TILE_CELLS = 64

#: Longest side of the dense window (cells): 512 cells are 25.6 m at 0.05 m (the window then holds
#: 16 MB of terrain layers); beyond it the window rolls.
MAX_WINDOW_CELLS = 512

#: Half side (m) of the first window of a growing map around the robot: the camera's 6 m range
#: plus room for the footprint.
INITIAL_HALF_SIZE_M = 8.0


@dataclass(frozen=True)
class MapGrowth:
    """How a growing map lies on its lattice and how far its dense window may grow."""

    origin: tuple[float, float]
    resolution: float
    tile_cells: int = TILE_CELLS
    max_cells: int = MAX_WINDOW_CELLS
    limits: tuple[int, int] | None = None
    #: Extra tiles a growing window adds beyond the frame that made it grow (fewer, larger steps).
    slack_tiles: int = 1

    def __post_init__(self) -> None:
        if not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise ValueError(f"resolution must be a finite length > 0 m, got {self.resolution}")
        if self.tile_cells < 1 or self.max_cells < self.tile_cells or self.max_cells % self.tile_cells:
            raise ValueError(f"max_cells ({self.max_cells}) must be a positive multiple of tile_cells "
                             f"({self.tile_cells})")
        if self.limits is not None and min(self.limits) < 1:
            raise ValueError(f"limits must be at least one cell along each axis, got {self.limits}")

    @classmethod
    def within(cls, bounds: tuple[float, float, float, float], resolution: float, **kw) -> "MapGrowth":
        """A map that may grow over ``bounds`` (xmin, ymin, xmax, ymax; m) and nowhere else: the
        lattice of :meth:`GridGeometry.from_bounds`."""
        world = GridGeometry.from_bounds(bounds, resolution)
        return cls(world.origin, world.resolution, limits=world.shape, **kw)

    # --- lattice <-> geometry ----------------------------------------------------------------
    @property
    def limits_box(self) -> Box | None:
        return None if self.limits is None else Box(0, self.limits[0], 0, self.limits[1])

    def geometry(self, box: Box) -> GridGeometry:
        """The grid over lattice ``box``."""
        r = self.resolution
        return GridGeometry((self.origin[0] + box.i0 * r, self.origin[1] + box.j0 * r), r, box.shape)

    def box_of(self, geometry: GridGeometry) -> Box:
        """The lattice box ``geometry`` covers (it must lie on the lattice)."""
        lattice = GridGeometry(self.origin, self.resolution, (1, 1))
        i0, j0 = lattice.cell_offset(geometry)
        return Box(i0, i0 + geometry.shape[0], j0, j0 + geometry.shape[1])

    def initial(self, centre_xy: tuple[float, float], half_size_m: float = INITIAL_HALF_SIZE_M) -> GridGeometry:
        """The first window: whole tiles covering ``centre_xy`` +- ``half_size_m`` (m), within
        ``limits`` and ``max_cells``."""
        r = self.resolution
        c = np.floor((np.asarray(centre_xy, dtype=float) - np.asarray(self.origin)) / r).astype(np.int64)
        h = int(math.ceil(half_size_m / r))
        need = Box(int(c[0]) - h, int(c[0]) + h + 1, int(c[1]) - h, int(c[1]) + h + 1)
        box = self.window_for(EMPTY, need)
        if box.empty:
            raise ValueError(f"{tuple(centre_xy)} m lies outside the map's limits")
        return self.geometry(box)

    # --- where the window goes ---------------------------------------------------------------
    def window_for(self, window: Box, need: Box) -> Box:
        """The window (lattice box) after one that is ``window`` must hold ``need``: itself when
        it already does, else grown by whole tiles, or rolled where a side would pass
        ``max_cells``. Within ``limits``; the part of ``need`` beyond them is dropped, and so is
        what does not fit in ``max_cells``."""
        lim = self.limits_box
        if lim is not None:
            need = need.intersect(lim)
        if need.empty or window.contains(need):
            return window
        (i0, i1), (j0, j1) = (self._axis(window.i0, window.i1, need.i0, need.i1, window.empty, None if lim is None else lim.i1),
                              self._axis(window.j0, window.j1, need.j0, need.j1, window.empty, None if lim is None else lim.j1))
        return Box(i0, i1, j0, j1)

    def _axis(self, a0: int, a1: int, n0: int, n1: int, fresh: bool, limit: int | None) -> tuple[int, int]:
        """One axis of :meth:`window_for`: window ``[a0, a1)``, need ``[n0, n1)``, lattice cells
        ``[0, limit)`` (None: unbounded)."""
        t, cap = self.tile_cells, self.max_cells
        slack = self.slack_tiles * t
        if fresh:
            lo, hi = n0, n1
        elif a0 <= n0 and n1 <= a1:
            return a0, a1
        else:
            lo = n0 - slack if n0 < a0 else a0
            hi = n1 + slack if n1 > a1 else a1
        lo, hi = self._clip(_floor(lo, t), _ceil(hi, t), limit)
        if hi - lo <= cap:
            return lo, hi
        # roll: a quarter of the side behind the need, the rest ahead (the way the robot goes)
        back = cap // 4
        if fresh or n1 - n0 > cap - back or (n0 < a0 and n1 > a1):
            lo = _floor((n0 + n1) // 2 - cap // 2, t)  # no way to tell: centre on the need
        elif n1 > a1:
            lo = _floor(n0 - back, t)
        else:
            lo = _ceil(n1 + back, t) - cap
        lo, hi = lo, lo + cap
        if limit is not None:  # slide inside the limits, the low end on a tile boundary
            if hi > limit:
                lo = max(0, _ceil(limit - cap, t))
            lo = max(lo, 0)
            hi = min(lo + cap, limit)
        return lo, hi

    @staticmethod
    def _clip(lo: int, hi: int, limit: int | None) -> tuple[int, int]:
        return (lo, hi) if limit is None else (max(0, lo), min(hi, limit))


def _floor(v: int, t: int) -> int:
    return (v // t) * t


def _ceil(v: int, t: int) -> int:
    return -((-v) // t) * t


@dataclass(frozen=True)
class Moved:
    """What a window move did: window cell (i, j) before is cell (i + di, j + dj) after
    (``shift``); ``restored``: boxes of the new window (window cells) filled from the archive;
    ``kept``: the part of the new window that was already in the old one (window cells)."""

    shift: tuple[int, int]
    restored: tuple[Box, ...]
    kept: Box


@dataclass(frozen=True)
class MapMemory:
    """Cells and bytes a map holds: its dense window and its archived tiles."""

    window_cells: int
    window_bytes: int
    archived_tiles: int
    archived_cells: int
    archived_bytes: int

    @property
    def cells(self) -> int:
        return self.window_cells + self.archived_cells

    @property
    def nbytes(self) -> int:
        return self.window_bytes + self.archived_bytes


@dataclass
class GrowingGrid:
    """A :class:`GridMap` whose geometry is a window on the lattice of ``growth``, with the tiles
    it left behind in ``store`` (see the module doc). The map object stays the same; its
    geometry and layer arrays change when the window moves."""

    grid_map: GridMap
    growth: MapGrowth
    store: TileStore = field(init=False)
    window: Box = field(init=False)

    def __post_init__(self) -> None:
        self.store = TileStore(self.growth.tile_cells)
        self.window = self.growth.box_of(self.grid_map.geometry)
        t, lim = self.growth.tile_cells, self.growth.limits
        w = self.window
        ends = [(w.i0, w.i1, None if lim is None else lim[0]), (w.j0, w.j1, None if lim is None else lim[1])]
        if any(lo % t or (hi % t and hi != limit) for lo, hi, limit in ends):
            raise ValueError(f"the window {w} (lattice cells) must start on a {t}-cell tile boundary and "
                             "end on one or at the limits (MapGrowth.initial gives such a window)")
        if self.growth.limits_box is not None and not self.growth.limits_box.contains(w):
            raise ValueError(f"the window {w} (lattice cells) reaches outside the limits {self.growth.limits}")

    def hold(self, need: Box) -> Moved | None:
        """Make the window hold ``need`` (window cells, may reach outside it) as far as
        :meth:`MapGrowth.window_for` allows; None when it did not move."""
        target = self.growth.window_for(self.window, need.moved(self.window.i0, self.window.j0))
        return None if target == self.window else self.move_to(target)

    def move_to(self, target: Box) -> Moved:
        """Put the window on lattice box ``target``: stash the tiles it leaves, regrid the layers,
        bring back the archived tiles it now covers."""
        old, gm, store = self.window, self.grid_map, self.store
        fills = {name: gm.fill_of(name) for name in gm.layers}
        for key in sorted(store.keys_over(old) - store.keys_over(target)):
            store.stash(key, old, gm.layers, fills)
        gm.regrid(self.growth.geometry(target))
        restored = []
        for key in sorted(store.keys_over(target) - store.keys_over(old)):
            if key in store:
                part = store.restore(key, target, gm.layers)
                if not part.empty:
                    restored.append(part.moved(-target.i0, -target.j0))
        self.window = target
        shift = (old.i0 - target.i0, old.j0 - target.j0)
        kept = old.intersect(target).moved(-target.i0, -target.j0)
        return Moved(shift, tuple(restored), kept)

    def memory(self) -> MapMemory:
        return MapMemory(self.grid_map.geometry.shape[0] * self.grid_map.geometry.shape[1], self.grid_map.nbytes,
                         len(self.store), self.store.cells, self.store.nbytes)

    def overview(self, name: str, max_cells: int) -> GridMap:
        """Layer ``name`` over everything held (window and archive), sampled every ``s`` cells
        (nearest) so that it has at most ``max_cells`` cells: a map of all that was seen, for
        pictures. Cells never seen are the layer's fill."""
        box = self.window
        for key, _ in self.store.items():
            box = box.union(self.store.tile_box(key))
        if self.growth.limits_box is not None:
            box = box.intersect(self.growth.limits_box)
        step = max(1, int(math.ceil(math.sqrt(box.shape[0] * box.shape[1] / max(max_cells, 1)))))
        gm = self.grid_map
        fill = gm.fill_of(name)
        shape = (-(-box.shape[0] // step), -(-box.shape[1] // step))
        r = self.growth.resolution
        out = GridMap(GridGeometry((self.growth.origin[0] + box.i0 * r, self.growth.origin[1] + box.j0 * r),
                                   r * step, shape))
        dst = out.add(name, fill=fill, dtype=gm[name].dtype)
        sources = [(self.window, gm[name])] + [(self.store.tile_box(k), t[name]) for k, t in self.store.items() if name in t]
        for src_box, values in sources:
            _paste_sampled(dst, box, step, src_box, values)
        return out


def _paste_sampled(dst: np.ndarray, box: Box, step: int, src_box: Box, values: np.ndarray) -> None:
    """Write into ``dst`` (cell k samples lattice cell ``box.i0 + k step``) the samples that fall
    in ``src_box`` (the lattice box ``values`` covers)."""
    sl = []
    for lo, s0, s1 in ((box.i0, src_box.i0, src_box.i1), (box.j0, src_box.j0, src_box.j1)):
        k0 = -((lo - s0) // step)  # first output index whose sample is at or after s0
        k1 = -((lo - s1) // step)
        sl.append((k0, k1, lo + k0 * step - s0))
    (k0, k1, a), (m0, m1, b) = sl
    if k1 > k0 and m1 > m0:
        dst[k0:k1, m0:m1] = values[a::step, b::step][: k1 - k0, : m1 - m0]
