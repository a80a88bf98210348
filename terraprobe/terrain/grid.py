"""A grid map: one geometry (origin, resolution, shape) plus named float32 layers.

Cell ``(i, j)`` covers x in ``[x0 + i r, x0 + (i + 1) r)`` and y in ``[y0 + j r, y0 + (j + 1) r)``;
layer arrays have shape ``(nx, ny)`` and are indexed ``layer[i, j]`` (i along x, j along y).
NaN means "no measurement". Layer names follow DESIGN section 3.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class GridGeometry:
    """Origin (m, map frame, corner of cell (0, 0)), resolution (m per cell), shape (nx, ny)."""

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    @classmethod
    def from_bounds(cls, bounds: tuple[float, float, float, float], resolution: float) -> "GridGeometry":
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

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Two (nx, ny) arrays with the x and y of every cell centre (m)."""
        xs = self.origin[0] + (np.arange(self.shape[0]) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(self.shape[1]) + 0.5) * self.resolution
        return np.meshgrid(xs, ys, indexing="ij")


@dataclass
class GridMap:
    """A geometry plus named float32 layers of shape ``geometry.shape`` (NaN = no measurement)."""

    geometry: GridGeometry
    layers: dict[str, np.ndarray] = field(default_factory=dict)

    def add(self, name: str, fill: float = np.nan, dtype: type = np.float32) -> np.ndarray:
        """Create (or reset) layer ``name`` filled with ``fill`` and return it."""
        self.layers[name] = np.full(self.geometry.shape, fill, dtype=dtype)
        return self.layers[name]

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
