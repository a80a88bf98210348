"""Is a press's force reading to be believed? Checks before Eq. 5 turns it into C.

A probe is there because vision can lie; a lying force sensor must not be believed either (a
sensor stuck at 120 N reads as hard ground, C = 0, over a collapsible bush). :func:`check_press`
judges one press from its samples, the arm's own account of it (:attr:`ArmStatus.travel`, from
the joint angles, not the sensor) and the clock, in this order; the first failed check is the
verdict's ``reason``:

1. **watchdog**: the newest sample is at most ``max_age_s`` old and none is stamped in the
   future (a stale or frozen stream);
2. **rate**: the hold window holds at least ``min_fill`` of the samples the sensor's own rate
   (the 10th percentile of the press's sample intervals: dropouts only lengthen intervals)
   promises (dropouts, a dying link);
3. **validity**: at least ``min_fill`` of the window's samples are valid and finite (NaN, inf,
   saturation: flagged by the backend or non-finite here);
4. **spikes**: samples farther than ``max(6 MAD, spike_floor_n)`` from the window's median are
   outliers and left out; more than ``max_outliers`` of them make the window erratic;
5. **drift**: the least-squares slope of the force over the window is at most
   ``max_slope_n_per_s`` (the arm holds a fixed pose: ground under a held tip does not keep
   pushing harder or softer);
6. **free air**: before the press began the tip hovered above the ground, where the true force
   is 0: the median of those samples must stay below ``max_air_n`` (stuck, biased or drifted
   sensors fail here);
7. **the arm's account**: a tip that met the ground and stopped within ``blocked_travel_m`` of
   first contact was held up by ground that pushed back, so it cannot read less than
   ``blocked_min_fraction * f_hard``; a tip that found no ground at all (travel ``inf``) cannot
   read that much either way round (nothing pushed back); and no press reads more than
   ``max_fraction * f_hard`` (the press pushes at most about 1.1 f_hard).

The travel threshold is the pybullet rig's (docs/reliability.md): past first contact its tip
moves 0.0 cm on hard ground, 2.5 cm in soft soil and through a crust, and finds no ground over a
pit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from terraprobe.types import ForceSample

__all__ = ["PressChecks", "PressVerdict", "check_press"]


@dataclass(frozen=True)
class PressChecks:
    """Thresholds of :func:`check_press` (units in the names)."""

    max_age_s: float = 0.25
    min_fill: float = 0.5
    spike_floor_n: float = 10.0
    max_outliers: float = 0.25
    max_slope_n_per_s: float = 8.0
    max_air_n: float = 15.0
    min_air_samples: int = 3
    blocked_travel_m: float = 0.015
    blocked_min_fraction: float = 0.25
    max_fraction: float = 1.5


@dataclass(frozen=True)
class PressVerdict:
    """A press judged: ``force_n`` is F_ext (N, the mean of the window's kept samples, NaN when
    there are none), ``samples`` how many were kept; ``reason`` says why an invalid one is."""

    valid: bool
    force_n: float
    samples: int
    reason: str | None = None
    check: str | None = None  # the check that failed: watchdog, rate, validity, spikes, drift, free-air, travel


def _arrays(samples: Sequence[ForceSample]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    stamps = np.fromiter((s.stamp for s in samples), dtype=np.float64, count=len(samples))
    forces = np.fromiter((s.force_n for s in samples), dtype=np.float64, count=len(samples))
    valid = np.fromiter((bool(s.valid) for s in samples), dtype=bool, count=len(samples))
    return stamps, forces, valid & np.isfinite(forces) & np.isfinite(stamps)


def check_press(hold: Sequence[ForceSample], air: Sequence[ForceSample], travel_m: float | None, *,
                now: float, window_s: float, f_hard: float, checks: PressChecks = PressChecks()) -> PressVerdict:
    """Judge one press (module docstring). ``hold``: the samples of the hold; ``air``: those of
    the last moments before the press began (tip hovering); ``travel_m``: the arm's
    :attr:`ArmStatus.travel` at the end of the hold (None: the rig cannot tell, check 7 is
    skipped);
    ``now`` (s, mission clock); ``window_s``: the sliding window of Eq. 5 (s); ``f_hard`` (N)."""

    def bad(check: str, reason: str, force: float = math.nan, n: int = 0) -> PressVerdict:
        return PressVerdict(False, force, n, reason, check)

    if not hold:
        return bad("watchdog", "no force sample during the hold")
    stamps, forces, ok = _arrays(hold)
    finite = np.isfinite(stamps)
    newest = float(np.max(stamps[finite])) if finite.any() else math.nan
    if not math.isfinite(newest) or now - newest > checks.max_age_s:
        return bad("watchdog", f"stale: the newest sample is {now - newest:.2f} s old (at most {checks.max_age_s:g} s)")
    if newest > now + 1e-6:
        return bad("watchdog", f"stamped {newest - now:.2f} s in the future")
    inside = finite & (stamps > newest - window_s + 1e-9)
    all_stamps = np.concatenate([_arrays(air)[0], stamps]) if air else stamps
    dts = np.diff(np.sort(all_stamps[np.isfinite(all_stamps)]))
    dts = dts[dts > 0]
    if len(dts):  # the nominal period: a low percentile, since dropouts only lengthen intervals
        expected = window_s / float(np.percentile(dts, 10))
        if inside.sum() < checks.min_fill * expected:
            return bad("rate", f"too few samples: {int(inside.sum())} in the {window_s:g} s window, the sensor's rate gives {expected:.0f}")
    use = inside & ok
    if use.sum() < max(3, checks.min_fill * inside.sum()):
        return bad("validity", f"too few valid samples: {int(use.sum())} of {int(inside.sum())} in the window")
    f, t = forces[use], stamps[use]
    med = float(np.median(f))
    mad = 1.4826 * float(np.median(np.abs(f - med)))
    keep = np.abs(f - med) <= max(6.0 * mad, checks.spike_floor_n)
    outliers = int((~keep).sum())
    if outliers > checks.max_outliers * len(f):
        return bad("spikes", f"erratic: {outliers} of {len(f)} samples are spikes", float(np.mean(f)), len(f))
    f, t = f[keep], t[keep]
    force = float(np.mean(f))
    if len(f) >= 3 and np.ptp(t) > 0:
        slope = float(np.polyfit(t - t.mean(), f, 1)[0])
        if abs(slope) > checks.max_slope_n_per_s:
            return bad("drift", f"drifting: the held force changes at {slope:+.1f} N/s", force, len(f))
    if air:
        a_stamps, a_forces, a_ok = _arrays(air)
        a = a_forces[a_ok]
        if len(a) >= checks.min_air_samples and float(np.median(a)) >= checks.max_air_n:
            return bad("free-air", f"reads {float(np.median(a)):.1f} N with the tip in free air (at most {checks.max_air_n:g} N)", force, len(f))
    if force > checks.max_fraction * f_hard:
        return bad("travel", f"implausible: {force:.1f} N is more than the press can push (about {1.1 * f_hard:.0f} N)", force, len(f))
    if travel_m is not None and not math.isnan(travel_m):
        low = checks.blocked_min_fraction * f_hard
        if travel_m < checks.blocked_travel_m and force < low:
            return bad("travel", f"implausible: the ground stopped the tip {100 * travel_m:.1f} cm past contact, yet it reads {force:.1f} N", force, len(f))
        if math.isinf(travel_m) and force >= low:
            return bad("travel", f"implausible: the tip found no ground, yet it reads {force:.1f} N", force, len(f))
    return PressVerdict(True, force, len(f))
