"""check_press: which presses are believed, with samples written by hand (100 Hz, a 0.3 s hover
then a 0.7 s hold, the paper's 0.5 s window, F_hard 100 N)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.probe_check import check_press
from terraprobe.types import ForceSample

RATE = 100.0
NOW = 10.0


def press(hold_n=110.0, air_n=0.0, *, noise=1.0, seed=0, hold_s=0.7):
    """(hold, air) samples ending at NOW: air over [NOW - hold_s - 0.3, NOW - hold_s)."""
    rng = np.random.default_rng(seed)
    t_air = np.arange(NOW - hold_s - 0.3, NOW - hold_s - 1e-9, 1 / RATE)
    t_hold = np.arange(NOW - hold_s, NOW + 1e-9, 1 / RATE)
    air = [ForceSample(float(t), float(air_n + rng.normal(0, noise))) for t in t_air]
    hold = [ForceSample(float(t), float(hold_n + rng.normal(0, noise))) for t in t_hold]
    return hold, air


def judge(hold, air, travel=0.0, now=NOW):
    return check_press(hold, air, travel, now=now, window_s=0.5, f_hard=100.0)


def test_a_clean_hard_press_is_believed():
    hold, air = press(110.0)
    v = judge(hold, air, travel=0.0)
    assert v.valid and v.reason is None and v.check is None
    assert v.samples == 50  # 0.5 s at 100 Hz
    assert v.force_n == pytest.approx(110.0, abs=0.5)


def test_a_clean_soft_press_and_a_pit_are_believed():
    hold, air = press(50.0)
    assert judge(hold, air, travel=0.025).valid  # soft soil: the tip went 2.5 cm on at 50 N
    hold, air = press(0.0)
    assert judge(hold, air, travel=math.inf).valid  # a pit: no ground, no force


def test_stale_samples():
    hold, air = press(110.0)
    v = judge(hold, air, now=NOW + 0.6)
    assert not v.valid and v.reason.startswith("stale: the newest sample is 0.60 s old")


def test_dropouts_leave_too_few_samples():
    hold, air = press(110.0)
    v = judge(hold[::3], air)  # two of three samples lost: ~17 in the window where 50 are due
    assert not v.valid and v.check == "rate"
    assert v.reason.startswith("too few samples: 17 in the 0.5 s window, the sensor's rate gives 50")
    rng = np.random.default_rng(1)
    kept = [s for s in hold if rng.random() < 0.3] + [s for s in air if rng.random() < 0.3]  # 70 % lost at random
    v = judge([s for s in kept if s in hold], [s for s in kept if s in air])
    assert not v.valid and v.check == "rate"  # the surviving neighbours still show the 100 Hz period


def test_nan_and_invalid_samples():
    hold, air = press(110.0)
    nan = [ForceSample(s.stamp, math.nan) if k % 5 < 3 else s for k, s in enumerate(hold)]  # 60 % NaN
    v = judge(nan, air)
    assert not v.valid and v.reason == "too few valid samples: 20 of 50 in the window"
    flagged = [ForceSample(s.stamp, s.force_n, k % 5 < 1) for k, s in enumerate(hold)]  # 80 % flagged
    assert not judge(flagged, air).valid


def test_spikes_are_left_out_until_there_are_too_many():
    hold, air = press(110.0)
    some = [ForceSample(s.stamp, s.force_n + 150.0) if k % 10 == 0 else s for k, s in enumerate(hold)]
    v = judge(some, air)
    assert v.valid and v.force_n == pytest.approx(110.0, abs=0.5)  # 5 of 50 spikes dropped
    many = [ForceSample(s.stamp, s.force_n + 150.0) if k % 5 < 2 else s for k, s in enumerate(hold)]
    v = judge(many, air)
    assert not v.valid and v.reason.startswith("erratic: 20 of 50 samples are spikes")


def test_drift():
    hold, air = press(50.0)
    drift = [ForceSample(s.stamp, s.force_n + 20.0 * (s.stamp - hold[0].stamp)) for s in hold]
    v = judge(drift, air, travel=0.025)
    assert not v.valid and v.reason.startswith("drifting: the held force changes at +20")


def test_stuck_sensor_reads_in_free_air():
    hold, air = press(120.0, air_n=120.0, noise=0.0)  # the sensor stuck at 120 N over a collapsible bush
    v = judge(hold, air, travel=0.025)
    assert not v.valid and v.reason == "reads 120.0 N with the tip in free air (at most 15 N)" and v.check == "free-air"


def test_the_arms_account_contradicts_the_reading():
    hold, air = press(0.0)
    v = judge(hold, air, travel=0.0)  # stopped at the surface: something pushed back
    assert not v.valid and v.reason.startswith("implausible: the ground stopped the tip 0.0 cm past contact")
    hold, air = press(60.0)
    v = judge(hold, air, travel=math.inf)  # met nothing, yet reads 60 N
    assert not v.valid and v.reason == "implausible: the tip found no ground, yet it reads 60.0 N"
    hold, air = press(200.0)
    v = judge(hold, air, travel=0.0)
    assert not v.valid and v.reason.startswith("implausible: 200.0 N is more than the press can push")
    hold, air = press(0.0)
    assert judge(hold, air, travel=None).valid  # a rig that cannot tell: no travel check


def test_no_samples():
    v = judge([], [])
    assert not v.valid and v.reason == "no force sample during the hold" and math.isnan(v.force_n)
