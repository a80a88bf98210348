"""Step height (terraprobe.terrain.step), against spans worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.terrain.step import step_height

K = 5  # a 0.25 m window at 0.05 m cells
RES = 0.05


def _step(z, var=None, exclude=None, gx=None, gy=None):
    """The step with the plane's gradient given (default: flat, as over level ground)."""
    zero = np.zeros_like(z)
    return step_height(z, zero if var is None else var, K, RES, zero if gx is None else gx,
                       zero if gy is None else gy, exclude)


def _flat(n: int = 15) -> np.ndarray:
    return np.zeros((n, n), dtype=np.float32)


def test_a_box_makes_a_step_within_half_a_window_of_its_edge():
    z = _flat()
    z[7, 7] = 0.10  # one 5 cm cell 10 cm high
    step = _step(z)
    near = np.zeros(z.shape, dtype=bool)
    near[5:10, 5:10] = True  # every cell whose 5 x 5 window holds (7, 7)
    assert step[near] == pytest.approx(0.10)
    assert np.all(step[~near] == 0.0)


def test_measurement_noise_is_allowed_for():
    z = _flat()
    z[7, 7] = 0.10
    var = np.full(z.shape, 1e-4, dtype=np.float32)  # 1 cm std everywhere
    step = _step(z, var)
    assert step[7, 7] == pytest.approx(0.10 - 2.0 * math.sqrt(2 * 1e-4), abs=1e-6)
    assert step[0, 0] == 0.0  # no span: no step, never negative


def test_a_ramp_has_no_step_about_its_plane():
    i = np.arange(15, dtype=np.float32)[:, None] * np.ones((1, 15), dtype=np.float32)
    z = 0.364 * RES * i  # a 20 deg ramp along x: 1.8 cm a cell
    flat = _step(z)
    assert flat[7, 7] == pytest.approx(4 * 0.364 * RES, abs=1e-5)  # against level: the window's rise
    along = _step(z, gx=np.full_like(z, 0.364))
    assert along[7, 7] == pytest.approx(0.0, abs=1e-5)  # about the fitted plane: none
    z2 = z.copy()
    z2[7, 7] += 0.06  # a 6 cm rock on the ramp stands out of its plane
    assert _step(z2, gx=np.full_like(z, 0.364))[7, 7] == pytest.approx(0.06, abs=1e-5)


def test_unknown_and_see_through_cells_are_left_out():
    z = _flat()
    z[3:6, 3:6] = 0.30  # blade tops of a plant
    z[10, 10] = np.nan
    plants = np.zeros(z.shape, dtype=bool)
    plants[3:6, 3:6] = True
    step = _step(z, exclude=plants)
    assert np.isnan(step[4, 4]) and np.isnan(step[10, 10])
    assert np.nanmax(step) == 0.0  # the ground around the plant is flat
    unexcluded = _step(z)
    assert unexcluded[6, 6] == pytest.approx(0.30)


def test_the_rim_of_a_plant_is_left_out_with_it():
    from terraprobe.terrain.step import SEE_THROUGH_FRINGE_CELLS, see_through_fringe

    plants = np.zeros((15, 15), dtype=bool)
    plants[5:8, 5:8] = True
    rim = see_through_fringe(plants)
    n = SEE_THROUGH_FRINGE_CELLS
    assert rim[5 - n:8 + n, 5 - n:8 + n].all() and rim.sum() == (3 + 2 * n) ** 2
    z = _flat()
    z[4, 6] = 0.15  # a silhouette pixel's height just outside the patch, labelled ground
    assert _step(z, exclude=rim)[2, 6] == 0.0 and np.isnan(_step(z, exclude=rim)[4, 6])
    assert _step(z)[2, 6] == pytest.approx(0.15)
