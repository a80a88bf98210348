"""A grid map: one geometry (origin, resolution, shape) plus named float32 layers.

Cell ``(i, j)`` covers x in ``[x0 + i r, x0 + (i + 1) r)`` and y in ``[y0 + j r, y0 + (j + 1) r)``;
layer arrays have shape ``(nx, ny)`` and are indexed ``layer[i, j]`` (i along x, j along y).
NaN means "no measurement". Layer names follow DESIGN section 3.

A map's geometry may change over time (a growing map, :mod:`.growth`): :meth:`GridMap.regrid`
moves every layer onto a new geometry on the same cell lattice (same resolution, origins a whole
number of cells apart), so each value stays at the same world position; cells new to the map take
their layer's fill (NaN, 0 or False). :func:`regrid_array` does the same for one array kept
outside the map (e.g. the cells the robot stood on). A consumer that keeps per-cell state across
calls compares ``geometry`` with the one it saw last and regrids (or rebuilds) when it changed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class GridGeometry:
    """Origin (m, map frame, corner of cell (0, 0)), resolution (m per cell), shape (nx, ny)."""

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    @classmethod
    def from_bounds(cls, bounds: tuple[float, float, float, float], resolution: float) -> GridGeometry:
        """The smallest grid covering ``bounds`` = (xmin, ymin, xmax, ymax) in m."""
        x0, y0, x1, y1 = bounds
        nx = max(1, int(np.ceil((x1 - x0) / resolution - 1e-9)))
        ny = max(1, int(np.ceil((y1 - y0) / resolution - 1e-9)))
        return cls((float(x0), float(y0)), float(resolution), (nx, ny))

    @property
    def size(self) -> tuple[float, float]:
        """Extent along x and y (m)."""
        return (self.shape[0] * self.resolution, self.shape[1] * self.resolution)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in m."""
        x0, y0 = self.origin
        sx, sy = self.size
        return (x0, y0, x0 + sx, y0 + sy)

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) positions (m) -> (N, 2) int cell indices (may lie outside the grid)."""
        xy = np.asarray(xy, dtype=np.float64)
        return np.floor((xy - np.asarray(self.origin)) / self.resolution).astype(np.int64)

    def cell_to_world(self, ij: np.ndarray) -> np.ndarray:
        """(N, 2) cell indices -> (N, 2) cell-centre positions (m)."""
        ij = np.asarray(ij, dtype=np.float64)
        return np.asarray(self.origin) + (ij + 0.5) * self.resolution

    def inside(self, ij: np.ndarray) -> np.ndarray:
        """Boolean mask of the (N, 2) cell indices that lie inside the grid."""
        ij = np.asarray(ij)
        return (ij[..., 0] >= 0) & (ij[..., 0] < self.shape[0]) & (ij[..., 1] >= 0) & (ij[..., 1] < self.shape[1])

    def cell_offset(self, other: GridGeometry) -> tuple[int, int]:
        """(di, dj) such that cell (i, j) of ``other`` is cell (i + di, j + dj) of this grid.

        Both grids must share one lattice: the same resolution and origins a whole number of cells
        apart (to 1e-6 cell); a ``ValueError`` otherwise."""
        if not math.isclose(self.resolution, other.resolution, rel_tol=1e-9):
            raise ValueError(f"grids of resolution {self.resolution} m and {other.resolution} m share no lattice")
        off = [(o - s) / self.resolution for s, o in zip(self.origin, other.origin)]
        cells = [round(v) for v in off]
        if any(abs(v - c) > 1e-6 for v, c in zip(off, cells)):
            raise ValueError(f"origins {self.origin} and {other.origin} are not a whole number of "
                             f"{self.resolution} m cells apart")
        return cells[0], cells[1]

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Two (nx, ny) arrays with the x and y of every cell centre (m)."""
        xs = self.origin[0] + (np.arange(self.shape[0]) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(self.shape[1]) + 0.5) * self.resolution
        return np.meshgrid(xs, ys, indexing="ij")


