"""Paper Eq. 1, every branch, expectations worked by hand."""

import numpy as np
import pytest

from terraprobe.terrain import fuse, fuse_into


def test_prior_and_measurement():
    # mu = (r mu0 + p z) / (p + r) = (4 * 1 + 1 * 3) / 5 = 1.4 ; var = p r / (p + r) = 4 / 5 = 0.8
    m, v = fuse(1.0, 1.0, 3.0, 4.0)
    assert m == pytest.approx(1.4) and v == pytest.approx(0.8)


def test_equal_variances_average_and_halve():
    # p = r = 2: mu = (2 * 0 + 2 * 1) / 4 = 0.5 ; var = 4 / 4 = 1 = half of 2
    m, v = fuse(np.array([0.0]), np.array([2.0]), np.array([1.0]), 2.0)
    assert m[0] == pytest.approx(0.5) and v[0] == pytest.approx(1.0)


def test_no_prior_takes_measurement():
    m, v = fuse(np.array([np.nan, 5.0]), np.array([np.nan, np.nan]), np.array([2.0, 3.0]), np.array([0.3, 0.4]))
    # NaN mean or NaN variance = no prior: take the measurement and its variance
    np.testing.assert_allclose(m, [2.0, 3.0])
    np.testing.assert_allclose(v, [0.3, 0.4])


def test_nan_measurement_keeps_prior():
    m, v = fuse(np.array([1.0, 1.0, np.nan]), np.array([0.5, 0.5, np.nan]),
                np.array([np.nan, 2.0, np.nan]), np.array([0.1, np.inf, 0.1]))
    np.testing.assert_array_equal(m[:2], [1.0, 1.0])  # NaN measurement, inf variance: no update
    np.testing.assert_array_equal(v[:2], [0.5, 0.5])
    assert np.isnan(m[2]) and np.isnan(v[2])  # nothing in, nothing out


def test_exact_measurement_and_exact_prior():
    # r = 0: mu = (0 * mu0 + p z) / p = z, var 0 ; p = r = 0: 0/0 -> take the measurement
    m, v = fuse(np.array([1.0, 1.0]), np.array([1.0, 0.0]), np.array([2.0, 3.0]), 0.0)
    np.testing.assert_array_equal(m, [2.0, 3.0])
    np.testing.assert_array_equal(v, [0.0, 0.0])


def test_in_place_on_views_and_float32():
    mean = np.full((3, 3), np.nan, np.float32)
    var = np.full((3, 3), np.nan, np.float32)
    meas = np.full((2, 2), np.nan, np.float32)
    meas[0, 0] = 7.0
    took = fuse_into(mean[1:, 1:], var[1:, 1:], meas, 0.25)
    assert took.sum() == 1 and mean[1, 1] == 7.0 and var[1, 1] == np.float32(0.25)
    assert np.isnan(mean).sum() == 8 and mean.dtype == np.float32


def test_variance_shrinks_as_one_over_n_and_mean_converges():
    # n equal-variance measurements: var_n = sigma^2 / n exactly; mean = sample mean (Kalman = recursive mean)
    rng = np.random.default_rng(0)
    sigma2, truth, n = 0.04, 1.5, 400
    z = truth + rng.normal(0.0, np.sqrt(sigma2), size=(n, 1000))
    mean = np.full(1000, np.nan)
    var = np.full(1000, np.nan)
    for k in range(n):
        fuse_into(mean, var, z[k], sigma2)
        if k + 1 in (1, 2, 10, 400):
            np.testing.assert_allclose(var, sigma2 / (k + 1), rtol=1e-12)
    np.testing.assert_allclose(mean, z.mean(axis=0), rtol=1e-9)
    # the estimate's spread over the 1000 cells is sigma / sqrt(n) = 0.2 / 20 = 0.01
    assert np.std(mean - truth) == pytest.approx(0.01, rel=0.1)
