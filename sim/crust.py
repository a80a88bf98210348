"""Collapsible ground: a crust of small static tiles over a void (DESIGN section 7).

Every physics step the rig hands in the normal loads (N) its contacts put on crust tiles; each
tile low-pass filters its load (time constant ``TAU``) and is removed once the filtered load
exceeds the material's capacity. The filter lets a brief touchdown spike pass while a sustained
stance load (or the probe's press) breaks the tile. Removed tiles leave a hole, and the edge of
a hole crumbles: a tile next to a removed one carries only ``EDGE_FACTOR`` of the capacity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Low-pass time constant of a tile's load (s).
TAU = 0.05
EDGE_FACTOR = 0.5


@dataclass
class Crust:
    """Tile bodies, their filtered loads (N) and the capacity (N)."""

    p: object
    cid: int
    bodies: list[int]
    capacity: float
    loads: dict[int, float] = field(default_factory=dict)
    removed: list[int] = field(default_factory=list)
    alive: set[int] = field(default_factory=set)
    cells: dict[int, tuple[int, int]] = field(default_factory=dict)  # body -> tile index
    weak: set[int] = field(default_factory=set)  # tiles at the edge of a hole

    def __post_init__(self) -> None:
        self.alive = set(self.bodies)
        self._at = {ij: b for b, ij in self.cells.items()}

    @classmethod
    def build(cls, p, cid, centres: np.ndarray, size: float, thickness: float, spec, texture: int) -> "Crust":
        half = [size / 2, size / 2, thickness / 2]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        pts = [[float(x), float(y), -thickness / 2] for x, y in centres]
        bodies: list[int] = []
        for k in range(0, len(pts), 512):  # batch in chunks
            chunk = pts[k : k + 512]
            ids = p.createMultiBody(0, col, vis, chunk[0], batchPositions=chunk, useMaximalCoordinates=True,
                                   physicsClientId=cid)
            bodies.extend(ids if isinstance(ids, (list, tuple)) else [ids])
        kw = {}
        if spec.stiffness is not None:
            kw = {"contactStiffness": spec.stiffness, "contactDamping": spec.damping}
        for b in bodies:
            p.changeDynamics(b, -1, lateralFriction=1.0, **kw, physicsClientId=cid)
            p.changeVisualShape(b, -1, textureUniqueId=texture, physicsClientId=cid)
        c = np.asarray(centres, dtype=float)
        ij = np.round((c - c.min(axis=0)) / size).astype(int)  # tile indices on the crust's own grid
        cells = {b: (int(i), int(j)) for b, (i, j) in zip(bodies, ij)}
        return cls(p, cid, bodies, float(spec.capacity), cells=cells)

    def hide(self, mask) -> int:
        """Stop drawing the tiles where ``mask`` (one bool per tile, in the order they were
        built) is True; returns how many. Under an opaque cover the tiles never show, whole or
        broken, yet TinyRenderer would rasterise each of them every frame (~15 ms under the
        paper mission's bush)."""
        hidden = [b for b, h in zip(self.bodies, mask) if h]
        for b in hidden:
            self.p.changeVisualShape(b, -1, rgbaColor=[1, 1, 1, 0], physicsClientId=self.cid)
        return len(hidden)

    def update(self, contact_loads: dict[int, float], dt: float) -> list[int]:
        """Filter this step's loads (tile body -> N); remove and return the tiles that gave way."""
        a = min(1.0, dt / TAU)
        for b in set(self.loads) | set(contact_loads):
            lp = self.loads.get(b, 0.0)
            lp += a * (contact_loads.get(b, 0.0) - lp)
            if lp < 1e-3 and b not in contact_loads:
                self.loads.pop(b, None)
            else:
                self.loads[b] = lp
        weak_cap = EDGE_FACTOR * self.capacity
        broken = [b for b, lp in self.loads.items() if lp > (weak_cap if b in self.weak else self.capacity)]
        for b in broken:
            self.p.removeBody(b, physicsClientId=self.cid)
            self.loads.pop(b)
            self.alive.discard(b)
            self.removed.append(b)
            i, j = self.cells.get(b, (None, None))
            if i is not None:
                for di in (-1, 0, 1):
                    for dj in (-1, 0, 1):
                        n = self._at.get((i + di, j + dj))
                        if n is not None and n in self.alive:
                            self.weak.add(n)
        return broken
