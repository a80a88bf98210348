"""Force-sample processing shared by every force-sensor backend and the probe behaviour."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from terraprobe.types import ForceSample


def sliding_window_mean(samples: Sequence[ForceSample], window_s: float) -> tuple[float, int]:
    """Mean normal force (N) of the valid samples in the last ``window_s`` seconds of ``samples``.

    The paper's F_ext: a sliding-window mean over the hold of the probing motion. Returns
    ``(mean_n, n_valid)``; ``(nan, 0)`` when no valid sample lies in the window.
    """
    if window_s <= 0:
        raise ValueError(f"window_s must be > 0 s, got {window_s}")
    valid = [s for s in samples if s.valid and np.isfinite(s.force_n)]
    if not valid:
        return float("nan"), 0
    end = max(s.stamp for s in valid)
    inside = [s.force_n for s in valid if s.stamp > end - window_s]
    return float(np.mean(inside)), len(inside)
