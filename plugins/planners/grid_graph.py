"""The 8-connected grid graph the path planners search, built on ``scipy.sparse.csgraph``.

Cells are graph nodes, numbered in C order (``node = i * ny + j``, i along x). Every node has
exactly eight outgoing edges, one per direction in :data:`DIRECTIONS`, so the CSR index structure
(``indptr = 8 * node``, ``indices`` = the neighbour's node) depends only on the grid shape: it is
built once per shape and cached (:func:`graph_structure`). An edge that would leave the grid
points back at its own node with weight ``inf``, so it never improves a distance.

Edge weight (the planners' cost unit, "metre-equivalents"): step length (m, ``r`` or ``r sqrt 2``)
times the mean of the two cells' per-metre cost. An edge touching a lethal (``inf``) cell has
weight ``inf`` and is never relaxed, so no finite path enters a lethal cell. Weights are computed
in float64 (what csgraph works in) with eight slice operations, no gathers.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

#: (di, dj) of the eight neighbours, in CSR column order.
DIRECTIONS: tuple[tuple[int, int], ...] = (
    (-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1),
)
_STEP = np.array([math.sqrt(2.0) if di and dj else 1.0 for di, dj in DIRECTIONS])

_STRUCTURES: "OrderedDict[tuple[int, int], tuple[np.ndarray, np.ndarray]]" = OrderedDict()
_MAX_CACHED = 4


def graph_structure(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """``(indices, indptr)`` of the 8-connected CSR graph of a grid ``shape`` (cached, read-only)."""
    key = (int(shape[0]), int(shape[1]))
    hit = _STRUCTURES.get(key)
    if hit is not None:
        _STRUCTURES.move_to_end(key)
        return hit
    nx, ny = key
    n = nx * ny
    if 8 * n >= 2**31:
        raise ValueError(f"grid {nx} x {ny} is too large for an int32 graph")
    node = np.arange(n, dtype=np.int32).reshape(nx, ny)
    indices = np.empty((nx, ny, 8), dtype=np.int32)
    for k, (di, dj) in enumerate(DIRECTIONS):
        nb = node.copy()  # out-of-grid neighbours point back at the node itself (weight inf)
        dst = nb[max(0, -di) : nx - max(0, di), max(0, -dj) : ny - max(0, dj)]
        dst[...] = node[max(0, di) : nx + min(0, di), max(0, dj) : ny + min(0, dj)]
        indices[..., k] = nb
    indices = indices.reshape(-1)
    indptr = np.arange(0, 8 * n + 1, 8, dtype=np.int32)
    indices.flags.writeable = False
    indptr.flags.writeable = False
    _STRUCTURES[key] = (indices, indptr)
    while len(_STRUCTURES) > _MAX_CACHED:
        _STRUCTURES.popitem(last=False)
    return indices, indptr


def _weights_block(
    cp: np.ndarray,
    resolution: float,
    hp: np.ndarray | None,
    rows: slice,
    cols: slice,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """(8, bi, bj) edge weights of the cells ``[rows, cols]`` from the one-cell padded cost
    ``cp`` (and padded potential ``hp``), written into ``out`` when given."""
    r0, r1 = rows.start, rows.stop
    c0, c1 = cols.start, cols.stop
    centre = cp[1 + r0 : 1 + r1, 1 + c0 : 1 + c1]
    hc = None if hp is None else hp[1 + r0 : 1 + r1, 1 + c0 : 1 + c1]
    w = np.empty((8, r1 - r0, c1 - c0)) if out is None else out.reshape(8, r1 - r0, c1 - c0)
    for k, (di, dj) in enumerate(DIRECTIONS):
        out = w[k]
        np.add(centre, cp[1 + r0 + di : 1 + r1 + di, 1 + c0 + dj : 1 + c1 + dj], out=out)
        out *= 0.5 * resolution * _STEP[k]
        if hp is not None:
            out += hp[1 + r0 + di : 1 + r1 + di, 1 + c0 + dj : 1 + c1 + dj]
            out -= hc
    if hp is not None:
        np.maximum(w, 0.0, out=w)  # rounding only: a consistent potential keeps weights >= 0
    return w


def _pad(a: np.ndarray, fill: float) -> np.ndarray:
    return np.pad(np.asarray(a, dtype=np.float64), 1, constant_values=fill)


def edge_weights(
    cost: np.ndarray,
    resolution: float,
    potential: np.ndarray | None = None,
    out: np.ndarray | None = None,
    scratch: np.ndarray | None = None,
) -> np.ndarray:
    """Edge weights (float64, length ``8 nx ny``, CSR order) for per-metre ``cost`` (nx, ny).

    ``weight = step length (m) * (cost[u] + cost[v]) / 2``. With ``potential`` (an (nx, ny)
    consistent heuristic ``h``), the A* reduced weight ``weight + h[v] - h[u]`` (clipped at 0
    against rounding) is returned instead: Dijkstra on reduced weights is A* (same optimal
    paths, distance to v shifted by ``h[v] - h[start]``).

    ``out`` (float64, ``8 nx ny``) and ``scratch`` (float64, ``8 nx ny``) are optional buffers
    to reuse between calls: fresh 64 MB arrays per call on a 1000 x 1000 grid cost more in page
    faults than the arithmetic.
    """
    nx, ny = cost.shape
    n = nx * ny
    cp = _pad(cost, np.inf)
    hp = None if potential is None else _pad(potential, 0.0)
    w = _weights_block(cp, resolution, hp, slice(0, nx), slice(0, ny), scratch)
    if out is None:
        return np.ascontiguousarray(w.reshape(8, n).T).reshape(-1)
    out.reshape(n, 8)[...] = w.reshape(8, n).T
    return out


def update_edge_weights(
    weights: np.ndarray,
    cost: np.ndarray,
    resolution: float,
    rows: slice,
    cols: slice,
    potential: np.ndarray | None = None,
) -> None:
    """Recompute, in place, the weights of the edges leaving cells ``[rows, cols]``.

    After the cost of cells in a box changed, pass the box grown by one cell (edges *into* the
    box leave its one-cell rim)."""
    nx, ny = cost.shape
    r0, r1 = max(0, rows.start), min(nx, rows.stop)
    c0, c1 = max(0, cols.start), min(ny, cols.stop)
    if r0 >= r1 or c0 >= c1:
        return
    # pad only the window plus one cell of context
    sub_rows = slice(max(0, r0 - 1), min(nx, r1 + 1))
    sub_cols = slice(max(0, c0 - 1), min(ny, c1 + 1))
    cp = np.full((sub_rows.stop - sub_rows.start + 2, sub_cols.stop - sub_cols.start + 2), np.inf)
    cp[1:-1, 1:-1] = cost[sub_rows, sub_cols]
    hp = None
    if potential is not None:
        hp = np.zeros_like(cp)
        hp[1:-1, 1:-1] = potential[sub_rows, sub_cols]
    local_r = slice(r0 - sub_rows.start, r1 - sub_rows.start)
    local_c = slice(c0 - sub_cols.start, c1 - sub_cols.start)
    block = _weights_block(cp, resolution, hp, local_r, local_c)
    weights.reshape(nx, ny, 8)[r0:r1, c0:c1, :] = np.moveaxis(block, 0, -1)


def octile_field(shape: tuple[int, int], goal: tuple[int, int], resolution: float) -> np.ndarray:
    """(nx, ny) octile distance (m) of every cell to cell ``goal``."""
    nx, ny = shape
    di = np.abs(np.arange(nx, dtype=np.float64) - goal[0])[:, None]
    dj = np.abs(np.arange(ny, dtype=np.float64) - goal[1])[None, :]
    lo = np.minimum(di, dj)
    hi = np.maximum(di, dj)
    return (hi + (math.sqrt(2.0) - 1.0) * lo) * resolution


@dataclass
class SearchResult:
    """What one csgraph search returned: distances, predecessors (int32, -9999 = none)."""

    dist: np.ndarray
    pred: np.ndarray

    @property
    def reached(self) -> int:
        """Nodes given a finite distance (settled or labelled): the search's footprint."""
        return int(np.count_nonzero(np.isfinite(self.dist)))


