"""The 1-D Kalman update of paper Eq. 1, used for every fused layer.

Paper Eq. 1 (Haddeler et al. 2022, section 4.2; after Cremean and Murray 2005)::

    mu_t      = (sigma_m^2 mu_{t-1} + sigma_{t-1}^2 z) / (sigma_{t-1}^2 + sigma_m^2)
    sigma_t^2 = sigma_{t-1}^2 sigma_m^2 / (sigma_{t-1}^2 + sigma_m^2)

with prior ``(mu_{t-1}, sigma_{t-1}^2)``, measurement ``z`` and measurement variance
``sigma_m^2``. NaN handling (the map's "no measurement" convention):

- no prior (mean or variance NaN/inf): take the measurement and its variance;
- no measurement (measurement or its variance NaN/inf): keep the prior;
- measurement variance 0: an exact measurement replaces the prior (variance 0).

Units are those of the layer (m for elevation, m^2 for its variance; probabilities for semantics).
"""

from __future__ import annotations

import numpy as np


def fuse(
    mean: np.ndarray | float,
    variance: np.ndarray | float,
    measurement: np.ndarray | float,
    measurement_variance: np.ndarray | float,
) -> tuple[np.ndarray, np.ndarray]:
    """Paper Eq. 1 over broadcastable arrays; returns new ``(mean, variance)`` arrays.

    The result has the broadcast shape of the inputs and the dtype of ``mean`` where it is a
    floating array (float64 otherwise).
    """
    mean_a = np.asarray(mean)
    dtype = mean_a.dtype if np.issubdtype(mean_a.dtype, np.floating) else np.float64
    shape = np.broadcast_shapes(np.shape(mean), np.shape(variance), np.shape(measurement),
                                np.shape(measurement_variance))
    m = np.array(np.broadcast_to(mean_a, shape), dtype=dtype)
    v = np.array(np.broadcast_to(np.asarray(variance), shape), dtype=dtype)
    fuse_into(m, v, measurement, measurement_variance)
    return m, v


def fuse_into(
    mean: np.ndarray,
    variance: np.ndarray,
    measurement: np.ndarray | float,
    measurement_variance: np.ndarray | float,
) -> np.ndarray:
    """In-place paper Eq. 1: update ``mean`` and ``variance`` (same-shape float arrays or views).

    ``measurement`` and ``measurement_variance`` broadcast against ``mean``. Returns the boolean
    mask of the cells that took a measurement.
    """
    z = np.asarray(measurement, dtype=mean.dtype)
    r = np.asarray(measurement_variance, dtype=mean.dtype)
    z, r = np.broadcast_to(z, mean.shape), np.broadcast_to(r, mean.shape)
    has_meas = np.isfinite(z) & np.isfinite(r) & (r >= 0)
    has_prior = np.isfinite(mean) & np.isfinite(variance)
    both = has_meas & has_prior
    fresh = has_meas & ~has_prior
    if fresh.any():
        mean[fresh] = z[fresh]
        variance[fresh] = r[fresh]
    if both.any():
        p, q = variance[both], r[both]
        s = p + q
        with np.errstate(invalid="ignore", divide="ignore"):
            new_mean = (q * mean[both] + p * z[both]) / s
            new_var = p * q / s
        exact = s == 0  # both exact: keep the measurement (0/0 otherwise)
        if exact.any():
            new_mean[exact] = z[both][exact]
            new_var[exact] = 0.0
        mean[both] = new_mean
        variance[both] = new_var
    return has_meas
