"""``hsv``: a classical colour + texture (+ optional height) segmenter built on OpenCV.

Per pixel:

* **plants**: hue in ``plants_hue``, saturation >= ``plants_min_saturation``, value >=
  ``plants_min_value``, and *textured*: the local mean of |Laplacian(V)| over a
  ``texture_window`` box is >= ``plants_min_texture``. Foliage is many small leaves with edges and
  shading between them; a painted block or a green rock is flat, so it fails the texture test.
* **water**: hue in ``water_hue``, saturation/value above their minimums, local texture <=
  ``water_max_texture`` (a water surface is flat; grown back by ``texture_window`` px to keep
  its own edges) and, when a depth return and the camera pose
  are available, the pixel lies at most ``water_max_height`` m above the map's z = 0 (water is a
  horizontal surface at ground level; a blue block's faces stand above it). A pixel without a
  depth return is water only if its viewing ray points below the horizon (the sky is not water).
* **flat surfaces are not plants**: green pixels with low texture that form a region at least
  ``texture_window`` px across (a block face, a painted rock) are grown by ``texture_window`` px
  and removed from plants, so the edges of such a surface (textured by the edge itself) are not
  taken for foliage. Leaves smaller than the window never form such a region.
* a morphological opening (``open_kernel``) removes speckle, a closing (``close_kernel``) fills
  pin holes, per class.

cv2 is imported when the segmenter is built, not when the plugin package is imported.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from terraprobe.plugins.segmenters.common import HeightMap, SegmenterError, check_frame
from terraprobe.plugins_api import Segmenter, as_params
from terraprobe.types import SEMANTIC_CLASSES, RGBDFrame, Segmentation

Hue = Annotated[float, Field(ge=0, le=360)]
Unit = Annotated[float, Field(ge=0, le=1)]
Kernel = Annotated[int, Field(ge=0, le=31)]


class HsvParams(BaseModel):
    """Thresholds of the ``hsv`` segmenter. Hue in degrees [0, 360), saturation and value in
    [0, 1], texture in grey levels (mean |Laplacian| of the 8-bit V channel), heights in m.

    A hue range ``[lo, hi]`` with ``lo > hi`` wraps around 360 (e.g. ``[340, 20]`` for red).

    The defaults were tuned (coordinate search, mIoU) on 48 frames the pybullet rig renders with
    seed 7 (neither the training nor the held-out seed). The rig renders flat faces without
    noise, so a texture floor of 0.5 suffices there; on a real, noisy camera raise
    ``plants_min_texture`` (4-8) and use a 3-5 px opening.
    """

    model_config = ConfigDict(extra="forbid", strict=True)

    plants_hue: Annotated[list[Hue], Field(min_length=2, max_length=2)] = Field(default_factory=lambda: [65.0, 165.0])
    plants_min_saturation: Unit = 0.35
    plants_min_value: Unit = 0.08
    plants_min_texture: Annotated[float, Field(ge=0, le=255)] = 0.5
    water_hue: Annotated[list[Hue], Field(min_length=2, max_length=2)] = Field(default_factory=lambda: [180.0, 250.0])
    water_min_saturation: Unit = 0.3
    water_min_value: Unit = 0.08
    water_max_texture: Annotated[float, Field(ge=0, le=255)] = 20.0
    #: m above map z = 0; pixels higher than this are not water. ``null`` disables the height cue.
    water_max_height: Annotated[float, Field(gt=0, le=5)] | None = 0.06
    #: Side (px, odd) of the box over which the Laplacian energy is averaged.
    texture_window: Annotated[int, Field(ge=1, le=31)] = 17
    #: Side (px) of the square opening / closing kernels; 0 or 1 disables the step.
    open_kernel: Kernel = 0
    close_kernel: Kernel = 0

    @model_validator(mode="after")
    def _odd_window(self) -> "HsvParams":
        if self.texture_window % 2 == 0:
            raise ValueError("texture_window must be odd")
        return self


def _hue_mask(cv2: Any, hue8: np.ndarray, rng: list[float]) -> np.ndarray:
    """Mask (uint8 0/255) of OpenCV hue (0..179, 2 degrees a step) inside a degree range."""
    lo, hi = int(round(rng[0] / 2.0)), int(round(rng[1] / 2.0))
    lo, hi = min(lo, 180), min(hi, 180)
    if lo <= hi:
        return cv2.inRange(hue8, lo, hi)
    return cv2.bitwise_or(cv2.inRange(hue8, lo, 180), cv2.inRange(hue8, 0, hi))


class HsvSegmenter(Segmenter):
    """Colour + texture (+ height) thresholds; see the module docstring for the rules."""

    name = "hsv"
    Params = HsvParams
    #: The classes it labels (what a mission's semantic class names are checked against).
    classes = SEMANTIC_CLASSES

    def __init__(self, params: "HsvParams | dict | None" = None, context: Any = None):
        try:
            import cv2
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise SegmenterError(
                self.name, "construction", "needs OpenCV: pip install 'terraprobe[vision]' (opencv-python-headless)"
            ) from exc
        self._cv2 = cv2
        self.params = as_params(HsvParams, params)
        self.classes = SEMANTIC_CLASSES
        p = self.params
        self._open = cv2.getStructuringElement(cv2.MORPH_RECT, (p.open_kernel,) * 2) if p.open_kernel > 1 else None
        self._close = cv2.getStructuringElement(cv2.MORPH_RECT, (p.close_kernel,) * 2) if p.close_kernel > 1 else None
        self._heights = HeightMap()
        self._win = cv2.getStructuringElement(cv2.MORPH_RECT, (p.texture_window, p.texture_window))
        # the texture of a pixel sees window/2 + 1 px around it (box + 3x3 Laplacian): grow by that
        self._grow = cv2.getStructuringElement(cv2.MORPH_RECT, (p.texture_window + 2, p.texture_window + 2))

    def _clean(self, mask: np.ndarray) -> np.ndarray:
        cv2 = self._cv2
        if self._open is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._open)
        if self._close is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._close)
        return mask

    def segment(self, frame: RGBDFrame) -> Segmentation:
        cv2, p, win = self._cv2, self.params, self._win
        h, w = check_frame(self.name, frame)
        rgb = np.ascontiguousarray(frame.rgb)
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        hue, sat, val = cv2.split(hsv)
        lap = cv2.Laplacian(val, cv2.CV_16S, ksize=3)
        energy = cv2.blur(cv2.convertScaleAbs(lap, alpha=0.25), (p.texture_window, p.texture_window))

        plants = _hue_mask(cv2, hue, p.plants_hue)
        plants &= cv2.inRange(sat, int(np.ceil(p.plants_min_saturation * 255)), 255)
        plants &= cv2.inRange(val, int(np.ceil(p.plants_min_value * 255)), 255)
        textured = cv2.inRange(energy, int(np.ceil(p.plants_min_texture)), 255)
        flat_green = cv2.bitwise_and(plants, cv2.bitwise_not(textured))
        flat_green = cv2.dilate(cv2.morphologyEx(flat_green, cv2.MORPH_OPEN, win), self._grow)
        plants &= textured
        plants &= cv2.bitwise_not(flat_green)

        water = _hue_mask(cv2, hue, p.water_hue)
        water &= cv2.inRange(sat, int(np.ceil(p.water_min_saturation * 255)), 255)
        water &= cv2.inRange(val, int(np.ceil(p.water_min_value * 255)), 255)
        # flat (low-texture) water, grown back by the window to recover its own edges (the
        # edge itself is textured), limited to water-coloured pixels
        flat = cv2.bitwise_and(water, cv2.inRange(energy, 0, int(np.floor(p.water_max_texture))))
        water &= cv2.dilate(flat, self._grow)
        if frame.depth is not None and np.shape(frame.depth) == (h, w):
            z, down = self._heights.heights(frame, with_rays=True)
            with np.errstate(invalid="ignore"):
                ok = np.where(np.isnan(z), down, True)  # no return: only below the horizon
                if p.water_max_height is not None:
                    ok &= ~(z > p.water_max_height)
            water &= ok.view(np.uint8) * np.uint8(255)

        plants = self._clean(plants)
        water = self._clean(water)
        labels = np.zeros((h, w), dtype=np.uint8)
        labels[water > 0] = 2
        labels[plants > 0] = 1
        return Segmentation(labels=labels, classes=self.classes)
