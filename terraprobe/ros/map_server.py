"""The final traversability as a Nav2 ``map_server`` map: ``map.yaml`` + ``map.pgm``.

Nav2's documented format (nav2_map_server): a YAML file naming the image, ``resolution`` (m per
pixel), ``origin`` (x, y, yaw of the lower-left pixel), ``negate``, ``occupied_thresh``,
``free_thresh`` and ``mode``. Written in ``trinary`` mode with ``negate: 0``, where a pixel of
value p reads as occupancy ``occ = (255 - p) / 255``: occupied when ``occ > occupied_thresh``,
free when ``occ < free_thresh``, unknown in between. The pixels are

- ``0`` (occ 1.0, occupied): untraversable and semi-untraversable ground (T <= 0.5): the static
  layer is the conservative reading; the graded cost is on ``/map`` in a bag
  (:mod:`terraprobe.ros.occupancy`);
- ``254`` (occ 0.004, free): traversable and semi-traversable ground (T > 0.5);
- ``205`` (occ 0.196, unknown): cells never observed.

with ``free_thresh`` 0.1 and ``occupied_thresh`` 0.65, so no pixel lies near a threshold. Image
row 0 is the map's top edge (largest y), column 0 its left edge (smallest x), one pixel per cell.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from terraprobe.terrain.grid import GridMap
from terraprobe.viz.colors import classify_traversability

__all__ = ["FREE_PIXEL", "OCCUPIED_PIXEL", "UNKNOWN_PIXEL", "map_pixels", "write_map_server"]

OCCUPIED_PIXEL, FREE_PIXEL, UNKNOWN_PIXEL = 0, 254, 205
OCCUPIED_THRESH, FREE_THRESH = 0.65, 0.1


def map_pixels(traversability: np.ndarray, lethal_below: float = 0.2) -> np.ndarray:
    """(nx, ny) traversability (i along x) -> (ny, nx) uint8 image, row 0 at the largest y."""
    classes = classify_traversability(traversability, lethal_below)
    pixels = np.full(classes.shape, UNKNOWN_PIXEL, dtype=np.uint8)
    pixels[classes <= 1] = FREE_PIXEL
    pixels[(classes == 2) | (classes == 3)] = OCCUPIED_PIXEL
    return np.ascontiguousarray(pixels.T[::-1])


def write_map_server(out_dir: Path, grid: GridMap, lethal_below: float = 0.2, stem: str = "map") -> tuple[Path, Path]:
    """Write ``<stem>.yaml`` and ``<stem>.pgm`` (binary P5) for ``grid['traversability']``;
    return both paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pixels = map_pixels(grid["traversability"], lethal_below)
    rows, cols = pixels.shape
    pgm = out_dir / f"{stem}.pgm"
    pgm.write_bytes(b"P5\n# terraprobe traversability (trinary)\n%d %d\n255\n" % (cols, rows) + pixels.tobytes())
    x0, y0 = grid.geometry.origin
    yaml = out_dir / f"{stem}.yaml"
    yaml.write_text(
        f"image: {pgm.name}\n"
        f"mode: trinary\n"
        f"resolution: {grid.geometry.resolution!r}\n"
        f"origin: [{float(x0)!r}, {float(y0)!r}, 0.0]\n"
        f"negate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\n"
        f"free_thresh: {FREE_THRESH}\n"
    )
    return yaml, pgm
