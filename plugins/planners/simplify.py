"""Path smoothing that stays collision-free: greedy line-of-sight shortcuts over a cell path.

A shortcut from cell centre ``a`` to cell centre ``b`` replaces the cell path between them when the
straight segment crosses no lethal cell (every cell it passes through, the exact supercover, is
finite) and its cost -- the exact line integral of the per-metre cost along the segment -- is no
more than that of the cells it replaces. For a path through cell centres the line integral equals
the graph cost (each step spends half its length in each cell), so the smoothed path never costs
more than the optimal cell path and never enters a lethal cell.
"""

from __future__ import annotations

import numpy as np

from terraprobe.terrain.grid import GridGeometry


def segment_cost(cost: np.ndarray, geometry: GridGeometry, a: np.ndarray, b: np.ndarray) -> float:
    """Line integral of per-metre ``cost`` along the segment ``a`` -> ``b`` (m, map frame).

    The segment is cut where it crosses cell borders; each piece is charged its length times the
    cost of the cell it lies in (inf when it lies in a lethal cell or outside the map)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    d = b - a
    length = float(np.hypot(d[0], d[1]))
    if length == 0.0:
        return 0.0
    r = geometry.resolution
    o = np.asarray(geometry.origin, dtype=np.float64)
    ts = [np.array([0.0, 1.0])]
    for ax in (0, 1):
        if abs(d[ax]) > 1e-12:
            u0, u1 = (a[ax] - o[ax]) / r, (b[ax] - o[ax]) / r
            lo, hi = sorted((u0, u1))
            k = np.arange(np.ceil(lo), np.floor(hi) + 1)
            ts.append((k - u0) / (u1 - u0))
    t = np.unique(np.clip(np.concatenate(ts), 0.0, 1.0))
    mids = a + d * (0.5 * (t[:-1] + t[1:]))[:, None]
    seg = np.diff(t) * length
    keep = seg > 0
    ij = geometry.world_to_cell(mids[keep])
    inside = geometry.inside(ij)
    if not inside.all():
        return float("inf")
    c = np.asarray(cost, dtype=np.float64)[ij[:, 0], ij[:, 1]]
    return float(np.sum(seg[keep] * c))


def simplify_path(cost: np.ndarray, geometry: GridGeometry, cells: np.ndarray) -> tuple[np.ndarray, float]:
    """Shortcut an 8-connected cell path; returns ``(points (M, 2) m, cost)``.

    Greedy: from each kept point, extend the segment as far along the path as it stays free and
    no more expensive than the cells it replaces; the first and last cell centres are kept."""
    cells = np.asarray(cells, dtype=np.int64)
    pts = geometry.cell_to_world(cells)
    n = len(pts)
    if n == 1:
        return pts, 0.0
    c = np.asarray(cost, dtype=np.float64)[cells[:, 0], cells[:, 1]]
    steps = np.linalg.norm(np.diff(cells, axis=0), axis=1) * geometry.resolution
    cum = np.concatenate([[0.0], np.cumsum(steps * 0.5 * (c[:-1] + c[1:]))])
    kept = [0]
    total = 0.0
    i = 0
    while i < n - 1:
        best_j, best_c = i + 1, cum[i + 1] - cum[i]
        j = i + 2
        while j < n:
            sc = segment_cost(cost, geometry, pts[i], pts[j])
            if not np.isfinite(sc) or sc > (cum[j] - cum[i]) + 1e-9:
                break
            best_j, best_c = j, sc
            j += 1
        kept.append(best_j)
        total += best_c
        i = best_j
    return pts[kept], float(total)
