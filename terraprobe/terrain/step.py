"""Step height (m): how far the ground rises or falls within a window around each cell, the
criterion a legged robot's traversability adds to slope and roughness (Wermelinger et al. 2016;
the paper's earlier work, Haddeler et al. 2020, segments steps the same way).

For every observed cell, over the valid cells of the ``k x k`` window centred on it,
``step = max(r) - min(r) - STEP_NOISE_SIGMAS * sqrt(2 * max(var))``, floored at 0, where ``r`` is
each cell's height above the plane fitted to that window (:mod:`.geometry`; ``var`` the fused
elevation variance, m^2): the span of the heights about the plane, less what the noisiest two
cells' measurement noise could explain. A smooth ramp has no step (its slope is judged by the
slope criterion); a field of rocks as high as a leg can lift has a low roughness and a gentle
slope, since a plane averages it out, but a step that trips the gait.

Cells with evidence of a class the map scores by class (the mapper passes every semantic class:
for plants the camera sees blade tops, not the ground) are left out of every window
(``exclude``), and so are the cells within
:data:`SEE_THROUGH_FRINGE_CELLS` of them (:func:`see_through_fringe`): depth pixels on a blade's
silhouette fall between blade and ground and the segmenter labels them ground, so a plant's rim
holds heights that are neither. Those cells are judged by their class (Algorithm 1's semantic
branch), their probe, slope and roughness, not by the step. A cell whose own elevation is
unknown or excluded has no step (NaN).
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import maximum_filter

#: Noise allowance: a span within this many standard deviations of two cells' noise is no step.
STEP_NOISE_SIGMAS: float = 2.0

#: Least class probability at which a cell's height is taken for the class's (not the ground's).
SEE_THROUGH_EVIDENCE: float = 0.05

#: Cells (Chebyshev distance) around see-through evidence whose heights are left out too.
SEE_THROUGH_FRINGE_CELLS: int = 2


def see_through_fringe(evidence: np.ndarray) -> np.ndarray:
    """``evidence`` (bool) grown by :data:`SEE_THROUGH_FRINGE_CELLS` cells in every direction."""
    if not evidence.any():
        return evidence
    return maximum_filter(evidence, size=2 * SEE_THROUGH_FRINGE_CELLS + 1, mode="constant", cval=False)


def step_height(elevation: np.ndarray, variance: np.ndarray, k: int, resolution: float,
                gradient_x: np.ndarray, gradient_y: np.ndarray, exclude: np.ndarray | None = None) -> np.ndarray:
    """Per cell of ``elevation`` (m, NaN unknown): the step (m) in its ``k x k`` window about the
    window's plane of gradient (``gradient_x``, ``gradient_y``) (m/m, NaN: no plane, taken as
    flat); NaN where the cell is unknown or excluded. ``variance`` in m^2, ``resolution`` in m."""
    valid = np.isfinite(elevation)
    if exclude is not None:
        valid &= ~exclude
    out = np.full(elevation.shape, np.nan, dtype=np.float32)
    if not valid.any():
        return out
    h = k // 2
    z = np.pad(np.where(valid, elevation, np.nan).astype(np.float32), h, constant_values=np.nan)
    bx = np.nan_to_num(gradient_x, nan=0.0).astype(np.float32) * np.float32(resolution)
    by = np.nan_to_num(gradient_y, nan=0.0).astype(np.float32) * np.float32(resolution)
    hi = np.full(elevation.shape, -np.inf, dtype=np.float32)
    lo = np.full(elevation.shape, np.inf, dtype=np.float32)
    ni, nj = elevation.shape
    for di in range(-h, h + 1):
        for dj in range(-h, h + 1):
            r = z[h + di:h + di + ni, h + dj:h + dj + nj] - (bx * di + by * dj)  # height above the plane
            np.fmax(hi, r, out=hi)  # fmax/fmin skip NaN (cells that are unknown or excluded)
            np.fmin(lo, r, out=lo)
    var = np.where(valid & np.isfinite(variance), variance, 0.0).astype(np.float32)
    noisiest = maximum_filter(var, size=k, mode="constant", cval=0.0)
    span = hi[valid] - lo[valid] - STEP_NOISE_SIGMAS * np.sqrt(2.0 * noisiest[valid])
    out[valid] = np.maximum(span, 0.0)
    return out
