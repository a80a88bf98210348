"""Slope and roughness from the elevation layer (paper 4.1), by a least-squares plane per window.

For every cell with an elevation, the plane ``z = a + b x + c y`` is fitted by least squares to the
valid cells of the ``k x k`` window centred on it (``k`` = the odd cell count nearest
``terrain.geometry.window`` m). Window sums come from box filters of the moments
(``scipy.ndimage.uniform_filter`` of ``m``, ``m x``, ``m y``, ``z``, ``x z``, ... with ``m`` the
valid mask and NaN heights set to 0), so invalid cells drop out by their count. No Python loops.

- ``slope`` (rad): the angle between the plane's normal and the vertical, ``atan(|(b, c)|)``.
- ``roughness`` (m): the standard deviation of the window's cell heights about that plane,
  ``sqrt(SSR / (N - 3))`` with ``N`` valid cells (3 plane parameters), so that on a flat patch with
  i.i.d. Gaussian height noise of std ``sigma`` ``E[roughness^2] = sigma^2`` exactly.

A cell's slope and roughness are NaN when it has no elevation, when its window holds fewer than
``max(4, MIN_VALID_FRACTION k^2)`` valid cells, or when those cells are collinear. Cells left out
(``exclude``: the mapper leaves out vegetation) count as invalid in every window, but a cell left
out that has an elevation still gets its window's plane.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.ndimage import uniform_filter

#: Least fraction of a window's cells that must have an elevation to fit a plane.
MIN_VALID_FRACTION: float = 0.3


def window_cells(window_m: float, resolution: float) -> int:
    """Odd number of cells (>= 3) closest to a window side of ``window_m`` m."""
    k = int(round(window_m / resolution))
    k = max(3, k)
    return k if k % 2 == 1 else k + 1


class PlaneFit(NamedTuple):
    """Per-cell plane-fit results (arrays of the input's shape, NaN where unknown)."""

    slope: np.ndarray  # rad
    roughness: np.ndarray  # m
    slope_variance: np.ndarray  # rad^2 (first order, from the elevation variance)
    roughness_variance: np.ndarray  # m^2 (first order)
    gradient_x: np.ndarray  # m/m, the plane's dz/dx (along the grid's first axis)
    gradient_y: np.ndarray  # m/m, dz/dy


def plane_fit(
    elevation: np.ndarray,
    resolution: float,
    k: int,
    elevation_variance: np.ndarray | None = None,
    exclude: np.ndarray | None = None,
) -> PlaneFit:
    """Slope (rad) and roughness (m) of every cell of ``elevation`` (m, NaN = unknown).

    ``exclude`` (bool): cells whose heights enter no window (vegetation: blade tops, not the
    ground); they still get the plane of the cells round them, the ground estimate.
    Cells near the array's edge see a truncated window (outside counts as unknown). Variances are
    first-order: with ``s2`` the mean elevation variance in the window,
    ``var(b), var(c) ~ s2 / (N var(x))``, ``var(slope) ~ (var(b) + var(c)) / 2 / (1 + g^2)^2``
    (``g`` the gradient), ``var(roughness) ~ (roughness^2 + s2) / (2 (N - 3))``.
    """
    own = np.isfinite(elevation)
    m = own if exclude is None else own & ~exclude
    nan = np.full(elevation.shape, np.nan, dtype=np.float32)
    if not m.any():
        return PlaneFit(nan, nan.copy(), nan.copy(), nan.copy(), nan.copy(), nan.copy())
    mf = m.astype(np.float64)
    z0 = float(np.mean(elevation[m]))
    z = np.where(m, elevation.astype(np.float64) - z0, 0.0)
    ni, nj = elevation.shape
    x = ((np.arange(ni, dtype=np.float64) - ni / 2) * resolution)[:, None] * mf
    y = ((np.arange(nj, dtype=np.float64) - nj / 2) * resolution)[None, :] * mf

    def box(a: np.ndarray) -> np.ndarray:
        return uniform_filter(a, size=k, mode="constant", cval=0.0)

    n = box(mf)
    with np.errstate(invalid="ignore", divide="ignore"):
        count = n * (k * k)
        ok = own & (count >= max(4.0, MIN_VALID_FRACTION * k * k) - 1e-6)
        inv = np.where(ok, 1.0 / np.where(ok, n, 1.0), np.nan)
        mx, my, mz = box(x) * inv, box(y) * inv, box(z) * inv
        cxx = box(x * x) * inv - mx * mx
        cyy = box(y * y) * inv - my * my
        cxy = box(x * y) * inv - mx * my
        cxz = box(x * z) * inv - mx * mz
        cyz = box(y * z) * inv - my * mz
        czz = box(z * z) * inv - mz * mz
        det = cxx * cyy - cxy * cxy
        ok &= det > 1e-9 * (cxx + cyy) ** 2 + 1e-30
        b = (cyy * cxz - cxy * cyz) / det
        c = (cxx * cyz - cxy * cxz) / det
        g2 = b * b + c * c
        slope = np.arctan(np.sqrt(g2))
        dof = np.maximum(count - 3.0, 1.0)
        ssr_n = np.maximum(czz - b * cxz - c * cyz, 0.0)  # mean squared residual
        rough2 = ssr_n * count / dof
        roughness = np.sqrt(rough2)
        if elevation_variance is not None:
            s2 = box(np.where(m, elevation_variance, 0.0)) * inv
            var_g = 0.5 * s2 / count * (1.0 / cxx + 1.0 / cyy)
            slope_var = var_g / (1.0 + g2) ** 2
            rough_var = (rough2 + s2) / (2.0 * dof)
        else:
            slope_var = rough_var = np.full(elevation.shape, np.nan)
    out = [np.where(ok, a, np.nan).astype(np.float32) for a in (slope, roughness, slope_var, rough_var, b, c)]
    return PlaneFit(*out)


def ground_plane_fit(
    elevation: np.ndarray,
    resolution: float,
    k: int,
    elevation_variance: np.ndarray | None,
    vegetation: np.ndarray,
) -> PlaneFit:
    """:func:`plane_fit` on the ground alone: the heights of ``vegetation`` cells (bool: blade
    tops and leaves, which a plane through them reads as steep and rough) enter no window, and
    every cell takes the plane of the ground cells round it. Where a window holds too little
    ground (inside a bush, whose class the map judges it by), the plane through every cell."""
    if not vegetation.any():
        return plane_fit(elevation, resolution, k, elevation_variance)
    ground = plane_fit(elevation, resolution, k, elevation_variance, exclude=vegetation)
    missing = np.isnan(ground.slope) & np.isfinite(elevation)
    if not missing.any():
        return ground
    every = plane_fit(elevation, resolution, k, elevation_variance)
    return PlaneFit(*(np.where(missing, a, g) for g, a in zip(ground, every)))