def default_fill(dtype: np.dtype | type) -> float | int | bool:
    """The "nothing here" value of a layer of ``dtype``: NaN (float), 0 (integer), False (bool)."""
    dt = np.dtype(dtype)
    if dt == bool:
        return False
    return 0 if dt.kind in "iu" else np.nan


def regrid_array(values: np.ndarray, old: GridGeometry, new: GridGeometry,
                 fill: float | int | bool | None = None) -> np.ndarray:
    """``values`` over grid ``old`` moved onto grid ``new`` (same lattice): the overlap keeps its
    values at the same world positions, cells new to the map take ``fill`` (default: the dtype's
    :func:`default_fill`). Returns a new ``new.shape`` array of the same dtype."""
    values = np.asarray(values)
    if values.shape != old.shape:
        raise ValueError(f"array has shape {values.shape}, its grid {old.shape}")
    di, dj = new.cell_offset(old)  # cell (i, j) of old is cell (i + di, j + dj) of new
    out = np.full(new.shape, default_fill(values.dtype) if fill is None else fill, dtype=values.dtype)
    i0, i1 = max(0, di), min(new.shape[0], di + old.shape[0])
    j0, j1 = max(0, dj), min(new.shape[1], dj + old.shape[1])
    if i0 < i1 and j0 < j1:
        out[i0:i1, j0:j1] = values[i0 - di : i1 - di, j0 - dj : j1 - dj]
    return out


@dataclass
class GridMap:
    """A geometry plus named float32 layers of shape ``geometry.shape`` (NaN = no measurement).

    ``fills`` holds each layer's "nothing here" value (what :meth:`add` filled it with), which
    cells new to the map take when :meth:`regrid` moves the map onto a new geometry."""

    geometry: GridGeometry
    layers: dict[str, np.ndarray] = field(default_factory=dict)
    fills: dict[str, float | int | bool] = field(default_factory=dict)

    def add(self, name: str, fill: float = np.nan, dtype: type = np.float32) -> np.ndarray:
        """Create (or reset) layer ``name`` filled with ``fill`` and return it."""
        self.layers[name] = np.full(self.geometry.shape, fill, dtype=dtype)
        self.fills[name] = fill
        return self.layers[name]

    def fill_of(self, name: str) -> float | int | bool:
        """Layer ``name``'s fill: the one given to :meth:`add`, else its dtype's default."""
        if name in self.fills:
            return self.fills[name]
        return default_fill(self.layers[name].dtype)

    def regrid(self, geometry: GridGeometry) -> None:
        """Move every layer onto ``geometry`` (same lattice, see :func:`regrid_array`): values
        stay at their world positions, cells new to the map take their layer's fill, cells
        outside ``geometry`` are dropped (keep them first if they matter: :mod:`.tiles`)."""
        if geometry == self.geometry:
            return
        old = self.geometry
        self.layers = {name: regrid_array(a, old, geometry, self.fill_of(name)) for name, a in self.layers.items()}
        self.geometry = geometry

    @property
    def nbytes(self) -> int:
        """Bytes held by the layers' arrays."""
        return sum(a.nbytes for a in self.layers.values())

    def __getitem__(self, name: str) -> np.ndarray:
        return self.layers[name]

    def __setitem__(self, name: str, values: np.ndarray) -> None:
        values = np.asarray(values)
        if values.shape != self.geometry.shape:
            raise ValueError(f"layer {name!r} has shape {values.shape}, the map {self.geometry.shape}")
        self.layers[name] = values

    def __contains__(self, name: str) -> bool:
        return name in self.layers

    def at(self, name: str, xy: np.ndarray) -> np.ndarray:
        """Values of layer ``name`` at (N, 2) positions (m); NaN outside the map."""
        ij = self.geometry.world_to_cell(np.atleast_2d(xy))
        ok = self.geometry.inside(ij)
        out = np.full(len(ij), np.nan, dtype=np.float64)
        out[ok] = self.layers[name][ij[ok, 0], ij[ok, 1]]
        return out
