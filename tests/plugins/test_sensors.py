"""Force-sensor backends and the sliding-window mean."""

from __future__ import annotations

import numpy as np
import pydantic
import pytest

from terraprobe.errors import PluginError
from terraprobe.plugins.sensors import (
    ReplayForceSensor,
    ReplayParams,
    SimForceSensor,
    SimParams,
    load_force_log,
    save_force_log,
    sliding_window_mean,
    validity_flags,
)
from terraprobe.plugins_api import PluginContext
from terraprobe.rig import Footprint, Rig, SpeedLimits
from terraprobe.types import ForceSample


def S(t, f, v=True):
    return ForceSample(t, f, v)


# --- sliding window ------------------------------------------------------------------------
def test_sliding_window_mean_by_hand():
    samples = [S(0.0, 100.0), S(0.1, 10.0), S(0.2, 20.0), S(0.3, 30.0, False), S(0.4, 60.0)]
    # last 0.25 s of the hold: (0.15, 0.4] -> 20, (30 invalid), 60
    assert sliding_window_mean(samples, 0.25) == (pytest.approx(40.0), 2)
    # the whole hold: valid 100, 10, 20, 60
    assert sliding_window_mean(samples, 10.0) == (pytest.approx(47.5), 4)


def test_sliding_window_invalid_tail_shrinks_the_window():
    samples = [S(0.0, 50.0), S(0.1, 50.0), S(0.2, 450.0, False), S(0.3, 450.0, False)]
    mean, n = sliding_window_mean(samples, 0.15)
    assert n == 0 and np.isnan(mean)
    assert sliding_window_mean(samples, 0.15, end=0.1) == (pytest.approx(50.0), 2)


def test_sliding_window_edge_cases():
    mean, n = sliding_window_mean([], 0.5)
    assert n == 0 and np.isnan(mean)
    assert sliding_window_mean([S(1.0, float("nan"))], 0.5)[1] == 0
    with pytest.raises(ValueError):
        sliding_window_mean([S(0, 1)], 0.0)


def test_window_count_matches_rate():
    samples = [S(k / 100.0, 10.0) for k in range(1, 201)]
    assert sliding_window_mean(samples, 0.5)[1] == 50


# --- validity ------------------------------------------------------------------------------
def test_validity_flags_rules():
    t = np.array([0.0, 0.01, 0.02, 0.03, 0.04, 0.30, 0.31, 0.31])
    f = np.array([10.0, np.nan, -2.0, -9.0, 460.0, 10.0, 10.0, 10.0])
    ok = validity_flags(t, f, max_force=450.0, negative_tolerance=5.0, max_gap_s=0.1)
    # ok, NaN, small negative ok, negative beyond noise, saturated, after a gap, ok, repeated stamp
    assert ok.tolist() == [True, False, True, False, False, False, True, False]


# --- sim -----------------------------------------------------------------------------------
class FakeRig(Rig):
    """Only what the sim sensor touches: the clock and the raw tip force."""

    def __init__(self, raw):
        self.raw = raw  # list of ForceSample
        self.now = 0.0

    @property
    def time(self):
        return self.now

    def tip_samples(self, since):
        return [s for s in self.raw if s.stamp > since]

    def step(self, duration): ...
    def state(self): ...
    def frame(self): ...
    def set_velocity(self, forward, yaw_rate, deadline=None): ...
    footprint = Footprint(0.3, 0.65, 0.32)
    speed_limits = SpeedLimits(1.0, 0.8)
    def stop(self): ...
    @property
    def peak_foot_load(self):
        return 100.0
    def arm_probe(self, target): ...
    def arm_retract(self): ...
    def arm_status(self): ...
    def arm_reach(self):
        return (0.4, 0.8)
    def fall(self):
        return None


def ctx(rig, seed=0):
    return PluginContext(mission=None, rig=rig, rng=np.random.default_rng(seed))


def raw_ramp(t0=10.0, t1=12.0, dt=1 / 240, f=lambda t: 80.0):
    ts = np.arange(t0 + dt, t1 + 1e-9, dt)
    return [S(float(t), float(f(t))) for t in ts]


def test_sim_resamples_at_rate_without_noise():
    rig = FakeRig(raw_ramp(f=lambda t: 80.0))
    sensor = SimForceSensor(SimParams(noise_std=0.0, rate_hz=100.0), ctx(rig))
    sensor.start(10.0)
    a = sensor.poll(10.5)
    b = sensor.poll(11.0)
    stamps = [s.stamp for s in a + b]
    assert len(a) == 50 and len(b) == 50
    assert np.allclose(np.diff(stamps), 0.01)
    assert stamps[0] == pytest.approx(10.01)
    assert all(s.valid and s.force_n == pytest.approx(80.0) for s in a + b)
    assert sliding_window_mean(a + b, 0.5) == (pytest.approx(80.0), 50)


