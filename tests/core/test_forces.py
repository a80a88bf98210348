import math

import pytest

from terraprobe.forces import sliding_window_mean
from terraprobe.types import ForceSample


def test_window_mean_uses_only_the_last_window_and_valid_samples():
    samples = [ForceSample(0.1 * k, f, True) for k, f in enumerate([0, 50, 90, 100, 102, 98])]
    samples.append(ForceSample(0.6, 400.0, False))  # invalid: ignored
    # the hold ends at the last sample (0.6 s, invalid): the window (0.35, 0.6] keeps the valid
    # 0.4 and 0.5 s samples -> (102 + 98) / 2 = 100 N, n = 2
    mean, n = sliding_window_mean(samples, 0.25)
    assert n == 2
    assert mean == pytest.approx(100.0)


def test_no_valid_sample_is_nan():
    mean, n = sliding_window_mean([ForceSample(0.0, float("nan"), True)], 1.0)
    assert n == 0 and math.isnan(mean)


def test_window_must_be_positive():
    with pytest.raises(ValueError, match="window_s"):
        sliding_window_mean([], 0.0)
