"""Occupancy values and the Nav2 map_server files, checked against hand-worked values and a
reader written from Nav2's documented map format (not the writer's own code)."""

from __future__ import annotations

import math

import numpy as np
import yaml

from terraprobe.ros.map_server import write_map_server
from terraprobe.ros.occupancy import classes_from_occupancy, occupancy_from_traversability
from terraprobe.terrain.grid import GridGeometry, GridMap
from terraprobe.viz.colors import classify_traversability


def test_occupancy_bands_by_hand():
    t = np.array([1.0, 0.75, 0.51, 0.5, 0.3, 0.21, 0.2, 0.0, np.nan])
    # 100 (1 - T) rounded, held inside each class's band; lethal (T <= 0.2) is 100, unknown -1
    assert occupancy_from_traversability(t, 0.2).tolist() == [0, 25, 49, 50, 70, 79, 100, 100, -1]


def test_classes_read_back_exactly():
    rng = np.random.default_rng(3)
    t = rng.uniform(0, 1, (60, 40)).astype(np.float32)
    t[rng.uniform(size=t.shape) < 0.1] = np.nan
    t[rng.uniform(size=t.shape) < 0.1] = 1.0
    for lethal in (0.1, 0.2, 0.35):
        occ = occupancy_from_traversability(t, lethal)
        assert occ.dtype == np.int8 and occ.min() >= -1 and occ.max() <= 100
        np.testing.assert_array_equal(classes_from_occupancy(occ), classify_traversability(t, lethal))


def read_nav2_map(yaml_path):
    """Nav2 map_server's documented loading: occ = (255 - p) / 255 for negate 0 (p / 255 for
    negate 1); trinary: occ > occupied_thresh -> 100, occ < free_thresh -> 0, else -1. Image
    row 0 is the top; the lower-left pixel sits at ``origin``. Returns (meta, occupancy[row, col])."""
    meta = yaml.safe_load(yaml_path.read_text())
    raw = (yaml_path.parent / meta["image"]).read_bytes()
    tokens, pos = [], 0
    while len(tokens) < 4:  # P5 header: magic, width, height, maxval; '#' starts a comment
        while raw[pos:pos + 1].isspace():
            pos += 1
        if raw[pos:pos + 1] == b"#":
            pos = raw.index(b"\n", pos) + 1
            continue
        end = pos
        while not raw[end:end + 1].isspace():
            end += 1
        tokens.append(raw[pos:end].decode())
        pos = end
    pos += 1  # one whitespace byte before the pixels
    assert tokens[0] == "P5" and tokens[3] == "255"
    width, height = int(tokens[1]), int(tokens[2])
    pixels = np.frombuffer(raw[pos:pos + width * height], dtype=np.uint8).reshape(height, width)
    shade = pixels / 255.0
    occ = shade if meta["negate"] else 1.0 - shade
    assert meta["mode"] == "trinary"
    out = np.full(pixels.shape, -1, dtype=int)
    out[occ > meta["occupied_thresh"]] = 100
    out[occ < meta["free_thresh"]] = 0
    return meta, out


def test_map_server_files_follow_nav2_format(tmp_path):
    grid = GridMap(GridGeometry((-1.0, 2.0), 0.5, (3, 2)))
    # T[i, j], i along x, j along y
    grid["traversability"] = np.array([[1.0, np.nan], [0.3, 0.75], [0.1, 1.0]], dtype=np.float32)
    yaml_path, pgm_path = write_map_server(tmp_path, grid, lethal_below=0.2)
    assert yaml_path.name == "map.yaml" and pgm_path.name == "map.pgm"
    meta, occ = read_nav2_map(yaml_path)
    assert meta["resolution"] == 0.5
    assert meta["origin"] == [-1.0, 2.0, 0.0]
    assert occ.shape == (2, 3)  # rows along y, columns along x
    # the bottom row (largest row index) is j = 0; the top row j = 1
    cell = lambda i, j: occ[1 - j, i]  # noqa: E731
    assert cell(0, 0) == 0  # T = 1: free
    assert cell(0, 1) == -1  # never observed: unknown
    assert cell(1, 0) == 100  # T = 0.3, semi-untraversable: occupied (the conservative reading)
    assert cell(1, 1) == 0  # T = 0.75, semi-traversable: free
    assert cell(2, 0) == 100  # T = 0.1, lethal
    assert cell(2, 1) == 0
    # the lower-left pixel's centre is half a cell from the origin: cell (0, 0)'s centre
    x, y = meta["origin"][0] + 0.5 * meta["resolution"], meta["origin"][1] + 0.5 * meta["resolution"]
    assert math.isclose(x, grid.geometry.cell_to_world(np.array([[0, 0]]))[0, 0])
    assert math.isclose(y, grid.geometry.cell_to_world(np.array([[0, 0]]))[0, 1])


def test_no_pixel_sits_near_a_threshold():
    from terraprobe.ros.map_server import FREE_PIXEL, FREE_THRESH, OCCUPIED_PIXEL, OCCUPIED_THRESH, UNKNOWN_PIXEL

    for pixel in (FREE_PIXEL, UNKNOWN_PIXEL, OCCUPIED_PIXEL):
        occ = (255 - pixel) / 255.0  # negate 0
        assert min(abs(occ - FREE_THRESH), abs(occ - OCCUPIED_THRESH)) > 0.05, pixel