def test_sim_noise_bias_and_seed():
    rig = FakeRig(raw_ramp(f=lambda t: 50.0))
    out = []
    for _ in range(2):
        sensor = SimForceSensor(SimParams(noise_std=1.5, bias=2.0), ctx(rig, seed=7))
        sensor.start(10.0)
        out.append([s.force_n for s in sensor.poll(12.0)])
    assert out[0] == out[1]  # same seed, same readings
    vals = np.array(out[0])
    assert abs(vals.mean() - 52.0) < 0.5 and 1.0 < vals.std() < 2.0


def test_sim_saturation_gap_and_nan():
    def force(t):
        if t < 10.5:
            return 500.0
        return np.nan if t < 10.6 else 40.0

    raw = [s for s in raw_ramp(f=force) if not (11.0 < s.stamp < 11.3)]  # a dropout
    rig = FakeRig(raw)
    sensor = SimForceSensor(SimParams(noise_std=0.0), ctx(rig))
    sensor.start(10.0)
    samples = sensor.poll(12.0)
    by_t = {round(s.stamp, 2): s for s in samples}
    assert not by_t[10.2].valid and by_t[10.2].force_n == 450.0  # saturated, clipped
    assert not by_t[10.55].valid  # NaN
    assert by_t[10.8].valid and by_t[10.8].force_n == pytest.approx(40.0)
    assert not by_t[11.2].valid  # no raw sample for > 5 periods
    assert by_t[11.5].valid


def test_sim_needs_a_rig():
    sensor = SimForceSensor(SimParams(), PluginContext(mission=None))
    with pytest.raises(PluginError, match="rig"):
        sensor.start(0.0)


def test_sim_params_forbid_unknown():
    with pytest.raises(pydantic.ValidationError):
        SimParams(noise=1.0)


# --- replay --------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("with_valid", [True, False])
def test_replay_round_trip(tmp_path, suffix, with_valid):
    stamp = 100.0 + np.arange(20) * 0.01
    force = np.linspace(0.0, 95.0, 20)
    valid = np.ones(20, bool)
    valid[5] = False
    path = save_force_log(tmp_path / f"log{suffix}", stamp, force, valid if with_valid else None)
    s2, f2, v2 = load_force_log(path)
    assert np.allclose(s2, stamp) and np.allclose(f2, force)
    assert v2.tolist() == (valid if with_valid else np.ones(20, bool)).tolist()

    sensor = ReplayForceSensor(ReplayParams(path=path), PluginContext(mission=None))
    sensor.start(3.0)
    first = sensor.poll(3.05)
    rest = sensor.poll(10.0)
    got = first + rest
    assert len(first) == 6 and len(got) == 20
    assert got[0].stamp == pytest.approx(3.0) and got[-1].stamp == pytest.approx(3.19)
    assert [s.force_n for s in got] == pytest.approx(force.tolist())
    assert got[5].valid is (not with_valid)
    assert sensor.poll(20.0) == []


def test_replay_flags_bad_samples(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("stamp,force_n,valid\n0.0,10\n".replace(",10\n", ",10,1\n") + "0.01,,1\n0.02,-20,1\n0.03,450,1\n0.5,10,1\n0.51,10,0\n")
    sensor = ReplayForceSensor(ReplayParams(path=p), PluginContext(mission=None))
    sensor.start(0.0)
    assert [s.valid for s in sensor.poll(1.0)] == [True, False, False, False, False, False]


def test_replay_params_validate_the_file(tmp_path):
    with pytest.raises(pydantic.ValidationError, match="does not exist"):
        ReplayParams(path=tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("time,force\n0,1\n")
    with pytest.raises(pydantic.ValidationError, match="header"):
        ReplayParams(path=bad)
    bad.write_text("stamp,force_n\n0,abc\n")
    with pytest.raises(pydantic.ValidationError, match="line 2"):
        ReplayParams(path=bad)
    good = tmp_path / "good.csv"
    good.write_text("stamp,force_n\n0,1\n")
    params = ReplayParams.model_validate({"path": "good.csv"}, context={"base_dir": str(tmp_path)})
    assert params.path == good
    with pytest.raises(pydantic.ValidationError):
        ReplayParams(path=good, extra=1)


def test_registered_through_the_hook():
    from terraprobe.plugin_manager import load_registry

    reg = load_registry(autoload=False)
    assert reg.get("force_sensor", "sim").factory is SimForceSensor
    assert reg.get("force_sensor", "replay").factory is ReplayForceSensor
