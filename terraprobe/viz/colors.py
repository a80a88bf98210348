"""Colours shared by ``map.png`` and the rerun recording (numpy only, no drawing library).

Grid layers are ``(nx, ny)`` arrays indexed ``[i, j]`` with i along x and j along y
(:mod:`terraprobe.terrain.grid`). A picture of the map, seen from above with x to the right and y
up, is ``(H, W) = (ny, nx)`` with row 0 at the *highest* y: :func:`grid_to_image` does that
transpose + flip. Rerun's ``GridMap`` archetype uses the same convention (its image row 0 is the
top edge, at ``translation.y + height * cell_size``), so one oriented picture serves both.
"""

from __future__ import annotations

import numpy as np

#: Traversability classes of DESIGN section 3 (paper 4.1) -> RGB colour (paper figure 6 colours).
TRAVERSABLE = (46, 204, 64)  # T == 1 (within FULL_TRAVERSABLE_TOL)
SEMI_TRAVERSABLE = (0, 110, 40)  # 0.5 < T < 1, dark green
SEMI_UNTRAVERSABLE = (139, 87, 42)  # lethal_below < T <= 0.5, brown
UNTRAVERSABLE = (220, 30, 30)  # T <= lethal_below (lethal) or T == 0, red
UNKNOWN = (128, 128, 128)  # NaN: no estimate yet, grey

#: T at or above ``1 - FULL_TRAVERSABLE_TOL`` counts as fully traversable (fused values are floats).
FULL_TRAVERSABLE_TOL = 1e-3

#: (label, colour) in legend order.
TRAVERSABILITY_LEGEND: tuple[tuple[str, tuple[int, int, int]], ...] = (
    ("traversable (T=1)", TRAVERSABLE),
    ("semi-traversable (0.5<T<1)", SEMI_TRAVERSABLE),
    ("semi-untraversable", SEMI_UNTRAVERSABLE),
    ("untraversable / lethal", UNTRAVERSABLE),
    ("unknown", UNKNOWN),
)

#: Segmentation class colours (RGBA); "none" is transparent. Other classes get a palette colour.
CLASS_COLOURS: dict[str, tuple[int, int, int, int]] = {
    "none": (0, 0, 0, 0),
    "plants": (40, 170, 60, 255),
    "water": (40, 120, 230, 255),
}

_PALETTE = np.array(
    [
        (230, 159, 0), (86, 180, 233), (0, 158, 115), (240, 228, 66), (0, 114, 178),
        (213, 94, 0), (204, 121, 167), (120, 120, 255), (255, 120, 120), (120, 200, 120),
    ],
    dtype=np.uint8,
)

