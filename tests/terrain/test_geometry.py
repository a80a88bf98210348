"""Slope and roughness by least-squares plane fit over the window (paper 4.1)."""

import math

import numpy as np
import pytest

from terraprobe.terrain import plane_fit, window_cells

RES = 0.05


def test_window_cells():
    assert window_cells(0.25, 0.05) == 5
    assert window_cells(0.2, 0.05) == 5  # 4 -> next odd
    assert window_cells(0.05, 0.05) == 3  # at least 3


@pytest.mark.parametrize("deg", [10.0, 20.0])
@pytest.mark.parametrize("axis", ["x", "y", "diag"])
def test_ramp_slope(deg, axis):
    # z = tan(a) * (direction . xy): a plane, so the fit is exact and the roughness 0
    i, j = np.meshgrid(np.arange(40) * RES, np.arange(30) * RES, indexing="ij")
    d = {"x": i, "y": j, "diag": (i + j) / math.sqrt(2)}[axis]
    z = (math.tan(math.radians(deg)) * d).astype(np.float32)
    fit = plane_fit(z, RES, 5)
    inner = fit.slope[2:-2, 2:-2]
    assert np.all(np.abs(np.degrees(inner) - deg) < 1.0)
    assert np.all(fit.roughness[2:-2, 2:-2] < 1e-3)


def test_ramp_with_holes():
    # a third of the cells unknown: the fit uses the valid ones, slope still exact
    rng = np.random.default_rng(1)
    i, _ = np.meshgrid(np.arange(40) * RES, np.arange(40) * RES, indexing="ij")
    z = (math.tan(math.radians(20)) * i).astype(np.float32)
    z[rng.random(z.shape) < 0.33] = np.nan
    fit = plane_fit(z, RES, 5)
    ok = np.isfinite(fit.slope)
    assert ok.sum() > 0.5 * np.isfinite(z).sum()
    assert np.all(np.abs(np.degrees(fit.slope[ok]) - 20.0) < 1.0)
    assert np.all(np.isnan(fit.slope[np.isnan(z)]))  # no elevation, no slope


def test_flat_noise_roughness():
    # roughness = std of heights about the window's LS plane with N - 3 dof: E[roughness^2] = sigma^2
    # for i.i.d. N(0, sigma^2) heights, so the RMS over cells should be sigma (0.02 m) within 10 %
    rng = np.random.default_rng(2)
    sigma = 0.02
    z = rng.normal(0.0, sigma, size=(120, 120)).astype(np.float32)
    fit = plane_fit(z, RES, 5)
    inner = fit.roughness[2:-2, 2:-2]
    assert math.sqrt(np.mean(inner**2)) == pytest.approx(sigma, rel=0.1)
    assert np.median(inner) == pytest.approx(sigma, rel=0.1)


def test_sparse_or_empty_windows_are_unknown():
    z = np.full((10, 10), np.nan, np.float32)
    z[5, 5] = 0.0
    z[5, 6] = 0.0
    fit = plane_fit(z, RES, 5)
    assert np.isnan(fit.slope).all() and np.isnan(fit.roughness).all()
    assert np.isnan(plane_fit(np.full((4, 4), np.nan, np.float32), RES, 5).slope).all()
    line = np.full((10, 10), np.nan, np.float32)
    line[5, :] = 0.1  # collinear cells: no plane
    assert np.isnan(plane_fit(line, RES, 5).slope).all()


def test_variances_are_positive_with_elevation_variance():
    z = np.zeros((20, 20), np.float32)
    fit = plane_fit(z, RES, 5, np.full((20, 20), 1e-4, np.float32))
    assert np.all(fit.slope_variance[2:-2, 2:-2] > 0) and np.all(fit.roughness_variance[2:-2, 2:-2] > 0)
