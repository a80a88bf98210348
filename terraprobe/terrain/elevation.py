"""Elevation mapping: one frame's points -> per-cell height measurements -> fused global layers.

Per-cell measurement: the **mean** height of the cell's points. The mean is the unbiased estimate
of a cell's surface under zero-mean sensor noise, which is what the Kalman update (paper Eq. 1)
assumes; the maximum would be biased upwards by about two noise sigmas in a cell with tens of
points (near cells get hundreds), and the bias would be fused as if it were signal. Obstacle edges
inside a 5 cm cell are not lost: the spread of the cell's heights is added to its variance.
Known limit: the mean height belongs to the centroid of the cell's points, not to the cell centre;
on a slope, cells that a frame covers only in part (its footprint's edge) are off by up to half a
cell times the gradient, which tilts the plane fits that include them until later frames fill the
cells in (on a 20 deg ramp, fully covered windows are within 0.3 deg, edge windows within 3 deg).

Per-cell measurement variance (m^2)::

    var = mean_k(point_var_k) + within-cell variance of the heights

where ``point_var_k`` is the depth variance of the D435 model (:func:`~terraprobe.terrain.
projection.depth_variance`) projected on the vertical, ``sigma_z^2 (dz/ddepth)^2`` with
``dz/ddepth = (p_z - camera_z) / depth``, plus :data:`HEIGHT_VARIANCE_FLOOR`. The point variances
are averaged, not divided by the point count: stereo depth errors are strongly correlated between
neighbouring pixels (the matching window), so the pixels of one cell are not independent samples.
"""

from __future__ import annotations

import numpy as np

from terraprobe.terrain.fusion import fuse_into
from terraprobe.terrain.projection import depth_variance

#: Variance (m^2) added to every point's height variance: pose and discretisation error that the
#: depth model does not cover ((5 mm)^2).
HEIGHT_VARIANCE_FLOOR: float = 0.005**2


def point_height_variance(points_z: np.ndarray, depth_m: np.ndarray, camera_z: float) -> np.ndarray:
    """Vertical variance (m^2) of each point: depth variance projected on z, plus the floor."""
    dzdd = (points_z - np.float32(camera_z)) / depth_m  # dz / d(depth), unitless
    return depth_variance(depth_m) * (dzdd * dzdd) + np.float32(HEIGHT_VARIANCE_FLOOR)


def cell_heights(
    cell: np.ndarray, heights: np.ndarray, point_variance: np.ndarray, n_cells: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-cell measurement from points (flat cell index ``cell`` in ``[0, n_cells)``).

    Returns ``count`` (n_cells,) int, ``mean`` height (m, NaN where no point) and ``variance``
    (m^2, NaN where no point), as float64 arrays.
    """
    count = np.bincount(cell, minlength=n_cells)
    h = heights.astype(np.float64)
    s1 = np.bincount(cell, weights=h, minlength=n_cells)
    s2 = np.bincount(cell, weights=h * h, minlength=n_cells)
    sv = np.bincount(cell, weights=point_variance, minlength=n_cells)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = 1.0 / count
        mean = s1 * inv
        spread = np.maximum(s2 * inv - mean * mean, 0.0)
        var = sv * inv + spread
    return count, mean, var


def fuse_elevation(
    elevation: np.ndarray, elevation_variance: np.ndarray, mean: np.ndarray, variance: np.ndarray
) -> np.ndarray:
    """Fuse one frame's per-cell measurements (NaN = none) into layer views, paper Eq. 1."""
    return fuse_into(elevation, elevation_variance, mean, variance)
