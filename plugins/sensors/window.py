"""The paper's force estimate: a sliding-window mean over the probe's hold (paper 5.1, Eq. 5's
F_ext), plus the per-sample validity rules every backend shares."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from terraprobe.types import ForceSample

#: The paper's sensor measures up to 450 N (section 5.2.2); readings at or above it are saturated.
MAX_FORCE_N = 450.0


def sliding_window_mean(
    samples: Sequence[ForceSample], window_s: float, end: float | None = None
) -> tuple[float, int]:
    """Mean normal force (N) of the *valid* samples in the last ``window_s`` seconds of the hold.

    The window is ``(end - window_s, end]`` (s) with ``end`` the stamp of the last sample, valid
    or not, unless given: the hold ends when the samples end, so invalid samples at the end of
    the hold (saturation, a dropout) shrink the window's count instead of pulling the window back
    into the pressing phase. At ``rate_hz`` the window holds ``window_s * rate_hz`` samples. Returns ``(mean_force_n, n_valid)``; the mean is NaN
    when no valid sample lies in the window (the caller decides what an empty window means).
    """
    if not window_s > 0 or not math.isfinite(window_s):
        raise ValueError(f"window_s must be a positive number of seconds; found {window_s}")
    if not samples:
        return float("nan"), 0
    stamps = np.fromiter((s.stamp for s in samples), dtype=np.float64, count=len(samples))
    forces = np.fromiter((s.force_n for s in samples), dtype=np.float64, count=len(samples))
    valid = np.fromiter((bool(s.valid) for s in samples), dtype=bool, count=len(samples))
    t_end = float(np.nanmax(stamps)) if end is None else float(end)
    inside = (stamps > t_end - window_s + 1e-9) & (stamps <= t_end + 1e-9) & valid & np.isfinite(forces)
    n = int(np.count_nonzero(inside))
    if n == 0:
        return float("nan"), 0
    return float(np.mean(forces[inside])), n


def validity_flags(
    stamps: np.ndarray,
    forces: np.ndarray,
    valid: np.ndarray | None = None,
    *,
    max_force: float = MAX_FORCE_N,
    negative_tolerance: float = 5.0,
    max_gap_s: float | None = None,
    previous_stamp: float | None = None,
) -> np.ndarray:
    """Per-sample validity: a sample is invalid when it was flagged invalid already, its force is
    NaN or infinite, below ``-negative_tolerance`` N (negative beyond noise: a normal force
    cannot pull), at or above ``max_force`` N (saturated), its stamp is not finite or not after the
    previous one, or it follows the previous sample (``previous_stamp`` for the first) by more
    than ``max_gap_s`` s (a timing gap: samples were lost)."""
    stamps = np.asarray(stamps, dtype=np.float64)
    forces = np.asarray(forces, dtype=np.float64)
    ok = np.ones(len(stamps), dtype=bool) if valid is None else np.asarray(valid, dtype=bool).copy()
    ok &= np.isfinite(forces) & np.isfinite(stamps)
    with np.errstate(invalid="ignore"):
        ok &= forces >= -negative_tolerance
        ok &= forces < max_force
    if len(stamps):
        prev = np.concatenate([[np.nan if previous_stamp is None else previous_stamp], stamps[:-1]])
        dt = stamps - prev
        with np.errstate(invalid="ignore"):
            ok &= ~(dt <= 0)  # NaN (no previous sample) passes
            if max_gap_s is not None:
                ok &= ~(dt > max_gap_s)
    return ok
