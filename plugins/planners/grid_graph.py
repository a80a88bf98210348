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
        dst[...] = node[max(0, di) : nx + min(0, di) or None, max(0, dj) : ny + min(0, dj) or None]
        indices[..., k] = nb
    indices = indices.reshape(-1)
    indptr = np.arange(0, 8 * n + 1, 8, dtype=np.int32)
    indices.flags.writeable = False
    indptr.flags.writeable = False
    _STRUCTURES[key] = (indices, indptr)
    while len(_STRUCTURES) > _MAX_CACHED:
        _STRUCTURES.popitem(last=False)
    return indices, indptr


def _shifted(a: np.ndarray, di: int, dj: int, fill: float) -> np.ndarray:
    """``out[i, j] = a[i + di, j + dj]`` (``fill`` outside), as a view into a padded copy."""
    nx, ny = a.shape
    return a[1 + di : 1 + di + nx - 2, 1 + dj : 1 + dj + ny - 2]


def edge_weights(cost: np.ndarray, resolution: float, potential: np.ndarray | None = None) -> np.ndarray:
    """Edge weights (float64, length ``8 nx ny``, CSR order) for per-metre ``cost`` (nx, ny).

    ``weight = step length (m) * (cost[u] + cost[v]) / 2``. With ``potential`` (an (nx, ny)
    consistent heuristic ``h``), the A* reduced weight ``weight + h[v] - h[u]`` (clipped at 0
    against rounding) is returned instead: Dijkstra on reduced weights is A* (same optimal
    paths, distance to v shifted by ``h[v] - h[start]``).
    """
    nx, ny = cost.shape
    c = np.asarray(cost, dtype=np.float64)
    cp = np.pad(c, 1, constant_values=np.inf)
    hp = None if potential is None else np.pad(np.asarray(potential, dtype=np.float64), 1, constant_values=0.0)
    w = np.empty((8, nx, ny))
    for k, (di, dj) in enumerate(DIRECTIONS):
        out = w[k]
        np.add(c, _shifted(cp, di, dj, np.inf), out=out)
        out *= 0.5 * resolution * _STEP[k]
        if hp is not None:
            out += _shifted(hp, di, dj, 0.0)
            out -= potential
    wt = np.ascontiguousarray(w.reshape(8, nx * ny).T).reshape(-1)
    if potential is not None:
        np.maximum(wt, 0.0, out=wt)
    return wt


def octile(ij: np.ndarray, goal: tuple[int, int], resolution: float) -> np.ndarray:
    """Octile distance (m) from every cell of an (nx, ny) grid to ``goal``: the length of the
    shortest 8-connected path, a consistent lower bound for the planners' metric at cost >= 1."""
    raise NotImplementedError  # pragma: no cover - replaced below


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
    c = np.asarray(cost, dtype=np.float64)[ij[:, 0], ij[:, 1]]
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
    bs, bg = (start[0] // f, start[1] // f), (goal[0] // f, goal[1] // f)
    if not (bs[0] < bx and bs[1] < by and bg[0] < bx and bg[1] < by):
        return math.inf
    blocks = np.asarray(cost[: bx * f, : by * f], dtype=np.float32).reshape(bx, f, by, f).max(axis=(1, 3))
    if not (np.isfinite(blocks[bs]) and np.isfinite(blocks[bg])):
        return math.inf
    w = edge_weights(blocks, resolution * f)
    res = search(w, (bx, by), bs[0] * by + bs[1])
    g = bg[0] * by + bg[1]
    if not np.isfinite(res.dist[g]):
        return math.inf
    nodes = walk_back(res.pred, bs[0] * by + bs[1], g)
    centres = np.stack([nodes // by, nodes % by], axis=1) * f + f // 2
    pieces = [line_cells(start, tuple(centres[0]))]
    for a, b in zip(centres[:-1], centres[1:]):
        pieces.append(line_cells(tuple(a), tuple(b))[1:])
    pieces.append(line_cells(tuple(centres[-1]), goal)[1:])
    cells = np.concatenate(pieces)
    return cells_cost(cost, cells, resolution)
