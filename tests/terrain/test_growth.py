"""A map that grows: the window policy, regridding, the tile archive and the growing mapper.

Hand-worked lattices use tiles of 4 cells and windows of at most 12 (``SMALL``); mapper walks use
the down-looking test camera (80 x 60 px, f = 70 px), whose footprint from height H is the cell
centres within x +- 29.5/70 H and y +- 39.5/70 H of the camera (image down = map -x, right = -y).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.mapping import growing_mapper
from terraprobe.terrain import GridGeometry, GridMap, MapGrowth, TerrainMapper, TileStore, regrid_array
from terraprobe.terrain.box import EMPTY, Box
from terraprobe.terrain.growth import GrowingGrid

SMALL = dict(tile_cells=4, max_cells=12)


# --- the window policy --------------------------------------------------------------------------
@pytest.mark.parametrize("need, expected", [
    (Box(2, 6, 2, 6), Box(0, 8, 0, 8)),      # inside: stays
    (Box(3, 10, 2, 6), Box(0, 12, 0, 8)),    # i: 10 + 4 slack = 14 -> 16 > 12: roll, 3 - 3 -> tile 0
    (Box(9, 11, 2, 6), Box(4, 16, 0, 8)),    # roll forward: 9 - 12 // 4 = 6 -> tile 4, 4 + 12
    (Box(-3, 2, 2, 6), Box(-4, 8, 0, 8)),    # roll backward: 2 + 3 = 5 -> ceil tile 8, 8 - 12
    (Box(2, 6, 6, 9), Box(0, 8, 0, 12)),     # j grows: 9 + 4 = 13 -> 16 > 12: roll, 6 - 3 -> tile 0
])
def test_window_grows_by_tiles_then_rolls(need, expected):
    g = MapGrowth((0.0, 0.0), 1.0, **SMALL)
    assert g.window_for(Box(0, 8, 0, 8), need) == expected


def test_window_grows_while_it_fits_and_stays_within_the_limits():
    g = MapGrowth((0.0, 0.0), 1.0, **SMALL)
    # i: 6 + 4 slack = 10 -> tile 12, 12 <= 12 cells: grows
    assert g.window_for(Box(0, 4, 0, 4), Box(3, 6, 0, 4)) == Box(0, 12, 0, 4)
    bounded = MapGrowth((0.0, 0.0), 1.0, limits=(10, 18), **SMALL)
    assert bounded.window_for(Box(0, 4, 0, 4), Box(3, 6, 0, 4)) == Box(0, 10, 0, 4)  # clipped at 10
    # j: 16 + 4 = 20 -> min(20, 18) = 18 > 12: roll, 14 - 3 = 11 -> tile 8, 8 + 12 = 20 > 18: slide
    # back to the tile at or above 18 - 12 = 6 -> 8, end at the limit 18
    assert bounded.window_for(Box(0, 4, 0, 12), Box(0, 4, 14, 16)) == Box(0, 4, 8, 18)
    assert bounded.window_for(Box(0, 4, 0, 4), Box(20, 30, 0, 4)) == Box(0, 4, 0, 4)  # all beyond


def test_initial_window_is_whole_tiles_around_the_start():
    g = MapGrowth((0.0, 0.0), 0.5, **SMALL)
    # (5.2, -1.0) m is cell (10, -2); +- ceil(1.0 / 0.5) = 2 cells -> [8, 13) x [-4, 1) -> tiles
    # [8, 16) x [-4, 4): origin (8 * 0.5, -4 * 0.5) m
    geo = g.initial((5.2, -1.0), half_size_m=1.0)
    assert geo == GridGeometry((4.0, -2.0), 0.5, (8, 8))
    assert g.box_of(geo) == Box(8, 16, -4, 4)
    with pytest.raises(ValueError, match="multiple"):
        MapGrowth((0.0, 0.0), 0.5, tile_cells=4, max_cells=10)


# --- regridding -----------------------------------------------------------------------------
def test_regrid_keeps_values_at_their_world_positions():
    old = GridGeometry((0.0, 0.0), 0.5, (3, 2))
    a = np.arange(6, dtype=np.float32).reshape(3, 2)  # a[i, j] = 2 i + j
    new = GridGeometry((-0.5, 0.5), 0.5, (3, 3))  # one cell lower along x, one higher along y
    assert new.cell_offset(old) == (1, -1)  # old (i, j) is new (i + 1, j - 1)
    b = regrid_array(a, old, new)
    nan = np.nan
    expected = np.array([[nan, nan, nan], [1.0, nan, nan], [3.0, nan, nan]], dtype=np.float32)
    np.testing.assert_array_equal(b, expected)
    xy = np.array([[0.25, 0.75], [0.75, 0.75]])  # old cells (0, 1) and (1, 1): values 1 and 3
    gm = GridMap(old)
    gm.add("h")[...] = a
    gm.add("seen", fill=False, dtype=bool)[0, 1] = True
    gm.regrid(new)
    np.testing.assert_array_equal(gm.at("h", xy), [1.0, 3.0])
    assert gm["seen"].sum() == 1 and gm["seen"][1, 0]
    with pytest.raises(ValueError, match="whole number"):
        regrid_array(a, old, GridGeometry((0.2, 0.0), 0.5, (3, 2)))


# --- the tile archive -------------------------------------------------------------------------
def test_tile_store_keeps_only_layers_that_hold_something():
    store = TileStore(4)
    window = Box(-4, 4, 0, 4)  # tiles (-1, 0) and (0, 0)
    layers = {"h": np.full((8, 4), np.nan, np.float32), "region": np.zeros((8, 4), np.int32)}
    layers["h"][5, 2] = 0.3  # lattice cell (1, 2): tile (0, 0)
    fills = {"h": np.nan, "region": 0}
    assert store.keys_over(window) == {(-1, 0), (0, 0)}
    assert not store.stash((-1, 0), window, layers, fills)  # nothing there: nothing kept
    assert store.stash((0, 0), window, layers, fills)
    assert len(store) == 1 and store.cells == 16 and store.nbytes == 16 * 4  # only "h": 16 float32
    back = {"h": np.full((4, 4), np.nan, np.float32), "region": np.zeros((4, 4), np.int32)}
    assert store.restore((0, 0), Box(0, 4, 0, 4), back) == Box(0, 4, 0, 4)
    assert back["h"][1, 2] == np.float32(0.3) and np.isnan(back["h"]).sum() == 15
    assert len(store) == 0 and store.restore((0, 0), Box(0, 4, 0, 4), back) == EMPTY


def test_window_round_trip_through_the_archive():
    growth = MapGrowth((0.0, 0.0), 1.0, **SMALL)
    gm = GridMap(growth.geometry(Box(0, 8, 0, 8)))
    h = gm.add("h")
    h[1, 1], h[6, 6] = 1.5, 2.5  # lattice cells (1, 1) (tile (0, 0)) and (6, 6) (tile (1, 1))
    grid = GrowingGrid(gm, growth)
    moved = grid.move_to(Box(4, 16, 0, 8))  # tiles i 1..3: tile (0, *) leaves
    assert moved.shift == (-4, 0) and moved.kept == Box(0, 4, 0, 8) and moved.restored == ()
    assert len(grid.store) == 1  # tile (0, 0) holds a value, tile (0, 1) nothing
    assert gm.at("h", np.array([[6.5, 6.5]]))[0] == 2.5 and np.isnan(gm.at("h", np.array([[1.5, 1.5]])))[0]
    mem = grid.memory()
    assert (mem.window_cells, mem.archived_cells, mem.cells) == (96, 16, 112)
    over = grid.overview("h", max_cells=10_000)  # window and archive: lattice [0, 16) x [0, 8)
    assert over.geometry == GridGeometry((0.0, 0.0), 1.0, (16, 8))
    assert over["h"][1, 1] == 1.5 and over["h"][6, 6] == 2.5 and np.isfinite(over["h"]).sum() == 2
    coarse = grid.overview("h", max_cells=32)  # 128 cells: every 2nd cell -> (8, 4)
    assert coarse.geometry.shape == (8, 4) and coarse["h"][3, 3] == 2.5  # sample (6, 6)
    back = grid.move_to(Box(0, 8, 0, 8))
    assert back.restored == (Box(0, 4, 0, 4),)
    assert gm["h"][1, 1] == 1.5 and gm["h"][6, 6] == 2.5 and len(grid.store) == 0


# --- the growing mapper ---------------------------------------------------------------------
RES = 1 / 16  # m: exact in binary, so both maps put every point in the same cell


def _frames(helpers, xs, y=0.0, height=1.0, patch=None):
    """Down-looking frames at (x, y) for x in ``xs``; ``patch`` (x0, x1, y0, y1) m, or a list of
    them, is labelled plants (class 1)."""
    intr = helpers.SMALL
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    patches = [] if patch is None else [patch] if np.isscalar(patch[0]) else list(patch)
    for x in xs:
        labels = None
        if patches:
            gx = x - (v - intr.cy) / intr.fy * height  # image down = map -x
            gy = y - (u - intr.cx) / intr.fx * height  # image right = map -y
            labels = np.zeros(gx.shape, np.uint8)
            for x0, x1, y0, y1 in patches:
                labels[(gx >= x0) & (gx <= x1) & (gy >= y0) & (gy <= y1)] = 1
        yield helpers.down_frame(xy=(x, y), height=height, labels=labels)


def test_growing_map_matches_a_fixed_map_over_the_same_walk(helpers):
    """Every value a growing map holds, in its window or its archive, is the fixed map's value at
    the same world position: growth moves cells, never changes them."""
    fixed = TerrainMapper(GridGeometry((-2.0, -2.0), RES, (160, 64)))  # x [-2, 8) m, y [-2, 2) m
    growth = MapGrowth((-2.0, -2.0), RES, tile_cells=8, max_cells=32)  # 0.5 m tiles, 2 m window
    growing = TerrainMapper(growth.initial((0.0, 0.0), half_size_m=0.75), growth=growth)
    first = growing.geometry
    assert first == GridGeometry((-1.0, -1.0), RES, (32, 32))  # cells [16, 48): whole tiles
    xs = np.arange(0.0, 6.01, 0.25)
    for frame, seg in _frames(helpers, xs, patch=(1.0, 1.5, -0.3, 0.3)):
        fixed.integrate(frame, seg)
        growing.integrate(frame, seg)
    assert growing.geometry != first and growing.geometry.shape[0] == 32  # it rolled along x
    assert growing.memory().archived_tiles > 0
    di, dj = fixed.geometry.cell_offset(growing.geometry)
    ni, nj = growing.geometry.shape
    for name, layer in growing.map.layers.items():
        np.testing.assert_array_equal(layer, fixed.map[name][di : di + ni, dj : dj + nj], err_msg=name)
    for name in ("elevation", "traversability", "region", "observed"):
        over = growing.overview(name)
        oi, oj = fixed.geometry.cell_offset(over.geometry)
        si, sj = over.geometry.shape
        np.testing.assert_array_equal(over[name], fixed.map[name][oi : oi + si, oj : oj + sj], err_msg=name)
    assert fixed.regions.ids() == growing.regions.ids() == [1]  # the plants patch, now archived
    assert growing.regions.info(1).size == 0  # none of its cells in the window
    assert fixed.regions.info(1).size == int((fixed.map["region"] == 1).sum()) > 0


def test_a_probe_reaches_cells_that_were_archived(helpers):
    """A region probed while its cells are archived: when they come back they take the result,
    so a collapsible patch is lethal, never the plants score it had."""
    growth = MapGrowth((-2.0, -2.0), RES, tile_cells=8, max_cells=64)  # 0.5 m tiles, 4 m window
    mapper = TerrainMapper(growth.initial((0.0, 0.0), half_size_m=0.75), growth=growth)
    out = np.arange(0.0, 6.01, 0.25)
    for frame, seg in _frames(helpers, out, patch=(0.6, 1.0, -0.3, 0.3)):
        mapper.integrate(frame, seg)
    [rid] = mapper.regions.ids()
    assert mapper.regions.info(rid).size == 0  # all of it archived
    mapper.apply_probe(rid, 0.9)  # C = 0.9 -> T = 0.1, below lethal_below 0.2
    # walk back beside it (y = 1 m: the footprint, |y - 1| <= 0.56 m, never sees the patch)
    for frame, seg in _frames(helpers, out[::-1], y=1.0):
        mapper.integrate(frame, seg)
    assert mapper.geometry.bounds[0] < 0.6 and mapper.geometry.bounds[1] < -0.3  # it holds the patch
    patch = np.array([[0.8, 0.0]])
    assert mapper.regions.at(patch[0]) == rid
    assert mapper.map.at("collapsibility", patch)[0] == pytest.approx(0.9)
    assert mapper.map.at("traversability", patch)[0] == pytest.approx(0.1)
    assert mapper.costmap(0.3).is_lethal(patch)[0]


def test_cells_of_a_region_merged_away_while_archived_come_back_under_the_current_id(helpers):
    """A small patch P (x 0.3-0.6 m, seen first: id 1) and a long strip S (x 1.2-6 m: id 2).
    Walking back, the gap between them turns out to be plants too, and S merges into P (the older
    id) while S's far end is archived with id 2; when it comes back it is region 1, with 1's
    probe result, never an id the registry does not know."""
    growth = MapGrowth((-2.0, -2.0), RES, tile_cells=8, max_cells=64)
    mapper = TerrainMapper(growth.initial((0.0, 0.0), half_size_m=0.75), growth=growth)
    p, strip, gap = (0.3, 0.6, -0.3, 0.3), (1.2, 6.0, -0.3, 0.3), (0.6, 1.2, -0.3, 0.3)
    for frame, seg in _frames(helpers, np.arange(0.0, 8.01, 0.25), patch=[p, strip]):
        mapper.integrate(frame, seg)
    assert mapper.regions.ids() == [1, 2]
    for frame, seg in _frames(helpers, np.arange(8.0, 0.49, -0.25), patch=[p, strip, gap]):
        mapper.integrate(frame, seg)
    assert mapper.regions.ids() == [1] and mapper.regions.resolve(2) == 1
    assert mapper.geometry.bounds[2] < 5.0  # S's far end is archived
    mapper.apply_probe(1, 0.9)
    for frame, seg in _frames(helpers, np.arange(0.5, 6.01, 0.25), y=1.0):  # beside S, not over it
        mapper.integrate(frame, seg)
    far = np.array([[5.0, 0.0]])
    assert mapper.regions.at(far[0]) == 1
    assert set(np.unique(mapper.map["region"])) <= {0, 1}
    assert mapper.map.at("collapsibility", far)[0] == pytest.approx(0.9)
    assert mapper.costmap(0.3).is_lethal(far)[0]


def _data_tiles(mapper: TerrainMapper) -> int:
    """Tiles holding a measurement: archived ones plus window tiles with an observed cell."""
    box = mapper.growth.box_of(mapper.geometry)
    t = mapper.growth.tile_cells
    seen = np.argwhere(mapper.observed) + (box.i0, box.j0)
    return mapper.memory().archived_tiles + len({(i // t, j // t) for i, j in seen})


def test_memory_grows_with_the_area_seen_not_the_bounding_box(helpers):
    """Two 200 m walks, a frame every metre, camera 3 m up (footprint x +- 1.264 m, y +- 1.693 m;
    default 0.05 m cells, 64-cell = 3.2 m tiles anchored at the start).

    Straight along x: x from -1.264 to 201.264 m -> tiles -1..62 (64), y +- 1.693 m -> tiles
    -1..0 (2): 128 tiles seen. Diagonal: the tiles its 201 footprints meet (counted below from the
    same footprint). Both also hold one window of at most 512 x 512 cells; the diagonal's
    bounding box is 141.4 + 2.5 m by 141.4 + 3.4 m, about 8.3 million cells."""
    height, t = 3.0, 3.2
    hx, hy = 29.5 / 70 * height, 39.5 / 70 * height  # 1.264 m, 1.693 m
    s = np.arange(0.0, 200.01, 1.0)
    straight = growing_mapper((0.0, 0.0), 0.05)
    for frame, _ in _frames(helpers, s, height=height):
        straight.integrate(frame)
    assert _data_tiles(straight) == 128
    diagonal = growing_mapper((0.0, 0.0), 0.05)
    d = s / math.sqrt(2.0)
    for x, y in zip(d, d):
        frame, _ = helpers.down_frame(xy=(x, y), height=height)
        diagonal.integrate(frame)
    expected = {(i, j) for x, y in zip(d, d)
                for i in range(math.floor((x - hx) / t), math.floor((x + hx) / t) + 1)
                for j in range(math.floor((y - hy) / t), math.floor((y + hy) / t) + 1)}
    assert _data_tiles(diagonal) == len(expected)
    a, b = straight.memory(), diagonal.memory()
    assert a.window_cells <= 512 * 512 and b.window_cells <= 512 * 512
    assert 0.8 < b.cells / a.cells < 1.5 and 0.8 < b.nbytes / a.nbytes < 1.5  # about the same
    bbox_cells = math.ceil((d[-1] + 2 * hx) / 0.05) * math.ceil((d[-1] + 2 * hy) / 0.05)
    assert b.cells < 0.2 * bbox_cells  # far less than the bounding box
