"""Sparse map storage: fixed-size square tiles of named layers, kept only where something was seen.

The cell lattice is cut into tiles of ``tile_cells x tile_cells`` cells; tile ``(ti, tj)`` holds
lattice cells ``[ti T, (ti + 1) T) x [tj T, (tj + 1) T)``. A tile keeps only the layers that hold
something other than their fill (NaN, 0, False) over it, so ground never seen costs nothing and a
tile seen by the camera costs ``T^2`` cells times the bytes of the layers it holds. Memory grows
with the area seen, never with the distance walked or the bounding box of the walk.

:class:`TileStore` is the archive of a growing map (:mod:`.growth`): the tiles its dense window
leaves are stashed here and come back when the window returns over them. It knows nothing of
what the layers mean.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np

from terraprobe.terrain.box import Box

TileKey = tuple[int, int]


def holds_only(values: np.ndarray, fill: float | int | bool) -> bool:
    """Whether every value equals ``fill`` (NaN matches NaN)."""
    if isinstance(fill, float) and np.isnan(fill):
        return bool(np.isnan(values).all())
    return bool((values == fill).all())


class TileStore:
    """Tiles of named layers keyed by tile index (see the module doc)."""

    def __init__(self, tile_cells: int):
        if tile_cells < 1:
            raise ValueError(f"tile_cells must be >= 1, got {tile_cells}")
        self.tile_cells = int(tile_cells)
        self._tiles: dict[TileKey, dict[str, np.ndarray]] = {}

    # --- lattice arithmetic ------------------------------------------------------------------
    def tile_box(self, key: TileKey) -> Box:
        """The lattice cells of tile ``key``."""
        t = self.tile_cells
        return Box(key[0] * t, (key[0] + 1) * t, key[1] * t, (key[1] + 1) * t)

    def keys_over(self, box: Box) -> set[TileKey]:
        """Keys of the tiles that meet the lattice ``box``."""
        if box.empty:
            return set()
        t = self.tile_cells
        return {(ti, tj) for ti in range(box.i0 // t, (box.i1 - 1) // t + 1)
                for tj in range(box.j0 // t, (box.j1 - 1) // t + 1)}

    # --- storage -----------------------------------------------------------------------------
    def stash(self, key: TileKey, window: Box, layers: Mapping[str, np.ndarray],
              fills: Mapping[str, float | int | bool]) -> bool:
        """Keep the part of tile ``key`` that lies in ``window`` (the lattice box the ``layers``
        arrays cover), each layer only if it holds something; True when anything was kept."""
        tb = self.tile_box(key)
        part = tb.intersect(window)
        if part.empty:
            return False
        src, dst = part.within(window), part.within(tb)
        kept: dict[str, np.ndarray] = {}
        for name, a in layers.items():
            values = a[src]
            fill = fills[name]
            if holds_only(values, fill):
                continue
            tile = np.full((self.tile_cells, self.tile_cells), fill, dtype=a.dtype)
            tile[dst] = values
            kept[name] = tile
        if kept:
            self._tiles[key] = kept
        return bool(kept)

    def restore(self, key: TileKey, window: Box, layers: Mapping[str, np.ndarray]) -> Box:
        """Copy tile ``key`` into the arrays ``layers`` (covering the lattice box ``window``) and
        drop it from the store. Returns the lattice box written (empty when the store has no such
        tile). Layers the tile lacks keep what the arrays hold (their fill, in a new window)."""
        tile = self._tiles.pop(key, None)
        if tile is None:
            return Box(0, 0, 0, 0)
        tb = self.tile_box(key)
        part = tb.intersect(window)
        if part.empty:
            self._tiles[key] = tile  # nothing of it in this window: keep it
            return part
        dst, src = part.within(window), part.within(tb)
        for name, values in tile.items():
            if name in layers:
                layers[name][dst] = values[src]
        return part

    def __contains__(self, key: TileKey) -> bool:
        return key in self._tiles

    def __len__(self) -> int:
        return len(self._tiles)

    def items(self) -> Iterator[tuple[TileKey, dict[str, np.ndarray]]]:
        """(key, {layer: (T, T) array}) of every stored tile."""
        return iter(self._tiles.items())

    @property
    def cells(self) -> int:
        """Cells held: ``T^2`` per stored tile."""
        return len(self._tiles) * self.tile_cells**2

    @property
    def nbytes(self) -> int:
        """Bytes held by the stored tiles' arrays."""
        return sum(a.nbytes for tile in self._tiles.values() for a in tile.values())
