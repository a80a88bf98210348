"""Half-open index boxes ``[i0, i1) x [j0, j1)`` on a grid: the unit of incremental work.

Every per-frame step works on the box of the cells a frame touched, grown by the margin the step
needs (the geometry window, the footprint radius), so per-frame cost does not grow with the map.
A growing map (:mod:`.growth`) also places its window on a tile lattice with boxes: there the
indices are lattice cells, and :meth:`Box.moved` carries a box from one window to the next.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Box:
    """Cells ``i0 <= i < i1``, ``j0 <= j < j1`` (may be empty)."""

    i0: int
    i1: int
    j0: int
    j1: int

    @classmethod
    def of_cells(cls, i: np.ndarray, j: np.ndarray) -> "Box":
        """The tightest box around cell indices ``i``, ``j`` (empty box for no cells)."""
        if len(i) == 0:
            return EMPTY
        return cls(int(i.min()), int(i.max()) + 1, int(j.min()), int(j.max()) + 1)

    @classmethod
    def full(cls, shape: tuple[int, int]) -> "Box":
        return cls(0, shape[0], 0, shape[1])

    @property
    def empty(self) -> bool:
        return self.i1 <= self.i0 or self.j1 <= self.j0

    @property
    def shape(self) -> tuple[int, int]:
        return (max(0, self.i1 - self.i0), max(0, self.j1 - self.j0))

    @property
    def slices(self) -> tuple[slice, slice]:
        return (slice(self.i0, self.i1), slice(self.j0, self.j1))

    def grow(self, margin: int, shape: tuple[int, int]) -> "Box":
        """This box grown by ``margin`` cells on every side, clipped to a grid of ``shape``."""
        if self.empty:
            return self
        return Box(max(0, self.i0 - margin), min(shape[0], self.i1 + margin),
                   max(0, self.j0 - margin), min(shape[1], self.j1 + margin))

    def union(self, other: "Box") -> "Box":
        if self.empty:
            return other
        if other.empty:
            return self
        return Box(min(self.i0, other.i0), max(self.i1, other.i1), min(self.j0, other.j0), max(self.j1, other.j1))

    def intersect(self, other: "Box") -> "Box":
        """The cells in both boxes (the empty box when they do not meet)."""
        box = Box(max(self.i0, other.i0), min(self.i1, other.i1), max(self.j0, other.j0), min(self.j1, other.j1))
        return EMPTY if box.empty else box

    def moved(self, di: int, dj: int) -> "Box":
        """This box ``di`` cells along i and ``dj`` along j (the empty box stays empty)."""
        if self.empty:
            return self
        return Box(self.i0 + di, self.i1 + di, self.j0 + dj, self.j1 + dj)

    def contains(self, other: "Box") -> bool:
        """Whether every cell of ``other`` lies in this box (always true for an empty ``other``)."""
        return other.empty or (self.i0 <= other.i0 and other.i1 <= self.i1
                               and self.j0 <= other.j0 and other.j1 <= self.j1)

    def within(self, outer: "Box") -> tuple[slice, slice]:
        """Slices that select this box out of an array covering ``outer`` (this box inside it)."""
        return (slice(self.i0 - outer.i0, self.i1 - outer.i0), slice(self.j0 - outer.j0, self.j1 - outer.j0))


EMPTY = Box(0, 0, 0, 0)
