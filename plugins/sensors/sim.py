"""The ``sim`` force sensor: the rig's raw tip force, sampled like a real sensor.

Raw samples come from ``context.rig.tip_samples(since)`` (whatever rate the rig's physics runs
at); they are resampled at ``rate_hz`` on a clock that starts at ``start(now)`` (zero-order hold:
each output sample takes the latest raw sample at or before its stamp), offset by ``bias`` and
given Gaussian noise of ``noise_std`` N from the component's seeded ``context.rng``, clipped at
``max_force`` like a saturating sensor, and flagged by :func:`validity_flags` (NaN, negative
beyond noise, saturated, timing gap: no raw sample within ``max_gap_s`` before the stamp).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.errors import PluginError
from terraprobe.plugins.sensors.window import MAX_FORCE_N, validity_flags
from terraprobe.plugins_api import ForceSensor, PluginContext, as_params
from terraprobe.types import ForceSample


class SimParams(BaseModel):
    """``with:`` parameters of the ``sim`` force sensor."""

    model_config = ConfigDict(extra="forbid")

    noise_std: float = Field(default=1.5, ge=0, le=100)
    """Standard deviation of the additive Gaussian noise (N)."""
    bias: float = Field(default=0.0, ge=-100, le=100)
    """Constant offset added to every reading (N)."""
    rate_hz: float | None = Field(default=100.0, gt=0, le=10_000)
    """Output sample rate (Hz); null passes the rig's raw samples through."""
    max_force: float = Field(default=MAX_FORCE_N, gt=0, le=10_000)
    """Saturation of the sensor (N): readings are clipped here and flagged invalid."""
    negative_tolerance: float | None = Field(default=None, ge=0)
    """Readings below minus this (N) are invalid; default 3 x noise_std + 1 N."""
    max_gap_s: float | None = Field(default=None, gt=0)
    """A sample with no raw sample within this many seconds before it is invalid; default
    5 sample periods (or 0.1 s without resampling)."""


class SimForceSensor(ForceSensor):
    """Resampled, noisy, saturating view of the rig's raw tip force."""

    Params: ClassVar[type[BaseModel]] = SimParams

    def __init__(self, params: SimParams | dict | None = None, context: PluginContext | None = None):
        self.params = as_params(SimParams, params)
        self.context = context
        self._rng = context.rng if context is not None else np.random.default_rng(0)
        self._t0: float | None = None
        self._next_k = 0
        self._raw_since = 0.0
        self._last_raw: tuple[float, float] | None = None  # (stamp, force) of the latest raw sample
        self._last_stamp: float | None = None

    @property
    def _tolerance(self) -> float:
        p = self.params
        return p.negative_tolerance if p.negative_tolerance is not None else 3.0 * p.noise_std + 1.0

    @property
    def _gap(self) -> float:
        p = self.params
        if p.max_gap_s is not None:
            return p.max_gap_s
        return 5.0 / p.rate_hz if p.rate_hz else 0.1

    def _rig(self):
        rig = None if self.context is None else self.context.rig
        if rig is None:
            raise PluginError("sim", "force sensor start", "the sim force sensor needs a rig (context.rig is None)")
        return rig

    def start(self, now: float) -> None:
        self._rig()
        self._t0 = float(now)
        self._next_k = 1
        self._raw_since = float(now)
        self._last_raw = None
        self._last_stamp = None

    def stop(self) -> None:
        self._t0 = None

    def poll(self, now: float) -> list[ForceSample]:
        if self._t0 is None:
            return []
        raw = self._rig().tip_samples(self._raw_since)
        rs = np.array([s.stamp for s in raw], dtype=np.float64)
        rf = np.array([s.force_n if s.valid else np.nan for s in raw], dtype=np.float64)
        upto = rs <= now + 1e-12  # a sample stamped after ``now`` waits for a later poll
        rs, rf = rs[upto], rf[upto]
        if len(rs):
            order = np.argsort(rs, kind="stable")
            rs, rf = rs[order], rf[order]
            self._raw_since = max(self._raw_since, float(rs[-1]))
        if self._last_raw is not None:  # carry the previous poll's last raw sample for the hold
            rs = np.concatenate([[self._last_raw[0]], rs])
            rf = np.concatenate([[self._last_raw[1]], rf])
        p = self.params
        if p.rate_hz is None:
            keep = rs > (self._last_stamp if self._last_stamp is not None else self._t0)
            stamps, values = rs[keep], rf[keep]
            fresh = np.ones(len(stamps), dtype=bool)
        else:
            period = 1.0 / p.rate_hz
            k_last = int(np.floor((now - self._t0) / period + 1e-9))
            ks = np.arange(self._next_k, k_last + 1)
            self._next_k = max(self._next_k, k_last + 1)
            stamps = self._t0 + ks * period
            idx = np.searchsorted(rs, stamps + 1e-12, side="right") - 1
            has = idx >= 0
            values = np.full(len(stamps), np.nan)
            values[has] = rf[idx[has]]
            fresh = np.zeros(len(stamps), dtype=bool)
            fresh[has] = stamps[has] - rs[idx[has]] <= self._gap
        if len(rs):
            self._last_raw = (float(rs[-1]), float(rf[-1]))
        if len(stamps) == 0:
            return []
        readings = values + p.bias + self._rng.normal(0.0, p.noise_std, len(stamps)) if p.noise_std > 0 else values + p.bias
        saturated = readings >= p.max_force
        readings = np.where(saturated, p.max_force, readings)
        ok = validity_flags(
            stamps, readings, fresh, max_force=p.max_force, negative_tolerance=self._tolerance,
            max_gap_s=self._gap if p.rate_hz is None else None, previous_stamp=self._last_stamp,
        )
        ok &= ~saturated
        self._last_stamp = float(stamps[-1])
        return [ForceSample(float(t), float(f), bool(v)) for t, f, v in zip(stamps, readings, ok)]
