"""The camera's view of the flat, textured ground floors, ray-cast instead of rasterised.

The ground fills most of every picture and cost TinyRenderer three quarters of a frame (14.5 of
19 ms at 320 x 240: it scans every triangle's screen bounding box pixel by pixel and shades
each covered pixel). Its floors are horizontal planes over a raster (:class:`Floors`: the top of
the hard and soft ground at z = 0, pit floors, the void under a crust), so each pixel's ray
meets them in closed form: the ray through pixel (u, v) of the intrinsics meets the plane z = h
at optical depth ``t = (h - c_z) / d_z`` with ``d`` the ray's direction in the map frame for unit
optical depth. The first floor a ray meets whose cell holds that floor is what the camera sees.

The colour is TinyRenderer's, worked out from its shader: a texel is sampled nearest, at column
``int(u S)`` and row ``int((1 - v) S)`` of the ``S x S`` texture, with ``(u, v)`` the position
in the texture tile (``tile`` m squares from the map origin), and scaled by the shader's light
intensity for an upward normal, ``0.6 + min(0.35 l_z + 0.05 l_z^2, 0.4)`` for the unit light
direction ``l`` (pybullet's default points along (-50, 30, 100)), truncated to an integer.
The rest of the world (plants, water, relief, crust tiles, the robot) is still rasterised by
TinyRenderer and the two are merged by depth (:meth:`terraprobe.sim.camera.FrameRenderer.arrays`);
tests/sim/test_ground_caster.py compares the result with TinyRenderer drawing the floors itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from terraprobe.sim.raster import Grid
from terraprobe.types import CameraIntrinsics

DEFAULT_LIGHT = (-50.0, 30.0, 100.0)  # pybullet's light direction for a z-up world
FLOOR_LIFT = 1e-4  # m, floors are drawn this far above their boxes' tops


def light_intensity(light_direction=None) -> np.float32:
    """TinyRenderer's shading factor for an upward-facing surface lit from ``light_direction``
    (any length; None: pybullet's default)."""
    l = np.asarray(DEFAULT_LIGHT if light_direction is None else light_direction, dtype=np.float64)
    lz = max(float(l[2] / np.linalg.norm(l)), 0.0)
    return np.float32(0.6 + min(0.35 * lz + 0.05 * lz * lz, 0.4))


@dataclass
class Floors:
    """Horizontal floors over a raster: ``level[i, j]`` indexes ``heights`` (m, highest first)
    for cell (i, j) of ``grid``, -1 where no floor is drawn (under an opaque cover); the texture
    (``S x S x 3`` uint8, rows top first) repeats every ``tile`` m. A world too wide to raster
    whole has plain ground beyond ``grid``: ``outer`` (xmin, ymin, xmax, ymax; m) holds the floor
    ``heights[outer_level]`` wherever ``grid`` does not reach (None: nothing beyond ``grid``)."""

    grid: Grid
    level: np.ndarray
    heights: np.ndarray
    texture: np.ndarray
    tile: float
    outer: tuple[float, float, float, float] | None = None
    outer_level: int = 0
    _rays: dict = field(default_factory=dict, repr=False)
    _shades: dict = field(default_factory=dict, repr=False)

    def cast(self, k: CameraIntrinsics, map_T_optical: np.ndarray, clip: tuple[float, float],
             light_direction=None) -> tuple[np.ndarray, np.ndarray]:
        """(optical depth (m, float32, ``inf`` where no floor is seen), rgb uint8) of the
        floors as the camera ``k`` at ``map_T_optical`` sees them, each (height, width), between
        the ``clip`` planes (near, far; m). Where no floor is seen the colour is meaningless."""
        near, far = clip
        g = self.grid
        f32 = np.float32
        d = self._directions(k)
        R = map_T_optical[:3, :3].astype(f32)
        cx, cy, cz = (f32(v) for v in map_T_optical[:3, 3])
        dx, dy, dz = d @ R[0], d @ R[1], d @ R[2]  # map-frame direction per unit optical depth
        n = len(d)
        depth = np.full(n, np.inf, dtype=f32)
        tx = np.zeros(n, dtype=f32)  # where the ray meets its floor, in texture tiles
        ty = np.zeros(n, dtype=f32)
        level = self.level.ravel()
        rays: np.ndarray | None = None  # None: all of them
        for li, h in enumerate(self.heights):
            if rays is not None and not len(rays):
                break
            ddx, ddy, ddz = (dx, dy, dz) if rays is None else (dx[rays], dy[rays], dz[rays])
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (f32(h + FLOOR_LIFT) - cz) / ddz
                gi = (cx + t * ddx - f32(g.x0)) * f32(1.0 / g.res)
                gj = (cy + t * ddy - f32(g.y0)) * f32(1.0 / g.res)
                # floors face up: a ray must go down to see one
                ok = (ddz < 0) & (t >= near) & (t <= far) & (gi >= 0) & (gi < g.nx) & (gj >= 0) & (gj < g.ny)
            cell = np.where(ok, gi, 0).astype(np.intp) * g.ny + np.where(ok, gj, 0).astype(np.intp)
            hit = ok & (level[cell] == li)
            if self.outer is not None and li == self.outer_level:  # the plain ground beyond the raster
                hit |= self._beyond(t, ddx, ddy, ddz, (cx, cy), (near, far), gi, gj)
            scale = f32(g.res / self.tile)  # grid cells -> texture tiles
            ux, uy = (gi + f32(g.x0 / g.res)) * scale, (gj + f32(g.y0 / g.res)) * scale
            on = ~hit & (ddz < 0) & (t < far)  # rays that passed this plane within range go on
            if rays is None:  # the first floor: most rays, masks are cheaper than indices
                np.copyto(depth, t, where=hit)
                np.copyto(tx, ux, where=hit)
                np.copyto(ty, uy, where=hit)
                rays = np.flatnonzero(on)
            else:
                idx = rays[hit]
                depth[idx], tx[idx], ty[idx] = t[hit], ux[hit], uy[hit]
                rays = rays[on]
        S = self.texture.shape[0]
        col = np.minimum(((tx - np.floor(tx)) * S).astype(np.intp), S - 1)
        row = np.minimum(((f32(1.0) - (ty - np.floor(ty))) * S).astype(np.intp), S - 1)
        colours = np.take(self._shaded(light_intensity(light_direction)), row * S + col)
        rgb = colours.view(np.uint8).reshape(n, 4)[:, :3]
        return depth.reshape(k.height, k.width), rgb.reshape(k.height, k.width, 3)

    def _beyond(self, t, ddx, ddy, ddz, c, clip, gi, gj) -> np.ndarray:
        """Rays that meet the floor at optical depth ``t`` within ``outer`` but off the raster."""
        g, (x0, y0, x1, y1) = self.grid, self.outer
        f32 = np.float32
        with np.errstate(invalid="ignore"):
            x, y = c[0] + t * ddx, c[1] + t * ddy
            off = ~((gi >= 0) & (gi < g.nx) & (gj >= 0) & (gj < g.ny))
            return ((ddz < 0) & (t >= clip[0]) & (t <= clip[1]) & off
                    & (x >= f32(x0)) & (x < f32(x1)) & (y >= f32(y0)) & (y < f32(y1)))

    def _shaded(self, intensity: np.float32) -> np.ndarray:
        """The texture as TinyRenderer shades it (truncated), one packed uint32 RGBX per texel."""
        key = float(intensity)
        if key not in self._shades:
            rgb = (self.texture.astype(np.float32) * intensity).astype(np.uint8)
            rgbx = np.concatenate([rgb, np.zeros(rgb.shape[:2] + (1,), np.uint8)], axis=2)
            self._shades[key] = np.ascontiguousarray(rgbx).view(np.uint32).ravel()
        return self._shades[key]

    def _directions(self, k: CameraIntrinsics) -> np.ndarray:
        """Each pixel's ray (optical frame, z = 1), row-major: (height * width, 3)."""
        key = (k.fx, k.fy, k.cx, k.cy, k.width, k.height)
        if key not in self._rays:
            u, v = np.meshgrid(np.arange(k.width, dtype=float), np.arange(k.height, dtype=float))
            d = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1)
            self._rays[key] = d.reshape(-1, 3).astype(np.float32)
        return self._rays[key]
