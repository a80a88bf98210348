"""``map.png``: the top-down picture of a mission a person looks at (paper figure 6).

Traversability in the paper's colours (:mod:`terraprobe.viz.colors`), the planned path (purple),
the trajectory (blue), probe points (circles coloured by collapsibility C, labelled ``C=0.89``),
start (white S) and goal (gold G) markers, metre ticks along the edges, a legend and a scale bar.
x points right and y up.

Pillow only (no matplotlib): cells are scaled by an integer number of pixels (nearest neighbour),
at most ``max_px_per_cell`` (10) and so that the map's longer side stays within ``max_map_px``
(2000 px); a 16 m map at 0.05 m (320 cells) gets 6 px per cell, a 1000 x 1000 cell map 2 px.
Larger maps are sampled down. :func:`map_layout` gives the metre -> pixel transform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from terraprobe.terrain.grid import GridGeometry, GridMap
from terraprobe.viz.colors import (
    SEMI_TRAVERSABLE,
    SEMI_UNTRAVERSABLE,
    TRAVERSABLE,
    UNKNOWN,
    UNTRAVERSABLE,
    colorize_traversability,
    collapsibility_colour,
    grid_to_image,
)

__all__ = ["MapLayout", "colorize_traversability", "map_layout", "save_map_png", "render_map"]

PATH_COLOUR = (160, 32, 240)  # purple
TRAJECTORY_COLOUR = (20, 60, 255)  # blue
START_COLOUR = (255, 255, 255)
GOAL_COLOUR = (255, 200, 0)
BACKGROUND = (255, 255, 255)
INK = (0, 0, 0)


@dataclass(frozen=True)
class MapLayout:
    """Where the map lies in the picture: metres <-> pixels.

    The map image occupies ``[left, left + width) x [top, top + height)`` pixels of a canvas of
    ``canvas`` = (W, H) px; ``scale`` is px per metre along x and y (equal up to rounding);
    ``font_size`` (px) sets the text and legend sizes.
    """

    geometry: GridGeometry
    px_per_cell: float
    left: int
    top: int
    width: int
    height: int
    canvas: tuple[int, int]
    font_size: int = 12

    @property
    def scale(self) -> tuple[float, float]:
        """px per metre along x and along y."""
        nx, ny = self.geometry.shape
        r = self.geometry.resolution
        return (self.width / (nx * r), self.height / (ny * r))

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) map positions (m) -> (N, 2) float pixel positions (column, row)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))[:, :2]
        sx, sy = self.scale
        x0, y0 = self.geometry.origin
        u = self.left + (xy[:, 0] - x0) * sx
        v = self.top + self.height - (xy[:, 1] - y0) * sy
        return np.stack([u, v], axis=1)

    def cell_px(self, i: int, j: int) -> tuple[int, int]:
        """Integer pixel (column, row) at the centre of cell (i, j)."""
        nx, ny = self.geometry.shape
        u = self.left + (2 * i + 1) * self.width // (2 * nx)
        v = self.top + (2 * (ny - 1 - j) + 1) * self.height // (2 * ny)
        return (int(u), int(v))


def _font(size: int):
    """Pillow's default font: the bundled FreeType face at ``size`` px where FreeType is built in,
    else the fixed bitmap font."""
    from PIL import ImageFont, features

    if features.check("freetype2"):
        return ImageFont.load_default(size=size)
    return ImageFont.load_default()


def _legend_rows(lethal_below: float) -> list[list[tuple[str, str, tuple[int, int, int]]]]:
    """Legend rows of (kind, label, colour); kind: box, line, dot, ramp."""
    return [
        [("box", "traversable (T=1)", TRAVERSABLE),
         ("box", "semi-traversable", SEMI_TRAVERSABLE),
         ("box", "semi-untraversable", SEMI_UNTRAVERSABLE),
         ("box", f"untraversable (T<={_fmt(lethal_below)})", UNTRAVERSABLE),
         ("box", "unknown", UNKNOWN)],
        [("line", "planned path", PATH_COLOUR), ("line", "trajectory", TRAJECTORY_COLOUR),
         ("dot", "start", START_COLOUR), ("dot", "goal", GOAL_COLOUR),
         ("ramp", "probe C: 0 .. 1", INK)],
    ]


def _item_width(kind: str, label: str, font, fs: int) -> int:
    key = {"box": fs, "dot": fs, "line": 2 * fs, "ramp": 3 * fs}[kind]
    return key + 4 + int(font.getlength(label)) + fs


def map_layout(
    geometry: GridGeometry, *, px_per_cell: float | None = None, max_map_px: int = 2000,
    max_px_per_cell: int = 10, lethal_below: float = 0.2,
) -> MapLayout:
    """The layout :func:`save_map_png` uses for ``geometry`` (see the module docstring)."""
    nx, ny = geometry.shape
    if px_per_cell is None:
        fit = max_map_px / max(nx, ny)
        px_per_cell = float(min(max_px_per_cell, math.floor(fit))) if fit >= 1 else fit
    width = max(1, int(round(nx * px_per_cell)))
    height = max(1, int(round(ny * px_per_cell)))
    fs = int(np.clip(round(max(width, height) / 100), 11, 20))
    font = _font(fs)
    legend_w = max(sum(_item_width(k, lab, font, fs) for k, lab, _ in row)
                   for row in _legend_rows(lethal_below))
    left = 4 * fs
    pad = fs
    info_w = 16 * fs + int(font.getlength(_info(geometry)))  # scale bar + axes + extent text
    canvas_w = left + max(width + 4 * fs, legend_w, info_w) + pad  # 4 fs: the "x (m)" label
    canvas_h = 2 * fs + height + (fs + 10) + 3 * (fs + 8) + pad
    return MapLayout(geometry, float(px_per_cell), left, 2 * fs, width, height,
                     (canvas_w, canvas_h), fs)


def _points(a: Any) -> np.ndarray | None:
    """(N, 2+) array (or a terraprobe Path) -> (N, 2) float array, None if empty/absent."""
    if a is None:
        return None
    a = getattr(a, "points", a)
    a = np.asarray(a, dtype=np.float64)
    if a.size == 0:
        return None
    a = np.atleast_2d(a)[:, :2]
    a = a[np.all(np.isfinite(a), axis=1)]
    return a if len(a) else None


def _nice_step(span: float, target: int) -> float:
    """A 1-2-5 x 10^k step giving about ``target`` intervals over ``span``."""
    if span <= 0:
        return 1.0
    raw = span / max(target, 1)
    mag = 10 ** math.floor(math.log10(raw))
    for m in (1, 2, 5, 10):
        if m * mag >= raw:
            return m * mag
    return 10 * mag


def _fmt(v: float) -> str:
    return f"{v:g}"


def _info(geometry: GridGeometry) -> str:
    x0, y0, x1, y1 = (_fmt(round(v, 3)) for v in geometry.bounds)
    return f"x [{x0}, {x1}] m, y [{y0}, {y1}] m, {_fmt(geometry.resolution)} m/cell"


def _fallback_geometry(extra: Iterable[np.ndarray | None]) -> GridGeometry:
    pts = [p for p in extra if p is not None and len(p)]
    if pts:
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0) - 1.0, allp.max(axis=0) + 1.0
    else:
        lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    return GridGeometry.from_bounds((lo[0], lo[1], hi[0], hi[1]), 0.05)


def render_map(
    grid_map: GridMap | None,
    *,
    traversability_layer: str = "traversability",
    lethal_below: float = 0.2,
    planned_path: Any = None,
    trajectory: Any = None,
    probes: Sequence[Mapping[str, Any]] = (),
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    goal_tolerance: float | None = None,
    title: str = "",
    px_per_cell: float | None = None,
    max_map_px: int = 2000,
):
    """The picture :func:`save_map_png` writes, as a ``(PIL.Image.Image, MapLayout)`` pair."""
    from PIL import Image, ImageDraw

    path_xy = _points(planned_path)
    traj_xy = _points(trajectory)
    start_xy = _points(start)
    goal_xy = _points(goal)
    probes = list(probes or ())
    probe_xy = [_points(p.get("at")) for p in probes]

    note = ""
    if grid_map is None:
        geometry = _fallback_geometry([path_xy, traj_xy, start_xy, goal_xy, *probe_xy])
        t = np.full(geometry.shape, np.nan, dtype=np.float32)
        note = " (no map)"
    else:
        geometry = grid_map.geometry
        if traversability_layer in grid_map:
            t = np.asarray(grid_map[traversability_layer])
        else:
            t = np.full(geometry.shape, np.nan, dtype=np.float32)
            note = f" (no {traversability_layer!r} layer)"

    lay = map_layout(geometry, px_per_cell=px_per_cell, max_map_px=max_map_px,
                     lethal_below=lethal_below)
    cells = np.ascontiguousarray(grid_to_image(colorize_traversability(t, lethal_below)))
    map_img = Image.fromarray(cells, "RGB").resize((lay.width, lay.height), Image.Resampling.NEAREST)

    img = Image.new("RGB", lay.canvas, BACKGROUND)
    img.paste(map_img, (lay.left, lay.top))
    draw = ImageDraw.Draw(img)
    fs = lay.font_size
    font = _font(fs)
    ppc = lay.px_per_cell
    line_w = int(max(2, min(6, round(ppc * 0.6))))

    # Frame and metre ticks.
    x0, y0, x1, y1 = geometry.bounds
    right, bottom = lay.left + lay.width, lay.top + lay.height
    draw.rectangle([lay.left - 1, lay.top - 1, right, bottom], outline=INK)
    for lo, hi, axis in ((x0, x1, 0), (y0, y1, 1)):
        step = _nice_step(hi - lo, 8)
        v = math.ceil(lo / step - 1e-9) * step
        while v <= hi + 1e-9:
            if axis == 0:
                u = lay.to_px([[v, y0]])[0, 0]
                draw.line([u, bottom, u, bottom + 4], fill=INK)
                draw.text((u, bottom + 5), _fmt(round(v, 6)), fill=INK, font=font, anchor="mt")
            else:
                r = lay.to_px([[x0, v]])[0, 1]
                draw.line([lay.left - 5, r, lay.left - 1, r], fill=INK)
                draw.text((lay.left - 7, r), _fmt(round(v, 6)), fill=INK, font=font, anchor="rm")
            v += step
    draw.text((right + 6, bottom), "x (m)", fill=INK, font=font, anchor="lm")
    draw.text((lay.left - 7, lay.top - 3), "y (m)", fill=INK, font=font, anchor="rb")
    draw.text((lay.left + fs * 3, lay.top - 3), (title or "terraprobe map") + note, fill=INK,
              font=font, anchor="lb")

    # Path, then trajectory on top.
    for pts, colour, w in ((path_xy, PATH_COLOUR, line_w + 1), (traj_xy, TRAJECTORY_COLOUR, line_w)):
        if pts is not None:
            px = [tuple(p) for p in lay.to_px(pts)]
            if len(px) == 1:
                u, v = px[0]
                draw.ellipse([u - w, v - w, u + w, v + w], fill=colour)
            else:
                draw.line(px, fill=colour, width=w, joint="curve")

    # Goal tolerance, start, goal.
    mark = int(max(5, min(fs * 0.6, round(ppc * 1.5))))
    if goal_xy is not None and goal_tolerance:
        u, v = lay.to_px(goal_xy[0])[0]
        rad = goal_tolerance * lay.scale[0]
        draw.ellipse([u - rad, v - rad, u + rad, v + rad], outline=GOAL_COLOUR, width=2)
    for pts, colour, letter in ((start_xy, START_COLOUR, "S"), (goal_xy, GOAL_COLOUR, "G")):
        if pts is not None:
            u, v = lay.to_px(pts[0])[0]
            draw.ellipse([u - mark, v - mark, u + mark, v + mark], fill=colour, outline=INK, width=2)
            draw.text((u + mark + 2, v + mark), letter, fill=INK, font=font, anchor="lt")

    # Probes: circles coloured by C with a label on a white box.
    for p, at in zip(probes, probe_xy):
        if at is None:
            continue
        c = p.get("collapsibility")
        c = float(c) if c is not None else float("nan")
        u, v = lay.to_px(at[0])[0]
        r = mark
        draw.ellipse([u - r, v - r, u + r, v + r], fill=collapsibility_colour(c), outline=INK, width=2)
        label = f"C={c:.2f}" if math.isfinite(c) else "C=?"
        if p.get("valid") is False:
            label += " (invalid)"
        at_txt = (u + r + 3, v - r)
        box = draw.textbbox(at_txt, label, font=font, anchor="lb")
        draw.rectangle([box[0] - 2, box[1] - 2, box[2] + 2, box[3] + 2], fill=BACKGROUND, outline=INK)
        draw.text(at_txt, label, fill=INK, font=font, anchor="lb")

    # Legend rows, then the scale bar and axes.
    y = bottom + fs + 10
    for row in _legend_rows(lethal_below):
        x = lay.left
        for kind, label, colour in row:
            mid = y + fs // 2
            if kind == "box":
                draw.rectangle([x, y, x + fs, y + fs], fill=colour, outline=INK)
                key = fs
            elif kind == "dot":
                draw.ellipse([x, y, x + fs, y + fs], fill=colour, outline=INK)
                key = fs
            elif kind == "line":
                draw.line([x, mid, x + 2 * fs, mid], fill=colour, width=line_w)
                key = 2 * fs
            else:  # ramp of probe marker colours
                key = 3 * fs
                for k in range(key):
                    draw.line([x + k, y, x + k, y + fs], fill=collapsibility_colour(k / (key - 1)))
                draw.rectangle([x, y, x + key, y + fs], outline=INK)
            draw.text((x + key + 4, mid), label, fill=INK, font=font, anchor="lm")
            x += _item_width(kind, label, font, fs)
        y += fs + 8

    x = lay.left
    yy = y + fs // 2
    bar_m = _nice_step(x1 - x0, 6)
    while bar_m * lay.scale[0] > max(lay.width * 0.3, 8 * fs) and bar_m > 1e-6:
        bar_m /= 2
    bar_px = bar_m * lay.scale[0]
    draw.rectangle([x, yy - 2, x + bar_px, yy + 2], fill=INK)
    draw.line([x, yy - 5, x, yy + 5], fill=INK)
    draw.line([x + bar_px, yy - 5, x + bar_px, yy + 5], fill=INK)
    draw.text((x + bar_px + 6, yy), f"{_fmt(bar_m)} m", fill=INK, font=font, anchor="lm")
    x = int(x + bar_px + 6 + font.getlength(f"{_fmt(bar_m)} m") + 2 * fs)
    a = fs  # axes glyph: x right, y up
    draw.line([x, yy + a // 2, x + a, yy + a // 2], fill=INK, width=2)
    draw.text((x + a + 3, yy + a // 2), "x", fill=INK, font=font, anchor="lm")
    draw.line([x, yy + a // 2, x, yy - a // 2], fill=INK, width=2)
    draw.text((x + 3, yy - a // 2), "y", fill=INK, font=font, anchor="lm")
    draw.text((x + a + 3 * fs // 2, yy), _info(geometry), fill=INK, font=font, anchor="lm")
    return img, lay


def save_map_png(
    out_path: str | FsPath,
    grid_map: GridMap | None,
    *,
    traversability_layer: str = "traversability",
    lethal_below: float = 0.2,
    planned_path: Any = None,
    trajectory: Any = None,
    probes: Sequence[Mapping[str, Any]] = (),
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    goal_tolerance: float | None = None,
    title: str = "",
    px_per_cell: float | None = None,
    max_map_px: int = 2000,
) -> FsPath:
    """Write the top-down map picture to ``out_path`` (PNG) and return its path.

    ``grid_map``: the mission's map (its ``traversability_layer`` is drawn; a missing layer or
    ``grid_map=None`` gives an all-unknown picture, so a failed mission still gets a map.png).
    ``lethal_below``: T at or below it is drawn red. ``planned_path``: (N, 2) m or a
    :class:`terraprobe.types.Path`. ``trajectory``: (N, 2+) m, the robot's positions.
    ``probes``: report-style dicts ``{"at": [x, y], "collapsibility": C, "valid": bool}``.
    ``start`` / ``goal``: (x, y) m; ``goal_tolerance``: m, drawn as a circle.
    """
    img, _ = render_map(
        grid_map, traversability_layer=traversability_layer, lethal_below=lethal_below,
        planned_path=planned_path, trajectory=trajectory, probes=probes, start=start, goal=goal,
        goal_tolerance=goal_tolerance, title=title, px_per_cell=px_per_cell, max_map_px=max_map_px,
    )
    out = FsPath(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    img.save(out, format="PNG")
    return out
