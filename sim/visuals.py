"""Visual-only scenery: the ground texture, plants and water (no collision, own segment ids).

Plants are many small blades (thin three-sided pyramids) of varied greens, heights and leans over a dark
undergrowth layer, merged into a few mesh bodies per patch (one per colour, chunked), so the
camera sees texture and height variation at the cost of a handful of bodies. Water is a
translucent blue sheet 1 cm above the ground. None of these has a collision shape: they neither
carry nor block the robot or the probe.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

#: Colours (RGBA) of the blades; the undergrowth; the water sheet.
PLANT_GREENS = (
    (0.16, 0.42, 0.12, 1.0),
    (0.22, 0.55, 0.16, 1.0),
    (0.30, 0.62, 0.20, 1.0),
    (0.12, 0.34, 0.10, 1.0),
    (0.40, 0.58, 0.18, 1.0),
)
UNDERGROWTH = (0.14, 0.30, 0.09, 1.0)
WATER_RGBA = (0.12, 0.32, 0.72, 0.6)
WATER_LIFT = 0.01  # m above the ground
UNDERGROWTH_LIFT = 0.006  # m
PLANT_SPACING = 0.085  # m, jittered grid of blades
MAX_MESH_VERTICES = 3000
GROUND_TEX_TILE = 2.0  # m, the ground texture repeats this often


def ground_texture(rng: np.random.Generator, size: int = 256) -> np.ndarray:
    """An earthy multi-scale noise texture: (size, size, 3) uint8 RGB, rows top first."""
    img = np.zeros((size, size), dtype=float)
    for cells, amp in ((4, 0.5), (16, 0.3), (64, 0.15), (size, 0.08)):
        coarse = rng.random((cells, cells))
        rep = size // cells
        img += amp * np.kron(coarse, np.ones((rep, rep)))
    img = (img - img.min()) / max(img.max() - img.min(), 1e-9)
    dark = np.array([78.0, 62.0, 44.0])
    light = np.array([168.0, 146.0, 112.0])
    return (dark + (light - dark) * img[..., None]).clip(0, 255).astype(np.uint8)


def texture_file(rgb: np.ndarray) -> str:
    """Write an (h, w, 3) uint8 RGB texture as an uncompressed TGA; its path (caller deletes)."""
    h, w = rgb.shape[:2]
    header = bytes([0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, w & 255, w >> 8, h & 255, h >> 8, 24, 32])
    fd, path = tempfile.mkstemp(prefix="terraprobe-ground-", suffix=".tga")
    with os.fdopen(fd, "wb") as fh:
        fh.write(header + rgb[:, :, ::-1].tobytes())
    return path


def ground_mesh(rects_z, cell: float = 0.5, tex_tile: float = GROUND_TEX_TILE) -> tuple[list, list, list]:
    """Upward quads over rectangles ``(x0, y0, x1, y1, z)`` split on a ``cell`` (m) grid, with
    texture coordinates tiling the texture every ``tex_tile`` m: (vertices, indices, uvs). The
    GUI's view of the ground floors (the camera ray-casts them: :mod:`terraprobe.sim.ground_caster`)."""
    V: list = []
    I: list = []
    UV: list = []
    for x0, y0, x1, y1, z in rects_z:
        xs = _splits(x0, x1, cell)
        ys = _splits(y0, y1, cell)
        for xa, xb in zip(xs[:-1], xs[1:]):
            for ya, yb in zip(ys[:-1], ys[1:]):
                ox = np.floor(xa / tex_tile + 1e-9) * tex_tile
                oy = np.floor(ya / tex_tile + 1e-9) * tex_tile
                b = len(V)
                for x, y in ((xa, ya), (xb, ya), (xb, yb), (xa, yb)):
                    V.append([x, y, z])
                    UV.append([(x - ox) / tex_tile, (y - oy) / tex_tile])
                I += [b, b + 1, b + 2, b, b + 2, b + 3]
    return V, I, UV


def covered_cells(grid, areas, margin: float = 0.15, raised=()) -> np.ndarray:
    """(nx, ny) bool: cells of ``grid`` that, grown by ``margin`` m, lie within one of the
    convex ``areas`` (``contains(x, y)``), i.e. under an opaque cover's sheet (made of whole
    5 cm cells, it may fall short of the area's edge by less than the margin). A cell whose grown
    box meets the bounding box of one of the ``raised`` areas (blocks and ramps: the sheet steps
    up over them and leaves gaps at their edges) is never covered."""
    cx, cy = grid.centres()
    half = grid.res / 2 + margin
    out = np.zeros(cx.shape, dtype=bool)
    for area in areas:
        inside = np.ones(cx.shape, dtype=bool)
        for sx in (-1, 1):
            for sy in (-1, 1):
                inside &= np.asarray(area.contains(cx + sx * half, cy + sy * half))
        out |= inside
    for area in raised:
        bx0, by0, bx1, by1 = area.bounds()
        out &= ~((cx - half < bx1) & (bx0 < cx + half) & (cy - half < by1) & (by0 < cy + half))
    return out


