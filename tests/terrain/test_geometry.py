"""Slope and roughness by least-squares plane fit over the window (paper 4.1)."""

import math

import numpy as np
import pytest

from terraprobe.terrain import ground_plane_fit, plane_fit, window_cells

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


def test_vegetation_heights_enter_no_plane_fit():
    """Ground rising 0.1 m per m along x (slope atan 0.1 = 0.0997 rad), and a bush 0.3 m tall
    on it over rows i = 20..39 (vegetation). A plane through every cell reads the bush's edge as
    a 0.3 m wall: steep and rough, in the bush and on the ground beside it. On the ground alone,
    a cell whose 7 x 7 window holds at least 15 ground cells (0.3 of 49: three rows), in the bush
    or beside it, takes the ground's plane (slope 0.0997 rad, roughness 0). Rows 21, 22, 37 and
    38 hold two ground rows or one, and keep the plane through every cell (the map judges them by
    their class); so do the rows deep in the bush, where that plane is the bush's flat top."""
    k = 7
    x = np.arange(60) * RES
    z = np.tile((0.1 * x)[:, None], (1, 30)).astype(np.float32)
    bush = np.zeros(z.shape, dtype=bool)
    bush[20:40] = True
    z[bush] += 0.3
    every = plane_fit(z, RES, k)
    ground = ground_plane_fit(z, RES, k, None, bush)
    for i in (17, 18, 19, 20, 39, 40, 41, 42):  # the bush's edge rows and the ground beside them
        assert every.slope[i, 15] > 0.3 and every.roughness[i, 15] > 0.03  # 0.50 to 0.95 rad here
        assert ground.slope[i, 15] == pytest.approx(math.atan(0.1), abs=1e-4)
        assert ground.roughness[i, 15] == pytest.approx(0.0, abs=1e-4)
    for i in (21, 22, 37, 38, 26, 30, 33):
        assert ground.slope[i, 15] == every.slope[i, 15] and ground.roughness[i, 15] == every.roughness[i, 15]
    assert ground.slope[30, 15] == pytest.approx(math.atan(0.1), abs=1e-4)
    assert np.array_equal(ground_plane_fit(z, RES, k, None, np.zeros_like(bush)).slope, every.slope, equal_nan=True)
