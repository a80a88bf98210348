"""map.png: colours at known cells, orientation (x right, y up), path and trajectory pixels."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("PIL")
from PIL import Image  # noqa: E402

from terraprobe.terrain.grid import GridGeometry, GridMap  # noqa: E402
from terraprobe.viz import colors  # noqa: E402
from terraprobe.viz.png import (  # noqa: E402
    PATH_COLOUR,
    TRAJECTORY_COLOUR,
    colorize_traversability,
    map_layout,
    save_map_png,
)

GREEN, DARK_GREEN, BROWN, RED, GREY = (colors.TRAVERSABLE, colors.SEMI_TRAVERSABLE,
                                       colors.SEMI_UNTRAVERSABLE, colors.UNTRAVERSABLE, colors.UNKNOWN)

# 4 m x 3 m at 0.1 m: cells (40, 30), origin (-1, -2).
GEOM = GridGeometry((-1.0, -2.0), 0.1, (40, 30))


def hand_map() -> GridMap:
    m = GridMap(GEOM)
    t = m.add("traversability", 1.0)
    t[0:10, 20:30] = 0.7  # top left (high y): semi-traversable
    t[10:20, 0:10] = 0.35  # bottom: semi-untraversable
    t[20:30, 0:10] = 0.1  # lethal (<= 0.2)
    t[30:40, 0:5] = 0.0  # untraversable
    t[30:40, 20:30] = np.nan  # unknown (top right)
    return m


def expected_px(i: int, j: int, lay) -> tuple[int, int]:
    """Centre pixel of cell (i, j) computed by hand: column grows with x, row falls with y."""
    nx, ny = GEOM.shape
    ppc = lay.px_per_cell
    return (int(lay.left + (i + 0.5) * ppc), int(lay.top + (ny - j - 0.5) * ppc))


@pytest.fixture()
def rendered(tmp_path):
    out = save_map_png(tmp_path / "sub" / "map.png", hand_map(), lethal_below=0.2, title="hand")
    return out, np.asarray(Image.open(out).convert("RGB")), map_layout(GEOM, lethal_below=0.2)


def test_writes_png_and_returns_path(rendered):
    out, img, lay = rendered
    assert out.is_file() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert img.shape[1] == lay.canvas[0] and img.shape[0] == lay.canvas[1]
    assert lay.width == 40 * lay.px_per_cell and lay.height == 30 * lay.px_per_cell


@pytest.mark.parametrize(
    "ij, colour",
    [((35, 15), GREEN), ((5, 25), DARK_GREEN), ((15, 5), BROWN), ((25, 5), RED), ((35, 2), RED),
     ((35, 25), GREY)],
)
def test_cell_colours(rendered, ij, colour):
    _, img, lay = rendered
    u, v = expected_px(*ij, lay)
    assert lay.cell_px(*ij) == (u, v)
    assert tuple(img[v, u]) == colour


def test_y_up_x_right(rendered):
    _, img, lay = rendered
    # The semi-traversable block lies at high y and low x: top-left of the map picture.
    u, v = lay.cell_px(5, 25)
    assert v < lay.top + lay.height / 2 and u < lay.left + lay.width / 2
    assert tuple(img[lay.top + 2, lay.left + 2]) == DARK_GREEN
    assert tuple(img[lay.top + lay.height - 3, lay.left + 2]) == GREEN  # low y, low x: traversable
    # Unknown block at high x, high y: top-right corner.
    assert tuple(img[lay.top + 2, lay.left + lay.width - 3]) == GREY
    # to_px: metres -> pixels agrees with the cell centres.
    x, y = GEOM.cell_to_world(np.array([[5, 25]]))[0]
    assert np.allclose(lay.to_px([[x, y]])[0], [lay.left + 5.5 * lay.px_per_cell,
                                                  lay.top + 4.5 * lay.px_per_cell])


def test_path_and_trajectory_pixels(tmp_path):
    path = np.array([[-0.5, -0.45], [2.5, -0.45]])  # horizontal, through cell row j = 15
    traj = np.array([[0.55, -1.5], [0.55, 0.8]])  # vertical, through cell column i = 15
    out = save_map_png(tmp_path / "map.png", hand_map(), planned_path=path, trajectory=traj)
    img = np.asarray(Image.open(out).convert("RGB"))
    lay = map_layout(GEOM)
    for x in (0.0, 1.0, 2.0):
        u, v = lay.to_px([[x, -0.45]])[0]
        assert tuple(img[int(v), int(u)]) == PATH_COLOUR
    for y in (-1.0, 0.5):
        u, v = lay.to_px([[0.55, y]])[0]
        assert tuple(img[int(v), int(u)]) == TRAJECTORY_COLOUR
    # Trajectory is drawn on top where they cross; away from both lines the map is untouched.
    u, v = lay.to_px([[0.55, -0.45]])[0]
    assert tuple(img[int(v), int(u)]) == TRAJECTORY_COLOUR
    u, v = lay.to_px([[1.5, 0.5]])[0]
    assert tuple(img[int(v), int(u)]) == GREEN
    # Beyond the path's end (x > 2.5) nothing purple.
    u, v = lay.to_px([[2.8, -0.45]])[0]
    assert tuple(img[int(v), int(u)]) == GREEN


def test_markers(tmp_path):
    probes = [{"at": [0.0, 0.0], "collapsibility": 0.9}, {"at": [2.0, 0.0], "collapsibility": None}]
    out = save_map_png(tmp_path / "map.png", hand_map(), probes=probes, start=(-0.5, -1.0),
                       goal=(2.5, 0.5), goal_tolerance=0.3)
    img = np.asarray(Image.open(out).convert("RGB"))
    lay = map_layout(GEOM)

    def at(x, y):
        u, v = lay.to_px([[x, y]])[0]
        return tuple(img[int(v), int(u)])

    assert at(0.0, 0.0) == colors.collapsibility_colour(0.9)
    assert at(2.0, 0.0) == GREY
    assert at(-0.5, -1.0) == (255, 255, 255)
    assert at(2.5, 0.5) == (255, 200, 0)


def test_colour_classes_at_boundaries():
    t = np.array([1.0, 0.9995, 0.99, 0.51, 0.5, 0.3, 0.2, 0.0, -0.1, np.nan, 1.5])
    got = [tuple(c) for c in colorize_traversability(t, lethal_below=0.2)]
    assert got == [GREEN, GREEN, DARK_GREEN, DARK_GREEN, BROWN, BROWN, RED, RED, RED, GREY, GREEN]
    # lethal_below = 0 still paints 0 red; shape is kept elementwise.
    assert tuple(colorize_traversability(np.array([0.0]), 0.0)[0]) == RED
    assert colorize_traversability(np.ones((3, 4)), 0.2).shape == (3, 4, 3)


def test_sizes_for_small_and_large_maps():
    lay16 = map_layout(GridGeometry.from_bounds((-1, -4, 15, 4), 0.05))  # 320 x 160 cells
    assert lay16.px_per_cell >= 4 and lay16.width <= 2000
    big = map_layout(GridGeometry((0.0, 0.0), 0.05, (1000, 1000)))
    assert big.px_per_cell == 2 and big.width == big.height == 2000
    huge = map_layout(GridGeometry((0.0, 0.0), 0.05, (4000, 1000)))
    assert huge.width <= 2000 and huge.height >= 1


def test_large_map_renders_quickly(tmp_path):
    import time

    g = GridGeometry((0.0, 0.0), 0.05, (1000, 1000))
    m = GridMap(g)
    m.add("traversability", 0.6)[:, 500:] = np.nan
    t0 = time.perf_counter()
    out = save_map_png(tmp_path / "big.png", m, trajectory=np.cumsum(np.full((500, 2), 0.05), 0))
    assert time.perf_counter() - t0 < 5.0
    w, h = Image.open(out).size
    assert w <= 2200 and h <= 2300


def test_missing_map_or_layer_still_writes(tmp_path):
    out = save_map_png(tmp_path / "a.png", None, trajectory=[[0, 0], [1, 1]], start=(0, 0))
    assert out.is_file()
    m = GridMap(GEOM)
    m.add("elevation", 0.0)
    out = save_map_png(tmp_path / "b.png", m, probes=[{"at": [0, 0], "collapsibility": math.nan}])
    img = np.asarray(Image.open(out).convert("RGB"))
    lay = map_layout(GEOM)
    u, v = lay.cell_px(2, 2)
    assert tuple(img[v, u]) == GREY


def test_scalar_ramp_ends_middle_and_nan():
    # the ramp's stops (viridis-like): the range's ends take the first and last stop, its middle
    # the middle stop (2 of 0..4), values outside clamp, NaN is transparent
    got = colors.colorize_scalar(np.array([0.0, 5.0, 10.0, -3.0, 42.0, np.nan]), 0.0, 10.0)
    assert [tuple(c) for c in got[:, :3]] == [(68, 1, 84), (33, 145, 140), (253, 231, 37), (68, 1, 84),
                                            (253, 231, 37), (68, 1, 84)]
    assert got[:, 3].tolist() == [255, 255, 255, 255, 255, 0]
    # between stops 1 (59, 82, 139) and 2 (33, 145, 140), a quarter of the way (s = 0.375 of the
    # range -> 1.5 stops): the mean of the two, within the 256-level quantisation
    mid = colors.colorize_scalar(np.array([3.75]), 0.0, 10.0)[0, :3].astype(int)
    assert np.abs(mid - np.array([46, 113.5, 139.5])).max() <= 1.5
    # default range: the finite data's min and max
    auto = colors.colorize_scalar(np.array([[2.0, np.nan], [4.0, 3.0]]))
    assert tuple(auto[0, 0, :3]) == (68, 1, 84) and tuple(auto[1, 0, :3]) == (253, 231, 37)
