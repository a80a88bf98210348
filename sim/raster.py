"""Rasterising mission areas onto a grid and merging equal cells into few rectangles.

The world builder turns the mission's patches (boxes, circles, polygons) into a grid of ground
keys and merges runs of equal keys into axis-aligned rectangles, so the ground is a few dozen
static boxes rather than one body per cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Grid:
    """A regular grid: lower-left corner (m), cell size (m), shape (nx, ny)."""

    x0: float
    y0: float
    res: float
    nx: int
    ny: int

    @classmethod
    def over(cls, bounds: tuple[float, float, float, float], res: float, margin: float = 0.0) -> "Grid":
        x0, y0, x1, y1 = bounds
        x0, y0, x1, y1 = x0 - margin, y0 - margin, x1 + margin, y1 + margin
        nx = max(1, int(np.ceil((x1 - x0) / res - 1e-9)))
        ny = max(1, int(np.ceil((y1 - y0) / res - 1e-9)))
        return cls(x0, y0, res, nx, ny)

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre coordinates, each (nx, ny) (m)."""
        xs = self.x0 + (np.arange(self.nx) + 0.5) * self.res
        ys = self.y0 + (np.arange(self.ny) + 0.5) * self.res
        return np.meshgrid(xs, ys, indexing="ij")


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle (m) carrying one key."""

    x0: float
    y0: float
    x1: float
    y1: float
    key: int

    @property
    def centre(self) -> tuple[float, float]:
        return (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1))

    @property
    def half(self) -> tuple[float, float]:
        return (0.5 * (self.x1 - self.x0), 0.5 * (self.y1 - self.y0))


def merge_rects(keys: np.ndarray, grid: Grid, skip: int | None = None) -> list[Rect]:
    """Cover the (nx, ny) integer ``keys`` with rectangles of equal key (``skip`` left out).

    Runs along y in each x column are merged with identical runs of the next column.
    """
    nx, ny = keys.shape
    open_: dict[tuple[int, int, int], int] = {}  # (j0, j1, key) -> i0
    out: list[tuple[int, int, int, int, int]] = []
    for i in range(nx + 1):
        runs: set[tuple[int, int, int]] = set()
        if i < nx:
            col = keys[i]
            edges = np.flatnonzero(np.diff(col)) + 1
            starts = np.concatenate([[0], edges])
            ends = np.concatenate([edges, [ny]])
            for a, b in zip(starts, ends):
                k = int(col[a])
                if skip is not None and k == skip:
                    continue
                runs.add((int(a), int(b), k))
        for run in list(open_):
            if run not in runs:
                out.append((open_.pop(run), i, run[0], run[1], run[2]))
        for run in runs:
            open_.setdefault(run, i)
    r = grid.res
    return [
        Rect(grid.x0 + i0 * r, grid.y0 + j0 * r, grid.x0 + i1 * r, grid.y0 + j1 * r, k)
        for i0, i1, j0, j1, k in sorted(out)
    ]