def _splits(a: float, b: float, cell: float) -> list[float]:
    inner = np.arange(np.floor(a / cell) + 1, np.ceil(b / cell)) * cell
    inner = inner[(inner > a + 1e-9) & (inner < b - 1e-9)]
    return [a, *inner.tolist(), b]


def _mesh_bodies(p, cid: int, vertices: list, indices: list, rgba, uvs: list | None = None,
                 texture: int | None = None) -> list[int]:
    """Visual-only static bodies holding the triangles, chunked under the vertex limit."""
    bodies = []
    if not vertices:
        return bodies
    verts = np.asarray(vertices, dtype=float)
    tris = np.asarray(indices, dtype=int).reshape(-1, 3)
    # chunk by triangles, remapping vertex indices
    per_chunk = max(1, MAX_MESH_VERTICES // 3)
    for k in range(0, len(tris), per_chunk):
        chunk = tris[k : k + per_chunk]
        used, inv = np.unique(chunk.reshape(-1), return_inverse=True)
        kw = {}
        if uvs is not None:
            kw["uvs"] = np.asarray(uvs, dtype=float)[used].tolist()
            kw["normals"] = [[0.0, 0.0, 1.0]] * len(used)
        vs = p.createVisualShape(
            p.GEOM_MESH,
            vertices=verts[used].tolist(),
            indices=inv.astype(int).tolist(),
            rgbaColor=list(rgba),
            physicsClientId=cid,
            **kw,
        )
        body = p.createMultiBody(0, -1, vs, [0, 0, 0], physicsClientId=cid)
        if texture is not None:
            p.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=cid)
        bodies.append(body)
    return bodies


def quads_mesh(rects, z_of, lift: float) -> tuple[list, list]:
    """Upward-facing quads over rectangles (x0, y0, x1, y1) at ``z_of(x, y) + lift``."""
    V: list = []
    I: list = []
    for x0, y0, x1, y1 in rects:
        b = len(V)
        for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
            V.append([x, y, float(z_of(x, y)) + lift])
        I += [b, b + 1, b + 2, b, b + 2, b + 3]
    return V, I


def plant_blades(area, rng: np.random.Generator, z_of) -> list[tuple[list, list]]:
    """Blade meshes (vertices, indices) per colour of :data:`PLANT_GREENS` filling ``area``."""
    x0, y0, x1, y1 = area.bounds()
    xs = np.arange(x0 + PLANT_SPACING / 2, x1, PLANT_SPACING)
    ys = np.arange(y0 + PLANT_SPACING / 2, y1, PLANT_SPACING)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    px = gx.ravel() + rng.uniform(-0.45, 0.45, gx.size) * PLANT_SPACING
    py = gy.ravel() + rng.uniform(-0.45, 0.45, gy.size) * PLANT_SPACING
    keep = np.asarray(area.contains(px, py))
    px, py = px[keep], py[keep]
    n = len(px)
    height = rng.uniform(0.08, 0.45, n) * rng.choice([0.6, 1.0, 1.0], n)
    width = rng.uniform(0.015, 0.035, n)
    lean = rng.normal(0.0, 0.25, (n, 2)) * height[:, None]
    colour = rng.integers(0, len(PLANT_GREENS), n)
    rot = rng.uniform(0, 2 * np.pi / 3, n)
    out = [([], []) for _ in PLANT_GREENS]
    corners = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    for i in range(n):
        V, I = out[colour[i]]
        z0 = float(z_of(px[i], py[i]))
        b = len(V)
        for a in corners + rot[i]:  # triangular base, counter-clockwise seen from above
            V.append([px[i] + width[i] * np.cos(a), py[i] + width[i] * np.sin(a), z0])
        V.append([px[i] + lean[i, 0], py[i] + lean[i, 1], z0 + height[i]])
        for a, bb in ((0, 1), (1, 2), (2, 0)):
            I += [b + a, b + bb, b + 3]  # outward-facing sides (the renderer culls back faces)
    return out
