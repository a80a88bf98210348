"""Traversability -> occupancy values, Nav2's convention (``nav_msgs/OccupancyGrid``).

``-1`` unknown, ``0`` free ... ``100`` lethal. The four classes of ``map.png``
(:func:`terraprobe.viz.colors.classify_traversability`) occupy disjoint bands, so the class of
every cell can be read back from its value exactly:

=====================  ===========================  ==============================
class                  traversability T             occupancy
=====================  ===========================  ==============================
traversable            T = 1                        0
semi-traversable       0.5 < T < 1                  round(100 (1 - T)) in [1, 49]
semi-untraversable     lethal_below < T <= 0.5      round(100 (1 - T)) in [50, 99]
untraversable (lethal)  T <= lethal_below            100
unknown                NaN                          -1
=====================  ===========================  ==============================

Cell ``(i, j)`` of a :class:`~terraprobe.terrain.grid.GridMap` (i along x) is element
``j * width + i`` of the grid's row-major ``data`` (rows along y), its origin the corner of cell
(0, 0): the OccupancyGrid layout.
"""

from __future__ import annotations

import numpy as np

from terraprobe.viz.colors import classify_traversability

__all__ = ["UNKNOWN", "LETHAL", "classes_from_occupancy", "occupancy_from_traversability"]

UNKNOWN, FREE, LETHAL = -1, 0, 100
#: Inclusive occupancy band of each class of :func:`classify_traversability` (0..3).
BANDS: tuple[tuple[int, int], ...] = ((0, 0), (1, 49), (50, 99), (100, 100))


def occupancy_from_traversability(traversability: np.ndarray, lethal_below: float = 0.2) -> np.ndarray:
    """(nx, ny) traversability in [0, 1] (NaN unknown) -> (nx, ny) int8 occupancy in
    {-1} U [0, 100], each class inside its band (module table)."""
    t = np.asarray(traversability, dtype=np.float64)
    classes = classify_traversability(t, lethal_below)
    graded = np.rint(100.0 * (1.0 - np.nan_to_num(t, nan=0.0)))
    out = np.full(t.shape, UNKNOWN, dtype=np.int8)
    for cls, (lo, hi) in enumerate(BANDS):
        sel = classes == cls
        out[sel] = np.clip(graded[sel], lo, hi).astype(np.int8)
    return out


def classes_from_occupancy(occupancy: np.ndarray) -> np.ndarray:
    """Occupancy values -> the class indices of :func:`classify_traversability` (4 unknown)."""
    occ = np.asarray(occupancy, dtype=np.int16)
    out = np.full(occ.shape, 4, dtype=np.uint8)
    for cls, (lo, hi) in enumerate(BANDS):
        out[(occ >= lo) & (occ <= hi)] = cls
    return out
