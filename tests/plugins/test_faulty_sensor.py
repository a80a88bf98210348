"""The faulty force sensor: each injected fault does what its table says, to samples of a known
log (the replay sensor plays 0.0, 0.01, ... 0.99 s at 50 N), seeded by the mission's generator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.plugin_manager import load_registry
from terraprobe.plugins.sensors.faulty import DEFAULT_FAULTS, FaultyForceSensor
from terraprobe.plugins.sensors.replay import save_force_log
from terraprobe.plugins_api import PluginContext


@pytest.fixture(scope="module")
def registry():
    return load_registry(autoload=False)


@pytest.fixture()
def log(tmp_path):
    stamps = np.round(np.arange(0.0, 1.0, 0.01), 6)
    return save_force_log(tmp_path / "flat.csv", stamps, np.full(len(stamps), 50.0))


def samples(registry, log, faults, seed=0):
    ctx = PluginContext(mission=None, seed=seed, rng=np.random.default_rng(seed), registry=registry)
    sensor = FaultyForceSensor({"wraps": {"use": "replay", "with": {"path": str(log)}}, "faults": faults}, ctx)
    sensor.start(5.0)
    out = sensor.poll(6.0)
    sensor.stop()
    return out


def test_no_fault_passes_samples_through(registry, log):
    out = samples(registry, log, [])
    assert len(out) == 100 and all(s.force_n == 50.0 and s.valid for s in out)
    assert out[0].stamp == 5.0 and out[-1].stamp == pytest.approx(5.99)


@pytest.mark.parametrize("kind, value, expect", [
    ("stuck", 120.0, lambda s: s.force_n == 120.0),
    ("bias", 30.0, lambda s: s.force_n == 80.0),
    ("saturation", None, lambda s: s.force_n == 450.0),
    ("nan", None, lambda s: math.isnan(s.force_n)),
    ("inf", -1.0, lambda s: s.force_n == -math.inf),
    ("spike", None, lambda s: s.force_n == 250.0),
])
def test_value_faults(registry, log, kind, value, expect):
    out = samples(registry, log, [{"kind": kind, "value": value}])
    assert len(out) == 100 and all(expect(s) for s in out)
    assert all(s.valid for s in out)  # a lying sensor says it is fine


def test_timing_faults(registry, log):
    stale = samples(registry, log, [{"kind": "stale", "value": 1.0}])
    assert stale[0].stamp == pytest.approx(4.0) and stale[-1].stamp == pytest.approx(4.99)
    drift = samples(registry, log, [{"kind": "drift", "value": 20.0, "start_s": 0.5}])
    assert drift[10].force_n == 50.0  # before the fault begins
    assert drift[80].force_n == pytest.approx(50.0 + 20.0 * 0.3)  # 0.3 s into it
    window = samples(registry, log, [{"kind": "dropout", "start_s": 0.2, "duration_s": 0.3}])
    assert len(window) == 70 and not any(5.2 - 1e-9 <= s.stamp < 5.5 - 1e-9 for s in window)


def test_per_sample_probability_is_seeded(registry, log):
    a = samples(registry, log, [{"kind": "dropout", "probability": 0.5}], seed=3)
    b = samples(registry, log, [{"kind": "dropout", "probability": 0.5}], seed=3)
    c = samples(registry, log, [{"kind": "dropout", "probability": 0.5}], seed=4)
    assert [s.stamp for s in a] == [s.stamp for s in b] != [s.stamp for s in c]
    assert 30 <= len(a) <= 70  # about half of 100 kept


def test_stuck_without_a_value_holds_the_last_reading(registry, tmp_path):
    stamps = np.round(np.arange(0.0, 1.0, 0.01), 6)
    ramp = save_force_log(tmp_path / "ramp.csv", stamps, 100.0 * stamps)
    ctx = PluginContext(mission=None, rng=np.random.default_rng(0), registry=registry)
    sensor = FaultyForceSensor({"wraps": {"use": "replay", "with": {"path": str(ramp)}},
                                "faults": [{"kind": "stuck", "start_s": 0.5}]}, ctx)
    sensor.start(0.0)
    out = sensor.poll(1.0)
    assert out[49].force_n == pytest.approx(49.0)
    assert all(s.force_n == pytest.approx(49.0) for s in out[50:])  # frozen at the last reading


def test_disconnect_raises(registry, log):
    ctx = PluginContext(mission=None, rng=np.random.default_rng(0), registry=registry)
    sensor = FaultyForceSensor({"wraps": {"use": "replay", "with": {"path": str(log)}},
                                "faults": [{"kind": "disconnect", "start_s": 0.5}]}, ctx)
    sensor.start(0.0)
    assert len(sensor.poll(0.3)) == 31
    with pytest.raises(ConnectionError, match="disconnected"):
        sensor.poll(0.6)


def test_default_mix_and_errors(registry, log):
    ctx = PluginContext(mission=None, rng=np.random.default_rng(0), registry=registry)
    sensor = FaultyForceSensor({"wraps": {"use": "replay", "with": {"path": str(log)}}}, ctx)
    assert [f.kind for f in sensor.faults] == [f["kind"] for f in DEFAULT_FAULTS]
    from terraprobe.errors import PluginError

    with pytest.raises(PluginError, match="needs the registry"):
        FaultyForceSensor({}, PluginContext(mission=None))
    with pytest.raises(PluginError, match="cannot wrap itself"):
        FaultyForceSensor({"wraps": {"use": "faulty"}}, ctx)