# A compact viridis-like ramp (dark blue -> green -> yellow) for scalar layers.
_RAMP = np.array(
    [(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], dtype=np.float64
)


def classify_traversability(traversability: np.ndarray, lethal_below: float = 0.2) -> np.ndarray:
    """Class index per cell: 0 traversable, 1 semi-traversable, 2 semi-untraversable,
    3 untraversable (``T <= lethal_below`` or ``T <= 0``), 4 unknown (NaN). Same shape as input."""
    t = np.asarray(traversability, dtype=np.float64)
    out = np.full(t.shape, 4, dtype=np.uint8)
    known = np.isfinite(t)
    out[known & (t >= 1.0 - FULL_TRAVERSABLE_TOL)] = 0
    out[known & (t > 0.5) & (t < 1.0 - FULL_TRAVERSABLE_TOL)] = 1
    out[known & (t <= 0.5)] = 2
    out[known & ((t <= lethal_below) | (t <= 0.0))] = 3
    return out


def colorize_traversability(traversability: np.ndarray, lethal_below: float = 0.2) -> np.ndarray:
    """RGB uint8 picture of a traversability array, elementwise: shape ``(...)`` -> ``(..., 3)``.

    Colours follow DESIGN section 3 / paper figure 6: green T = 1, dark green (0.5, 1),
    brown [lethal_below, 0.5] (exclusive of lethal), red T <= lethal_below (lethal, includes 0),
    grey NaN (unknown). Orientation is untouched: pass a layer through :func:`grid_to_image` first
    (or after) for a y-up picture.
    """
    lut = np.array([c for _, c in TRAVERSABILITY_LEGEND], dtype=np.uint8)
    return lut.take(classify_traversability(traversability, lethal_below), axis=0)


def _gather_rgba(lut: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``lut[idx]`` for an ``(n, 4)`` uint8 table, one 4-byte word per cell (numpy's fancy
    indexing of a 2-D table is ~10x slower than ``take`` on a flat one)."""
    words = np.ascontiguousarray(lut, dtype=np.uint8).view(np.uint32).ravel()
    return words.take(idx).view(np.uint8).reshape(idx.shape + (4,))


def grid_to_image(layer: np.ndarray) -> np.ndarray:
    """``(nx, ny, ...)`` grid layer -> ``(ny, nx, ...)`` picture: x to the right, y up (row 0 =
    highest y). A view, not a copy (use ``np.ascontiguousarray`` before handing it to a C API)."""
    return np.swapaxes(np.asarray(layer), 0, 1)[::-1]


def _ramp_lut(levels: int = 256) -> np.ndarray:
    """``levels`` RGB colours sampled evenly along :data:`_RAMP` (linear between its stops)."""
    s = np.linspace(0.0, len(_RAMP) - 1, levels)
    k = np.minimum(s.astype(np.int64), len(_RAMP) - 2)
    f = (s - k)[:, None]
    return np.round(_RAMP[k] * (1.0 - f) + _RAMP[k + 1] * f).astype(np.uint8)


_RAMP_LUT = _ramp_lut()
#: The ramp as opaque RGBA, plus one transparent entry (for NaN: the ramp's first colour,
#: alpha 0) at the end.
_RAMP_RGBA = np.concatenate([np.column_stack([_RAMP_LUT, np.full(len(_RAMP_LUT), 255, np.uint8)]),
                             [[*_RAMP_LUT[0], 0]]]).astype(np.uint8)


def colorize_scalar(
    values: np.ndarray, vmin: float | None = None, vmax: float | None = None
) -> np.ndarray:
    """RGBA uint8 picture of a scalar array (viridis-like ramp), elementwise ``(...)`` -> ``(..., 4)``.

    The range defaults to the finite data's min and max; NaN is transparent (alpha 0). Values are
    quantised to 256 levels of the ramp (one table lookup per cell: cheap enough to colour every
    map layer of a recording).
    """
    v = np.asarray(values, dtype=np.float32)
    finite = np.isfinite(v)
    if vmin is None or vmax is None:
        if finite.any():
            w = np.where(finite, v, np.float32(np.nan))  # +-inf out of the range too
            lo, hi = float(np.nanmin(w)), float(np.nanmax(w))
        else:
            lo, hi = 0.0, 1.0
        vmin = lo if vmin is None else vmin
        vmax = hi if vmax is None else vmax
    span = vmax - vmin if vmax > vmin else 1.0
    scale = (len(_RAMP_LUT) - 1) / span
    s = np.where(finite, v, np.float32(vmin))
    s -= np.float32(vmin)
    s *= np.float32(scale)
    np.clip(s, 0.0, len(_RAMP_LUT) - 1, out=s)
    idx = np.rint(s).astype(np.uint16)
    idx[~finite] = len(_RAMP_LUT)  # the transparent entry
    return _gather_rgba(_RAMP_RGBA, idx)


def colorize_labels(ids: np.ndarray) -> np.ndarray:
    """RGBA uint8 picture of integer ids (e.g. the ``region`` layer): 0 / NaN transparent, every
    other id a palette colour. Elementwise ``(...)`` -> ``(..., 4)``."""
    v = np.asarray(ids, dtype=np.float64)
    ok = np.isfinite(v) & (v != 0)
    idx = np.where(ok, np.abs(v), 0).astype(np.int64) % len(_PALETTE)
    out = np.empty(v.shape + (4,), dtype=np.uint8)
    out[..., :3] = _PALETTE.take(idx, axis=0)
    out[..., 3] = np.where(ok, 255, 0)
    return out


def collapsibility_colour(c: float) -> tuple[int, int, int]:
    """Marker colour of a probe by collapsibility C in [0, 1]: cyan (hard, C = 0) to magenta
    (collapsible, C = 1); grey when C is NaN or None."""
    if c is None or not np.isfinite(c):
        return UNKNOWN
    c = float(np.clip(c, 0.0, 1.0))
    return (int(round(255 * c)), int(round(255 * (1.0 - c))), 255)


def class_colour(name: str, index: int) -> tuple[int, int, int, int]:
    """RGBA colour of a segmentation class (known classes fixed, others from a palette)."""
    if name in CLASS_COLOURS:
        return CLASS_COLOURS[name]
    r, g, b = (int(x) for x in _PALETTE[index % len(_PALETTE)])
    return (r, g, b, 255)