def search(weights: np.ndarray, shape: tuple[int, int], start: int, limit: float = np.inf) -> SearchResult:
    """Single-source Dijkstra over the grid graph with ``weights`` (see :func:`edge_weights`),
    exploring only nodes whose distance is at most ``limit``."""
    indices, indptr = graph_structure(shape)
    n = shape[0] * shape[1]
    graph = csr_matrix((weights, indices, indptr), shape=(n, n), copy=False)
    dist, pred = dijkstra(graph, directed=True, indices=int(start), return_predecessors=True, limit=limit)
    return SearchResult(dist, pred)


def walk_back(pred: np.ndarray, start: int, goal: int) -> np.ndarray:
    """Node ids from ``start`` to ``goal`` along the predecessor tree."""
    nodes = [goal]
    node = goal
    guard = pred.shape[0]
    while node != start:
        node = int(pred[node])
        if node < 0 or len(nodes) > guard:
            raise RuntimeError("broken predecessor chain")  # cannot happen for a reached goal
        nodes.append(node)
    nodes.reverse()
    return np.asarray(nodes, dtype=np.int64)


def cells_cost(cost: np.ndarray, ij: np.ndarray, resolution: float) -> float:
    """Cost of an 8-connected cell sequence ``ij`` (K, 2): sum of step length x mean cell cost."""
    ij = np.asarray(ij, dtype=np.int64)
    if len(ij) < 2:
        return 0.0
    c = np.asarray(cost)[ij[:, 0], ij[:, 1]].astype(np.float64)
    steps = np.linalg.norm(np.diff(ij, axis=0), axis=1) * resolution
    return float(np.sum(steps * 0.5 * (c[:-1] + c[1:])))


