"""Force-sample processing shared by every force-sensor backend and the probe behaviour."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from terraprobe.types import ForceSample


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
