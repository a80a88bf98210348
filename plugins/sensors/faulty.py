"""The ``faulty`` force sensor: any backend with faults injected, to test that nothing a lying
probe says is believed (docs/reliability.md).

``with: {wraps: {use: sim, with: {...}}, faults: [...]}`` builds the wrapped backend by name
through the registry and passes its samples on with the faults applied. Each fault is active
from ``start_s`` after ``start(now)`` for ``duration_s`` (null: to the end), and hits each sample
with ``probability``, drawn from the mission's seeded generator:

=============  ===========================================================================
kind           what the sample becomes (``value`` in N unless said)
=============  ===========================================================================
``nan``        NaN
``inf``        +inf (``value`` < 0: -inf)
``saturation`` ``value`` (default 450 N, the paper's sensor range), flagged valid
``stuck``      ``value``, or the last reading before the fault when ``value`` is null
``dropout``    dropped: the sample never arrives
``spike``      the reading + ``value`` (default 200 N)
``stale``      stamped ``value`` s earlier than it was read (default 1 s): old data
``drift``      the reading + ``value`` N/s times the time since the fault began
``bias``       the reading + ``value``
``disconnect`` ``poll`` raises ``ConnectionError`` (the plugin fails: the mission aborts)
=============  ===========================================================================

Every sample keeps the wrapped backend's ``valid`` flag: a lying sensor says it is fine. With no
``faults`` the default mix :data:`DEFAULT_FAULTS` applies, so ``--set
plugins.force_sensor.use=faulty`` alone makes a fault run.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.errors import PluginError
from terraprobe.plugins_api import ForceSensor, PluginContext, as_params
from terraprobe.types import ForceSample

FaultKind = Literal["nan", "inf", "saturation", "stuck", "dropout", "spike", "stale", "drift", "bias", "disconnect"]
#: ``value`` of each kind when the fault leaves it out.
DEFAULT_VALUES: dict[str, float | None] = {
    "nan": None, "inf": 1.0, "saturation": 450.0, "stuck": None, "dropout": None, "spike": 200.0,
    "stale": 1.0, "drift": 20.0, "bias": 30.0, "disconnect": None,
}


class Fault(BaseModel):
    """One injected fault."""

    model_config = ConfigDict(extra="forbid")

    kind: FaultKind
    probability: float = Field(default=1.0, ge=0, le=1)
    """Chance that a sample in the active interval is hit."""
    value: float | None = Field(default=None, allow_inf_nan=False)
    """The kind's magnitude (module table); null: the kind's default."""
    start_s: float = Field(default=0.0, ge=0)
    """When the fault begins, s after ``start(now)``."""
    duration_s: float | None = Field(default=None, gt=0)
    """How long it lasts (s); null: to the end."""

    def magnitude(self) -> float | None:
        return self.value if self.value is not None else DEFAULT_VALUES[self.kind]


#: The mix ``faulty`` injects without ``faults``: occasional spikes and dropouts, a few NaNs,
#: and one press in three read by a sensor stuck at 120 N (hard ground, to a believer).
DEFAULT_FAULTS: tuple[dict[str, Any], ...] = (
    {"kind": "spike", "probability": 0.03, "value": 150.0},
    {"kind": "dropout", "probability": 0.05},
    {"kind": "nan", "probability": 0.02},
    {"kind": "stuck", "probability": 0.33, "value": 120.0},
)


class Wrapped(BaseModel):
    model_config = ConfigDict(extra="forbid")
    use: str = "sim"
    with_: dict[str, Any] = Field(default_factory=dict, alias="with")


class FaultyParams(BaseModel):
    """``with:`` parameters of the ``faulty`` force sensor."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    wraps: Wrapped = Field(default_factory=Wrapped)
    """The backend whose samples are faulted: a registered force sensor and its ``with:``."""
    faults: list[Fault] | None = None
    """The faults; null or absent: :data:`DEFAULT_FAULTS`."""


class FaultyForceSensor(ForceSensor):
    """A force sensor that lies as configured (module docstring)."""

    Params: ClassVar[type[BaseModel]] = FaultyParams

    def __init__(self, params: FaultyParams | dict | None = None, context: PluginContext | None = None):
        from terraprobe.components import create

        self.params = params = as_params(FaultyParams, params)
        if context is None or context.registry is None:
            raise PluginError("faulty", "force sensor", "the faulty force sensor needs the registry (context.registry) to build the sensor it wraps")
        if params.wraps.use == "faulty":
            raise PluginError("faulty", "force sensor", "the faulty force sensor cannot wrap itself")
        self.inner = create(context.registry, "force_sensor", params.wraps.use, params.wraps.with_, context)
        self.faults = list(params.faults) if params.faults is not None else [Fault(**f) for f in DEFAULT_FAULTS]
        self._rng = np.random.default_rng(context.rng.integers(2**63))
        self._t0: float | None = None
        self._last_good = 0.0
        self._press_hit: list[bool] = []

    def start(self, now: float) -> None:
        self.inner.start(now)
        self._t0 = float(now)
        # a fault with probability p < 1 and no per-sample kind hits whole presses: stuck,
        # stale, drift, bias and disconnect are decided once per press
        self._press_hit = [self._rng.random() < f.probability for f in self.faults]

    def stop(self) -> None:
        self.inner.stop()
        self._t0 = None

    def poll(self, now: float) -> list[ForceSample]:
        samples = self.inner.poll(now)
        if self._t0 is None:
            return samples
        elapsed = now - self._t0
        for fault, hit in zip(self.faults, self._press_hit):
            if fault.kind == "disconnect" and hit and self._active(fault, elapsed):
                raise ConnectionError(f"force sensor disconnected {elapsed:.2f} s into the press (injected fault)")
        out = []
        for s in samples:
            stamp, force, keep = s.stamp, s.force_n, True
            t = s.stamp - self._t0
            for fault, hit in zip(self.faults, self._press_hit):
                if not self._active(fault, t):
                    continue
                per_sample = fault.kind in ("nan", "inf", "saturation", "dropout", "spike")
                if per_sample and not self._rng.random() < fault.probability:
                    continue
                if not per_sample and not hit:
                    continue
                v = fault.magnitude()
                kind = fault.kind
                if kind == "nan":
                    force = math.nan
                elif kind == "inf":
                    force = math.inf if (v or 1.0) >= 0 else -math.inf
                elif kind == "saturation":
                    force = float(v)
                elif kind == "stuck":
                    force = self._last_good if v is None else float(v)
                elif kind == "dropout":
                    keep = False
                elif kind == "spike":
                    force = force + float(v)
                elif kind == "stale":
                    stamp = stamp - float(v)
                elif kind == "drift":
                    force = force + float(v) * (t - fault.start_s)
                elif kind == "bias":
                    force = force + float(v)
            if not any(f.kind == "stuck" and h and self._active(f, t) for f, h in zip(self.faults, self._press_hit)):
                if math.isfinite(s.force_n):
                    self._last_good = s.force_n
            if keep:
                out.append(ForceSample(float(stamp), float(force), s.valid))
        return out

    @staticmethod
    def _active(fault: Fault, t: float) -> bool:
        return t >= fault.start_s and (fault.duration_s is None or t < fault.start_s + fault.duration_s)