def line_cells(a: tuple[int, int], b: tuple[int, int]) -> np.ndarray:
    """8-connected cells from ``a`` to ``b`` (both included): the Bresenham line, (K, 2) int64."""
    (i0, j0), (i1, j1) = a, b
    n = max(abs(i1 - i0), abs(j1 - j0))
    if n == 0:
        return np.array([[i0, j0]], dtype=np.int64)
    t = np.arange(n + 1) / n
    ii = np.rint(i0 + t * (i1 - i0)).astype(np.int64)
    jj = np.rint(j0 + t * (j1 - j0)).astype(np.int64)
    return np.stack([ii, jj], axis=1)


def coarse_upper_bound(
    cost: np.ndarray, start: tuple[int, int], goal: tuple[int, int], resolution: float, factor: int
) -> float:
    """The cost of *some* finite path from ``start`` to ``goal``, found on a coarse grid, or inf.

    Blocks of ``factor`` x ``factor`` cells (odd factor) take the largest cost of their cells, so
    a block is finite only when all its cells are. A path over finite blocks maps back to a fine
    path through those blocks (start -> its block centre -> block centres -> goal), every cell of
    which is finite; its fine cost bounds the optimum from above and lets the fine search stop
    there (``limit``). Narrow gaps that no whole block fits return inf (no bound, full search).
    """
    f = int(factor)
    nx, ny = cost.shape
    bx, by = nx // f, ny // f
    if f < 3 or f % 2 == 0 or bx < 2 or by < 2:
        return math.inf
    # a cell in the remainder strip joins the last whole block; the fine check below covers it
    bs = (min(start[0] // f, bx - 1), min(start[1] // f, by - 1))
    bg = (min(goal[0] // f, bx - 1), min(goal[1] // f, by - 1))
    # max over each f x f block, one axis at a time (a single reduction over axes (1, 3) of the
    # 4-d view runs ~5x slower: it strides across rows for every output element)
    fine = np.asarray(cost[: bx * f, : by * f], dtype=np.float32)
    blocks = fine.reshape(bx, f, by * f).max(axis=1).reshape(bx, by, f).max(axis=2)
    if not (np.isfinite(blocks[bs]) and np.isfinite(blocks[bg])):
        return math.inf
    w = edge_weights(blocks, resolution * f)
    res = search(w, (bx, by), bs[0] * by + bs[1])
    g = bg[0] * by + bg[1]
    if not np.isfinite(res.dist[g]):
        return math.inf
    nodes = walk_back(res.pred, bs[0] * by + bs[1], g)
    centres = np.stack([nodes // by, nodes % by], axis=1) * f + f // 2
    steps = np.diff(centres, axis=0) // f  # unit moves between neighbouring blocks
    between = centres[:-1, None, :] + np.arange(1, f + 1)[None, :, None] * steps[:, None, :]
    cells = np.concatenate(
        [line_cells(start, tuple(centres[0])), between.reshape(-1, 2), line_cells(tuple(centres[-1]), goal)[1:]]
    )
    return cells_cost(cost, cells, resolution)  # inf if a remainder-strip cell was lethal
