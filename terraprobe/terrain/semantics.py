"""Semantic mapping: labelled pixels -> per-class cell fractions -> fused class probabilities.

Local measurement (one frame): for every cell the frame's points fall in and every class, the
fraction of the cell's points labelled with that class (in [0, 1]; 0 is a measurement too: "seen,
not this class"). It is fused into ``semantic/<class>`` with paper Eq. 1 and the *constant*
measurement variance :data:`SEMANTIC_MEASUREMENT_VARIANCE` (paper 4.2: semantics and
collapsibility use constant variances), the fused variance going to ``semantic_variance/<class>``.

"Semantically known" (Algorithm 1, line 4; region detection): fused probability
``>= SEMANTIC_KNOWN_PROBABILITY`` **and** fused variance ``<= SEMANTIC_KNOWN_VARIANCE``. With a
constant measurement variance ``r`` the fused variance after ``n`` observations is ``r / n``; the
threshold ``0.06`` lies between ``r / 2 = 0.05`` and ``r = 0.1``, so a class becomes known only after
at least two observations, and a single false-positive frame cannot flip a cell: on a fresh cell it
leaves variance 0.1 (> 0.06), on a cell seen twice as "not plants" it moves the probability only to
``(0.1 * 0 + 0.05 * 1) / 0.15 = 0.33`` (< 0.5).

:data:`SEMANTIC_VARIANCE_FLOOR` is a small process noise: fused variances never drop below it, so a
cell seen a hundred times stays able to change its mind within about ``r / floor = 10`` frames
(segmenters err, plants get trampled). It does not affect the two-observation rule above.
"""

from __future__ import annotations

import numpy as np

from terraprobe.terrain.fusion import fuse_into

#: Constant measurement variance of one frame's class fraction (probability^2).
SEMANTIC_MEASUREMENT_VARIANCE: float = 0.1
#: Fused probability at and above which a class is known at a cell.
SEMANTIC_KNOWN_PROBABILITY: float = 0.5
#: Fused variance at and below which a class is known (reached only after >= 2 observations).
SEMANTIC_KNOWN_VARIANCE: float = 0.06
#: Least fused variance (process noise), keeps the map responsive.
SEMANTIC_VARIANCE_FLOOR: float = 0.01


def layer_name(cls: str) -> str:
    """Probability layer of class ``cls`` (DESIGN section 3)."""
    return f"semantic/{cls}"


def variance_layer_name(cls: str) -> str:
    """Variance layer of class ``cls``."""
    return f"semantic_variance/{cls}"


def class_fractions(
    cell: np.ndarray, labels: np.ndarray, count: np.ndarray, class_indices: list[int]
) -> dict[int, np.ndarray]:
    """Fraction (0..1, NaN where ``count`` is 0) of each cell's points labelled with each class.

    ``cell`` flat cell index per point, ``labels`` label index per point, ``count`` points per cell.
    """
    n_cells = len(count)
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(count > 0, 1.0 / np.maximum(count, 1), np.nan)
    out: dict[int, np.ndarray] = {}
    for k in class_indices:
        hits = np.bincount(cell[labels == k], minlength=n_cells)
        out[k] = hits * inv
    return out


def fuse_semantics(prob: np.ndarray, var: np.ndarray, fraction: np.ndarray) -> None:
    """Fuse one frame's class fraction (NaN = not seen) into layer views, in place."""
    seen = fuse_into(prob, var, fraction, SEMANTIC_MEASUREMENT_VARIANCE)
    np.maximum(var, SEMANTIC_VARIANCE_FLOOR, out=var, where=seen)


def semantic_known(prob: np.ndarray, var: np.ndarray) -> np.ndarray:
    """Cells where the class is known: probability >= 0.5 and variance <= 0.06 (NaN -> False)."""
    with np.errstate(invalid="ignore"):
        return (prob >= SEMANTIC_KNOWN_PROBABILITY) & (var <= SEMANTIC_KNOWN_VARIANCE)
