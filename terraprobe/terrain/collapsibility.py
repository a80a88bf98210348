"""Terrain collapsibility from a probe's force (paper 5.1, Eq. 5) and its map layer.

``C = max(F_hard - F_ext, 0) / F_hard`` in [0, 1]: 1 when the ground gives no reaction force (a
covered hole), 0 when it pushes back at least as hard as the hard reference ground.

Probe results are fused (paper Eq. 1) into ``collapsibility`` / ``collapsibility_variance`` for
every cell of the probed region with the constant :data:`COLLAPSIBILITY_MEASUREMENT_VARIANCE`,
ten times lower than the semantic one (paper 4.2: "the collapsibility analysis has a lower variance
(higher confident) than the semantic analysis"), so one probe outweighs several frames of vision.
"""

from __future__ import annotations

import math

import numpy as np

from terraprobe.terrain.fusion import fuse_into

#: Constant measurement variance of one probe's collapsibility (unitless^2); the semantic one is 0.1.
COLLAPSIBILITY_MEASUREMENT_VARIANCE: float = 0.01

#: Two presses whose collapsibilities differ by no more than this measure the same ground
#: (fused); further apart, the worse one stands (20 N of force at the paper's F_hard).
PROBES_AGREE: float = 0.2


def collapsibility(f_ext: float, f_hard: float) -> float:
    """Paper Eq. 5: collapsibility in [0, 1] from the measured normal force ``f_ext`` (N) and the
    hard-ground reference force ``f_hard`` (N).

    Raises ``ValueError`` on a NaN or infinite force, a negative ``f_ext``, or ``f_hard <= 0``.
    """
    for name, value in (("f_ext", f_ext), ("f_hard", f_hard)):
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number in newtons, got {value!r}") from None
        if not math.isfinite(v):
            raise ValueError(f"{name} must be a finite force in newtons, got {v}")
    f_ext, f_hard = float(f_ext), float(f_hard)
    if f_ext < 0:
        raise ValueError(f"f_ext must be >= 0 N (a compressive normal force), got {f_ext}")
    if f_hard <= 0:
        raise ValueError(f"f_hard must be > 0 N (the hard-ground reference force), got {f_hard}")
    return min(max(max(f_hard - f_ext, 0.0) / f_hard, 0.0), 1.0)


def check_collapsibility(value: float) -> float:
    """``value`` as a float, or ``ValueError`` unless it is a finite number in [0, 1]."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"collapsibility must be a number in [0, 1], got {value!r}") from None
    if not (math.isfinite(v) and 0.0 <= v <= 1.0):
        raise ValueError(f"collapsibility must be a finite number in [0, 1], got {v}")
    return v


def fuse_probe(mean: np.ndarray, variance: np.ndarray, cells: np.ndarray, value: float,
               value_variance: float = COLLAPSIBILITY_MEASUREMENT_VARIANCE) -> None:
    """Fuse one probe result into the ``cells`` (bool mask over the views) of layer views."""
    m, v = mean[cells], variance[cells]
    fuse_into(m, v, value, value_variance)
    mean[cells], variance[cells] = m, v


def press_cells(mean: np.ndarray, variance: np.ndarray, cells: np.ndarray, value: float) -> None:
    """One press's C ``value`` into the ``cells`` (bool mask over the layer views): fused (Eq. 1)
    where a cell holds nothing yet or a C within :data:`PROBES_AGREE` of it; where it holds one
    further off, the worse (higher) of the two, with the measurement variance."""
    with np.errstate(invalid="ignore"):
        apart = cells & (np.abs(mean - value) > PROBES_AGREE)
    worst = apart & (mean < value)
    fuse_probe(mean, variance, cells & ~apart, value)
    mean[worst] = value
    variance[apart] = COLLAPSIBILITY_MEASUREMENT_VARIANCE


def seed_cells(mean: np.ndarray, variance: np.ndarray, cells: np.ndarray, value: float, value_variance: float,
               overwrite: bool = False) -> None:
    """Give the region's estimate to ``cells`` that have none yet (all of them if ``overwrite``):
    cells that join a probed region inherit its result."""
    target = cells if overwrite else cells & ~np.isfinite(mean)
    mean[target] = value
    variance[target] = value_variance
