"""Traversability, paper Algorithm 1, and the costmap the planners use.

Per cell, in this order of precedence (paper 4.1, Algorithm 1):

1. collapsibility known (a probe result reached the cell): ``T = 1 - C``;
2. else a semantic class known (:func:`~terraprobe.terrain.semantics.semantic_known`): its fixed
   score ``terrain.semantic_traversability[class]`` (plants 0.8, water 0.3); if two classes are
   known at once the lower score wins (the safer reading);
3. else geometry: ``T = 1 - (w1 G1 / c1 + w2 G2 / c2)`` clipped to [0, 1], ``G1`` roughness (m),
   ``G2`` slope (rad), ``c1``, ``c2`` their critical values;
4. else unknown: NaN.

The paper fuses a local traversability map into a global one with Eq. 1. Here the *inputs*
(elevation, semantics, collapsibility) are fused and Algorithm 1 is evaluated on the fused layers,
which gives the same ordering without counting one frame twice. ``traversability_variance`` is the
variance of the branch taken: ``var(C)``; the class probability's variance; or, first order,
``(w1/c1)^2 var(G1) + (w2/c2)^2 var(G2)``.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from terraprobe.terrain.costmap import Costmap, cost_from_traversability
from terraprobe.terrain.grid import GridGeometry

#: Cost (per-metre multiplier) of an unobserved cell: the planner may route through unknown
#: ground at twice the cost of clear ground (the camera sees it before the robot gets there); the
#: runner's safety check still keeps the footprint out (DESIGN section 3).
UNKNOWN_COST: float = 2.0

#: Added per-metre cost beyond the inflation, out to ``room_cells`` of a wall (a step the legs
#: cannot take): the planner keeps the robot where its body can turn on the spot when there is
#: room to (Nav2's inflation cost between the inscribed and the circumscribed radius), and still
#: passes a narrower gap. Only walls: the body may swing over collapsible ground, and a band
#: round every lethal cell moved every way round a patch (on 21 generated scenes, a fall and a
#: ``no_path`` that the code without the band did not have).
ROOM_COST: float = 2.0


def geometric_traversability(
    roughness: np.ndarray, slope: np.ndarray, w_roughness: float, critical_roughness: float,
    w_slope: float, critical_slope: float,
) -> np.ndarray:
    """Algorithm 1, line 7: ``1 - (w1 G1/c1 + w2 G2/c2)`` clipped to [0, 1] (NaN stays NaN)."""
    t = 1.0 - (w_roughness * np.asarray(roughness) / critical_roughness
               + w_slope * np.asarray(slope) / critical_slope)
    return np.clip(t, 0.0, 1.0)


def hierarchical_traversability(
    collapsibility: np.ndarray,
    semantic_score: np.ndarray,
    geometric: np.ndarray,
    collapsibility_variance: np.ndarray | None = None,
    semantic_variance: np.ndarray | None = None,
    geometric_variance: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1 over arrays: collapsibility (NaN = unknown) over semantic score (NaN = no known
    class) over geometric traversability (NaN = unknown). Returns ``(T, variance)``, both NaN where
    nothing is known; a variance input left ``None`` gives NaN variance on that branch."""
    c = np.asarray(collapsibility, dtype=np.float32)
    s = np.asarray(semantic_score, dtype=np.float32)
    g = np.asarray(geometric, dtype=np.float32)
    nan = np.float32(np.nan)

    def var(a: np.ndarray | None) -> np.ndarray | np.float32:
        return nan if a is None else np.asarray(a, dtype=np.float32)

    has_c, has_s = np.isfinite(c), np.isfinite(s)
    t = np.where(has_c, np.clip(1.0 - c, 0.0, 1.0), np.where(has_s, s, g)).astype(np.float32)
    v = np.where(has_c, var(collapsibility_variance),
                 np.where(has_s, var(semantic_variance), var(geometric_variance))).astype(np.float32)
    v[~np.isfinite(t)] = np.nan
    return t, v


def costmap_layers(
    traversability: np.ndarray,
    region: np.ndarray,
    probed: np.ndarray,
    radius_cells: float,
    lethal_below: float,
    room_cells: float = 0.0,
    walls: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(cost, lethal, unknown, questionable)`` arrays of the shape of ``traversability``.

    lethal: ``T <= lethal_below``, inflated by ``radius_cells``; unknown: ``T`` NaN (cost
    :data:`UNKNOWN_COST`); questionable: cells of a region (``region`` id > 0) no press speaks
    for (``probed``, bool per cell). ``cost`` is ``inf`` on lethal cells,
    ``cost_from_traversability(T)`` elsewhere, plus :data:`ROOM_COST` on the cells within
    ``room_cells`` of a ``walls`` cell (bool) that the inflation leaves free (cell units, centre
    to centre, as ``radius_cells``).
    """
    t = np.asarray(traversability)
    unknown = ~np.isfinite(t)
    with np.errstate(invalid="ignore"):
        lethal = inflate(t <= lethal_below, radius_cells)
    cost = cost_from_traversability(np.where(unknown, 1.0, t))
    cost[unknown] = UNKNOWN_COST
    if walls is not None and room_cells > 0 and walls.any():
        cost[inflate(np.asarray(walls, dtype=bool), room_cells) & ~lethal] += np.float32(ROOM_COST)
    cost[lethal] = np.inf
    questionable = (region > 0) & ~np.asarray(probed, dtype=bool)
    return cost, lethal, unknown, questionable


def costmap_from_traversability(
    geometry: GridGeometry,
    traversability: np.ndarray,
    footprint_radius_m: float,
    lethal_below: float = 0.2,
    region: np.ndarray | None = None,
    probed: np.ndarray | None = None,
    room_m: float = 0.0,
    walls: np.ndarray | None = None,
) -> Costmap:
    """A whole-map :class:`Costmap` (the mapper's incremental one gives the same values);
    ``room_m`` (m) and ``walls``: see :func:`costmap_layers`' ``room_cells``."""
    if region is None:
        region = np.zeros(geometry.shape, dtype=np.int32)
    if probed is None:
        probed = np.zeros(geometry.shape, dtype=bool)
    cost, lethal, unknown, questionable = costmap_layers(
        traversability, region, probed, footprint_radius_m / geometry.resolution, lethal_below,
        room_m / geometry.resolution, walls)
    return Costmap(geometry, cost, lethal, unknown, questionable, float(footprint_radius_m))


def inflate(lethal: np.ndarray, radius_cells: float) -> np.ndarray:
    """Cells within ``radius_cells`` (cell units, Euclidean, centre to centre) of a lethal cell."""
    if radius_cells <= 0 or not lethal.any():
        return lethal.copy()
    if lethal.all():
        return lethal.copy()
    dist = ndimage.distance_transform_edt(~lethal)
    return dist <= radius_cells + 1e-9
