"""Building the pybullet world of a mission: ground by material, relief, covers, the crust.

* Ground: the world (plus a 1.5 m margin) is rasterised at 0.1 m into ground keys (hard, soft,
  collapsible, one key per pit depth; later patches over earlier) and merged into static boxes
  whose tops are at z = 0. A world of more than :data:`MAX_GROUND_CELLS` cells (the schema
  allows 1 km sides) is rasterised only over the box holding its patches, relief, start and goal
  (plus the margin), and the rest of it is plain ``ground``: four large boxes, and one plain
  floor for the camera (:func:`ground_grid`). Nothing exists beyond the world and its margin. Soft boxes carry pybullet contact stiffness/damping; pits are holes
  with a floor box at ``-depth``; collapsible cells are a void (floor at ``-VOID_DEPTH``) under
  the crust of :mod:`terraprobe.sim.crust`. The boxes are not drawn: the camera ray-casts
  their tops from the same raster (:class:`terraprobe.sim.ground_caster.Floors`, textured),
  and only the GUI gets a mesh of them.
* Relief: ``ramp`` a tilted slab whose top rises ``rise`` along ``axis`` across the box,
  ``block`` boxes of ``height`` over the rasterised area, ``rocks`` a seeded field of spheres and
  boxes up to ``height`` (batched per size with ``batchPositions``). Relief is rigid.
* Covers (visual only, :mod:`terraprobe.sim.visuals`): plants and water, with their bodies
  mapped to :data:`terraprobe.types.SEMANTIC_CLASSES` for the camera's truth image.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from terraprobe.rig import GroundTruth
from terraprobe.sim import visuals
from terraprobe.sim.crust import Crust
from terraprobe.sim.ground_caster import FLOOR_LIFT, Floors
from terraprobe.sim.materials import CRUST_THICKNESS, CRUST_TILE_SIZE, PIT_DEPTH, TILE_SIZE, VOID_DEPTH, MaterialSpec
from terraprobe.sim.mission_schema import World, sim_world
from terraprobe.sim.raster import Grid, Rect, merge_rects
from terraprobe.types import SEMANTIC_CLASSES

GROUND_THICKNESS = 0.5  # m
MARGIN = 1.5  # m of plain ground beyond the world bounds
ROCK_DENSITY = 14.0  # rocks per m^2
GROUND_FRICTION = 1.0

HARD, SOFT, COLLAPSIBLE, PIT0 = 0, 1, 2, 3

#: Ground cells (TILE_SIZE m) rasterised at most: 4M cells, a 200 m x 200 m world at 0.1 m
#: (the raster and its lookups hold about 30 bytes a cell while the world is built).
MAX_GROUND_CELLS = 4_000_000


def ground_grid(mission) -> tuple[Grid, tuple[float, float, float, float] | None]:
    """The raster of the ground keys and, for a world wider than :data:`MAX_GROUND_CELLS`, the
    extent (xmin, ymin, xmax, ymax; m) of the plain ground around it (None: the raster is the
    whole world plus MARGIN). The raster's cells lie on the whole world's raster."""
    world = sim_world(mission)
    full = Grid.over(tuple(world.bounds), TILE_SIZE, MARGIN)
    if full.nx * full.ny <= MAX_GROUND_CELLS:
        return full, None
    spots = [(x, y, x, y) for x, y in (tuple(mission.robot.start[:2]), tuple(mission.goal.position))]
    boxes = [a.area.bounds() for a in (*world.patches, *world.relief)] + spots
    x0, y0 = min(b[0] for b in boxes) - MARGIN, min(b[1] for b in boxes) - MARGIN
    x1, y1 = max(b[2] for b in boxes) + MARGIN, max(b[3] for b in boxes) + MARGIN
    r = full.res
    i0, j0 = max(0, int(math.floor((x0 - full.x0) / r))), max(0, int(math.floor((y0 - full.y0) / r)))
    i1, j1 = min(full.nx, int(math.ceil((x1 - full.x0) / r))), min(full.ny, int(math.ceil((y1 - full.y0) / r)))
    if (i1 - i0) * (j1 - j0) > MAX_GROUND_CELLS:
        raise ValueError(f"the world's patches and relief spread over {(i1 - i0) * r:.0f} m x {(j1 - j0) * r:.0f} m: "
                         f"more than the {MAX_GROUND_CELLS} ground cells of {r} m the rig rasterises")
    outer = (full.x0, full.y0, full.x0 + full.nx * r, full.y0 + full.ny * r)
    return Grid(full.x0 + i0 * r, full.y0 + j0 * r, r, i1 - i0, j1 - j0), outer


def plain_strips(outer: tuple[float, float, float, float], grid: Grid) -> list[tuple[float, float, float, float]]:
    """The (xmin, ymin, xmax, ymax) rectangles (m) of ``outer`` that ``grid`` does not cover."""
    ox0, oy0, ox1, oy1 = outer
    gx0, gy0 = grid.x0, grid.y0
    gx1, gy1 = grid.x0 + grid.nx * grid.res, grid.y0 + grid.ny * grid.res
    strips = [(ox0, oy0, gx0, oy1), (gx1, oy0, ox1, oy1), (gx0, oy0, gx1, gy0), (gx0, gy1, gx1, oy1)]
    return [b for b in strips if b[2] - b[0] > 1e-9 and b[3] - b[1] > 1e-9]


@dataclass
class SimWorld:
    """The built world: terrain bodies, class of each visual body, crust, lookups."""

    world: World
    terrain_bodies: set[int] = field(default_factory=set)
    body_class: dict[int, int] = field(default_factory=dict)  # body id -> class index
    crust: Crust | None = None
    ramps: list = field(default_factory=list)  # (x0, y0, x1, y1, rise, axis)
    blocks: list = field(default_factory=list)  # (area, height, bounds (x0, y0, x1, y1))
    floors: Floors | None = None  # the ground floors the camera ray-casts
    floor_bodies: list[int] = field(default_factory=list)  # their mesh, with the GUI only

    def surface_height(self, x: float, y: float) -> float:
        """Nominal ground height (m) at (x, y): ramps and blocks; 0 elsewhere (pits included)."""
        h = 0.0
        for x0, y0, x1, y1, rise, axis in self.ramps:
            if x0 <= x <= x1 and y0 <= y <= y1:
                h = max(h, _ramp_height(x, y, x0, y0, x1, y1, rise, axis))
        for area, height, (x0, y0, x1, y1) in self.blocks:
            if x0 <= x <= x1 and y0 <= y <= y1 and bool(area.contains(x, y)):  # the fall check asks every step
                h = max(h, height)
        return h

    def ground_truth(self, x: float, y: float) -> GroundTruth:
        for patch in reversed(self.world.patches):
            if bool(patch.area.contains(x, y)):
                return GroundTruth(patch.name, patch.cover, patch.ground, round(patch.area.depth_inside(x, y), 4))
        return GroundTruth(None, "none", self.world.ground)

    def class_lut(self) -> np.ndarray:
        """Lookup table: ``lut[body_id + 1]`` = class index (0 for everything else)."""
        n = max(self.body_class, default=0) + 2
        lut = np.zeros(max(n, 2), dtype=np.uint8)
        for b, k in self.body_class.items():
            lut[b + 1] = k
        return lut


def _ramp_height(x, y, x0, y0, x1, y1, rise, axis):
    if axis == "x":
        f = (x - x0) / (x1 - x0)
    elif axis == "-x":
        f = (x1 - x) / (x1 - x0)
    elif axis == "y":
        f = (y - y0) / (y1 - y0)
    else:
        f = (y1 - y) / (y1 - y0)
    return rise * min(max(f, 0.0), 1.0)


def _box(p, cid, centre, half, rgba=None, orn=(0, 0, 0, 1), visual=True):
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half), physicsClientId=cid)
    vis = -1
    if visual:
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba or (1, 1, 1, 1)),
                                  physicsClientId=cid)
    return p.createMultiBody(0, col, vis, list(centre), list(orn), useMaximalCoordinates=True, physicsClientId=cid)


def build_world(p, cid: int, mission, materials: dict[str, MaterialSpec], rng: np.random.Generator,
                floor_mesh: bool = False) -> SimWorld:
    """Create every static body of the mission's ``world`` in client ``cid``; ``floor_mesh``: also a
    textured mesh of the ground floors, for the GUI (the camera ray-casts them)."""
    world = sim_world(mission)
    sim = SimWorld(world=world)
    texture = visuals.ground_texture(rng)
    tex_path = visuals.texture_file(texture)
    try:
        tex = p.loadTexture(tex_path, physicsClientId=cid)
    finally:
        os.unlink(tex_path)

    # ---- ground keys -------------------------------------------------------------------
    grid, outer = ground_grid(mission)
    if outer is not None and world.ground == "collapsible":
        raise ValueError("world.ground: collapsible ground everywhere needs a crust over the whole world, "
                         f"too wide for the rig ({MAX_GROUND_CELLS} cells of {TILE_SIZE} m at most); "
                         "make the ground hard or soft and the collapsible ground patches")
    cx, cy = grid.centres()
    depths: list[float] = []

    def key_of(material: str, depth: float | None) -> int:
        if material == "pit":
            d = float(depth if depth is not None else PIT_DEPTH)
            if d not in depths:
                depths.append(d)
            return PIT0 + depths.index(d)
        return {"hard": HARD, "soft": SOFT, "collapsible": COLLAPSIBLE}[material]

    keys = np.full(cx.shape, key_of(world.ground, None), dtype=np.int32)
    for patch in world.patches:
        inside = np.asarray(patch.area.contains(cx, cy))
        keys[inside] = key_of(patch.ground, patch.depth)

    def add_terrain(body, spec: MaterialSpec | None = None):
        kw = {}
        if spec is not None and spec.stiffness is not None:
            kw = {"contactStiffness": spec.stiffness, "contactDamping": spec.damping}
        p.changeDynamics(body, -1, lateralFriction=GROUND_FRICTION, **kw, physicsClientId=cid)
        sim.terrain_bodies.add(body)
        return body

    plain = key_of(world.ground, None)
    top_of = np.array([0.0, 0.0, -VOID_DEPTH] + [-d for d in depths])  # m, by key: its box's top
    rects = merge_rects(keys, grid)
    if outer is not None:
        rects += [Rect(*b, plain) for b in plain_strips(outer, grid)]
    for r in rects:
        (mx, my), (hx, hy) = r.centre, r.half
        top = float(top_of[r.key])
        spec = materials["soft" if r.key == SOFT else "hard"] if r.key in (HARD, SOFT) else None
        b = _box(p, cid, (mx, my, top - GROUND_THICKNESS / 2), (hx, hy, GROUND_THICKNESS / 2), visual=False)
        # TinyRenderer draws a body's collision shape when it has no visual; alpha 0 skips it
        p.changeVisualShape(b, -1, rgbaColor=[1, 1, 1, 0], physicsClientId=cid)
        add_terrain(b, spec)
    # the camera ray-casts the ground floors (terraprobe.sim.ground_caster); none at z = 0 under
    # plants, whose opaque undergrowth hides it (water does not). Floors below 0 stay: pits and
    # voids have no walls, a camera may look into them from the side
    plant_areas = [pt.area for pt in world.patches if pt.cover == "plants"]
    raised = [rel.area for rel in world.relief if rel.kind in ("block", "ramp")]
    tops = top_of[keys]
    heights = np.unique(tops if outer is None else np.append(tops, top_of[plain]))[::-1]
    level = np.searchsorted(-heights, -tops).astype(np.int16)
    level[(tops >= 0.0) & visuals.covered_cells(grid, plant_areas, margin=0.15, raised=raised)] = -1
    outer_level = int(np.searchsorted(-heights, -top_of[plain]))
    sim.floors = Floors(grid, level, heights, texture, visuals.GROUND_TEX_TILE, outer=outer, outer_level=outer_level)
    if floor_mesh:  # for the GUI's own view
        rects = [(r.x0, r.y0, r.x1, r.y1, heights[r.key] + FLOOR_LIFT) for r in merge_rects(level, grid, skip=-1)]
        if outer is not None:
            rects += [(*b, heights[outer_level] + FLOOR_LIFT) for b in plain_strips(outer, grid)]
        V, I, UV = visuals.ground_mesh(rects, tex_tile=visuals.GROUND_TEX_TILE)
        sim.floor_bodies = visuals._mesh_bodies(p, cid, V, I, (1, 1, 1, 1), UV, tex)

    # ---- collapsible crust ---------------------------------------------------------------
    collapsible = keys == COLLAPSIBLE
    if collapsible.any():
        # one crust tile per 2 x 2 ground cells that holds any collapsible cell (a tile that also
        # covers hard ground just rests on it)
        k = int(round(CRUST_TILE_SIZE / TILE_SIZE))
        nx, ny = collapsible.shape
        padded = np.zeros((-(-nx // k) * k, -(-ny // k) * k), dtype=bool)
        padded[:nx, :ny] = collapsible
        blocks = np.argwhere(padded.reshape(padded.shape[0] // k, k, padded.shape[1] // k, k).any(axis=(1, 3)))
        pos = np.stack([grid.x0 + (blocks[:, 0] + 0.5) * CRUST_TILE_SIZE, grid.y0 + (blocks[:, 1] + 0.5) * CRUST_TILE_SIZE], axis=1)
        spec = materials["collapsible"]
        sim.crust = Crust.build(p, cid, pos, CRUST_TILE_SIZE, CRUST_THICKNESS, spec, tex)
        for b in sim.crust.bodies:
            sim.terrain_bodies.add(b)
        # tiles 5 cm inside a plant sheet's reach sit at its own height and never show
        tiles = Grid(grid.x0, grid.y0, CRUST_TILE_SIZE, padded.shape[0] // k, padded.shape[1] // k)
        under = visuals.covered_cells(tiles, plant_areas, margin=0.05, raised=raised)
        sim.crust.hide(under[blocks[:, 0], blocks[:, 1]])

    # ---- relief ---------------------------------------------------------------------------
    for k, rel in enumerate(world.relief):
        rgba = tuple(rel.color) + (1.0,) if rel.color is not None else None
        if rel.kind == "ramp":
            x0, y0, x1, y1 = rel.area.box
            sim.ramps.append((x0, y0, x1, y1, rel.rise, rel.axis))
            along_x = rel.axis in ("x", "-x")
            length = (x1 - x0) if along_x else (y1 - y0)
            width = (y1 - y0) if along_x else (x1 - x0)
            ang = math.atan2(rel.rise, length)
            t = 0.3
            # rotation that tilts the slab's top up towards +axis
            if rel.axis == "x":
                orn = p.getQuaternionFromEuler([0, -ang, 0])
                n = (-math.sin(ang), 0.0, math.cos(ang))
            elif rel.axis == "-x":
                orn = p.getQuaternionFromEuler([0, ang, 0])
                n = (math.sin(ang), 0.0, math.cos(ang))
            elif rel.axis == "y":
                orn = p.getQuaternionFromEuler([ang, 0, 0])
                n = (0.0, -math.sin(ang), math.cos(ang))
            else:
                orn = p.getQuaternionFromEuler([-ang, 0, 0])
                n = (0.0, math.sin(ang), math.cos(ang))
            top = ((x0 + x1) / 2, (y0 + y1) / 2, rel.rise / 2)
            centre = tuple(top[i] - n[i] * t / 2 for i in range(3))
            half_len = length / (2 * math.cos(ang))
            half = (half_len, width / 2, t / 2) if along_x else (width / 2, half_len, t / 2)
            b = _box(p, cid, centre, half, rgba or (0.55, 0.5, 0.45, 1), orn)
            if rgba is None:
                p.changeVisualShape(b, -1, textureUniqueId=tex, physicsClientId=cid)
            add_terrain(b)
        elif rel.kind == "block":
            sim.blocks.append((rel.area, rel.height, rel.area.bounds()))
            bgrid = Grid.over(rel.area.bounds(), 0.05)
            bx, by = bgrid.centres()
            inside = np.asarray(rel.area.contains(bx, by)).astype(np.int32)
            for r in merge_rects(inside, bgrid, skip=0):
                (mx, my), (hx, hy) = r.centre, r.half
                add_terrain(_box(p, cid, (mx, my, rel.height / 2), (hx, hy, rel.height / 2),
                                 rgba or (0.5, 0.48, 0.45, 1)))
        else:  # rocks
            for b in _rocks(p, cid, rel, rng, rgba):
                add_terrain(b)

    # ---- covers -----------------------------------------------------------------------------
    plants = SEMANTIC_CLASSES.index("plants")
    water = SEMANTIC_CLASSES.index("water")
    for patch in world.patches:
        if patch.cover == "none":
            continue
        pgrid = Grid.over(patch.area.bounds(), 0.05)
        px, py = pgrid.centres()
        inside = np.asarray(patch.area.contains(px, py)).astype(np.int32)
        rects = [(r.x0, r.y0, r.x1, r.y1) for r in merge_rects(inside, pgrid, skip=0)]
        if patch.cover == "water":
            V, I = visuals.quads_mesh(rects, sim.surface_height, visuals.WATER_LIFT)
            for b in visuals._mesh_bodies(p, cid, V, I, visuals.WATER_RGBA):
                sim.body_class[b] = water
        else:
            V, I = visuals.quads_mesh(rects, sim.surface_height, visuals.UNDERGROWTH_LIFT)
            for b in visuals._mesh_bodies(p, cid, V, I, visuals.UNDERGROWTH):
                sim.body_class[b] = plants
            for rgba, (V, I) in zip(visuals.PLANT_GREENS, visuals.plant_blades(patch.area, rng, sim.surface_height)):
                for b in visuals._mesh_bodies(p, cid, V, I, rgba):
                    sim.body_class[b] = plants
    return sim


def _rocks(p, cid, rel, rng, rgba) -> list[int]:
    """A seeded field of spheres and boxes up to ``rel.height`` (m), batched by size."""
    x0, y0, x1, y1 = rel.area.bounds()
    n = int(rng.poisson(ROCK_DENSITY * (x1 - x0) * (y1 - y0)))
    xs = rng.uniform(x0, x1, n)
    ys = rng.uniform(y0, y1, n)
    keep = np.asarray(rel.area.contains(xs, ys))
    xs, ys = xs[keep], ys[keep]
    bodies: list[int] = []
    if len(xs) == 0:
        return bodies
    h = rel.height
    size_bucket = rng.integers(0, 3, len(xs))
    kind = rng.integers(0, 2, len(xs))
    greys = ((0.45, 0.43, 0.4, 1), (0.55, 0.52, 0.48, 1), (0.38, 0.36, 0.34, 1))
    for sb in range(3):
        top = h * (0.45 + 0.275 * sb)  # 45%, 72%, 100% of the height
        for kd in range(2):
            sel = (size_bucket == sb) & (kind == kd)
            if not sel.any():
                continue
            colour = list(rgba or greys[sb])
            if kd == 0:  # half-buried sphere
                r = max(top * 0.8, 0.01)
                col = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=cid)
                vis = p.createVisualShape(p.GEOM_SPHERE, radius=r, rgbaColor=colour, physicsClientId=cid)
                zc = top - r
                orn = (0, 0, 0, 1)
            else:  # box
                half = (top * 0.7, top * 0.5, top / 2)
                col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
                vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour, physicsClientId=cid)
                zc = top / 2
                orn = p.getQuaternionFromEuler([0, 0, 0.4 * sb + 0.3])
            pts = [[float(x), float(y), zc] for x, y in zip(xs[sel], ys[sel])]
            ids = p.createMultiBody(0, col, vis, pts[0], orn, batchPositions=pts, useMaximalCoordinates=True,
                                   physicsClientId=cid)
            bodies.extend(ids if isinstance(ids, (list, tuple)) else [ids])
    return bodies
