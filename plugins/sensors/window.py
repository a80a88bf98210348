"""The paper's force estimate: a sliding-window mean over the probe's hold (paper 5.1, Eq. 5's
F_ext), plus the per-sample validity rules every backend shares."""

from __future__ import annotations

import numpy as np

from terraprobe.forces import sliding_window_mean  # noqa: F401 - re-exported: one implementation

#: The paper's sensor measures up to 450 N (section 5.2.2); readings at or above it are saturated.
MAX_FORCE_N = 450.0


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
