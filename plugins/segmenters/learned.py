"""``learned``: a small fully-convolutional residual network (torch, CPU inference).

The shipped weights (``learned.pt`` next to this file) were trained on frames the pybullet rig
renders; ``with: {weights: PATH}`` loads a model of your own, written by
:func:`terraprobe.plugins.segmenters.training.train` (or :func:`terraprobe.plugins.segmenters.weights.save_weights`). torch is imported when
the segmenter is built, never when the plugin package is imported.

Weight file format (``torch.save`` of a plain dict, loaded with ``weights_only=True``)::

    {"format": "terraprobe-segmenter", "version": 1, "arch": "tinyfcn-v1",
     "arch_kwargs": {"in_channels": 6, "n_classes": 3, "width": 16},
     "classes": ["none", "plants", "water"], "inputs": ["r", "g", "b", "depth", "height", "normal_z"],
     "depth_scale": 6.0, "size": [160, 120], "state_dict": {...}, "meta": {...}}

``inputs`` names the input planes (:mod:`terraprobe.plugins.segmenters.features`): any of
``r, g, b, depth, height, normal_z``. ``size`` is the (width, height) the network works at: a frame is resized to it (the scale
the network was trained at), and the logits are resized back to the frame's size.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy import ndimage

from terraprobe.plugins.segmenters.common import SegmenterError, check_frame
from terraprobe.plugins.segmenters.features import KNOWN_INPUTS, input_planes
from terraprobe.plugins.segmenters.weights import load_weights
from terraprobe.plugins_api import Segmenter, as_params
from terraprobe.types import SEMANTIC_CLASSES, RGBDFrame, Segmentation

SHIPPED_WEIGHTS = "learned.pt"


def shipped_weights_path() -> Path:
    """Path of the weights shipped in the package."""
    return Path(str(resources.files("terraprobe.plugins.segmenters").joinpath(SHIPPED_WEIGHTS)))


class LearnedParams(BaseModel):
    """Parameters of the ``learned`` segmenter."""

    model_config = ConfigDict(extra="forbid", strict=True)

    #: A weights file of your own (absolute, or relative to the working directory, or to the
    #: mission file's folder, ``context.base_dir``);
    #: ``null`` uses the shipped weights.
    weights: Annotated[str, Field(min_length=1, max_length=4096)] | None = None
    #: (width, height) the network runs at; ``null`` takes the size stored in the weights file.
    size: Annotated[list[Annotated[int, Field(ge=16, le=4096)]], Field(min_length=2, max_length=2)] | None = None
    #: If set, ``torch.set_num_threads(threads)`` when the segmenter is built (a process-wide
    #: setting); ``null`` leaves torch's thread count as the caller set it.
    threads: Annotated[int, Field(ge=1, le=256)] | None = None
    #: px: pixels this close (in a (2 n + 1)-square) to a pixel of another label are marked
    #: unsure (``Segmentation.sure``: the maps read them as class 0; the labels stay the
    #: arg-max, which the held-out score measures). The network's output is blurred across
    #: class boundaries, and many of its false positives sit there: a 1 px band takes them in
    #: and few of the true ones. 0 marks none.
    boundary_px: Annotated[int, Field(ge=0, le=8)] = 1
    #: Pixels whose top softmax probability is below this are marked unsure too. The
    #: network's false positives far off (2-3 m from the camera) are mostly unsure: 0.95 drops
    #: most of them and keeps most of the true plant pixels there. Fused frame after frame,
    #: those pixels would grow a halo of plant cells up to a metre round a bush. 0 marks none.
    min_confidence: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.95
    #: Hz: frames segmented (and so mapped) a second, at most (:attr:`Segmenter.rate_hz`). The
    #: paper runs its ResNet at 2 Hz beside a 5 Hz framework (Sec. 6); ``null``: every frame.
    rate_hz: Annotated[float, Field(gt=0, le=60, allow_inf_nan=False)] | None = 2.0


def first_argmax(scores: np.ndarray) -> np.ndarray:
    """(H, W) uint8 index of the largest of ``scores`` (K, H, W; K <= 256) per pixel, the first
    on ties: ``scores.argmax(0)``, with one comparison per class instead of a strided reduction
    (torch's ``argmax(0)`` on a (3, 240, 320) tensor took longer than the network)."""
    idx = np.zeros(scores.shape[1:], dtype=np.uint8)
    best = scores[0].copy()
    for k in range(1, scores.shape[0]):
        better = scores[k] > best
        idx[better] = k
        np.maximum(best, scores[k], out=best)
    return idx


def _resolve(path: str, context: Any) -> Path:
    p = Path(os.path.expanduser(path))
    if p.is_absolute() or p.exists():
        return p
    base = getattr(context, "base_dir", None)
    if base is not None and (Path(base) / p).exists():
        return Path(base) / p
    return p


class LearnedSegmenter(Segmenter):
    """Runs the network on the input planes its weights file names (colour, normalised depth,
    height, normal z) and takes the arg-max class per pixel."""

    name = "learned"
    Params = LearnedParams
    #: The classes it labels (what a mission's semantic class names are checked against).
    classes = SEMANTIC_CLASSES

    @classmethod
    def train(cls, out: str, **options: Any) -> dict[str, Any]:
        """Render frames, fit the network, write its weights to ``out`` and score them with this
        class (``terraprobe train-segmenter`` reaches this through the registry);
        :func:`terraprobe.plugins.segmenters.training.train` documents ``options``."""
        from terraprobe.plugins.segmenters.training import train

        return train(out, segmenter=cls, **options)

    def __init__(self, params: "LearnedParams | dict | None" = None, context: Any = None):
        try:
            import torch
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise SegmenterError(self.name, "construction", "needs torch: pip install 'terraprobe[learned]'") from exc
        from terraprobe.plugins.segmenters import _net

        self._torch = torch
        self.params = as_params(LearnedParams, params)
        p = self.params
        self.rate_hz = p.rate_hz
        if p.threads is not None:
            torch.set_num_threads(p.threads)
        path = _resolve(p.weights, context) if p.weights is not None else shipped_weights_path()
        if p.weights is None and not path.is_file():
            raise SegmenterError(self.name, "loading weights", f"the shipped weights {str(path)!r} are missing from the install")
        ckpt = load_weights(path, self.name)
        self.weights_path = path
        self.meta = dict(ckpt.get("meta", {}))
        inputs = list(ckpt["inputs"])
        unknown = [n for n in inputs if n not in KNOWN_INPUTS]
        if unknown or not inputs:
            raise SegmenterError(self.name, "loading weights",
                                 f"{str(path)!r}: unsupported inputs {unknown or inputs} (known: {', '.join(KNOWN_INPUTS)})")
        self.inputs = tuple(inputs)
        self._depth_scale = float(ckpt.get("depth_scale", 6.0))
        self.model_classes = tuple(ckpt["classes"])
        try:
            model = _net.build(ckpt["arch"], **ckpt["arch_kwargs"])
            model.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in ckpt["state_dict"].items()})
        except Exception as exc:
            raise SegmenterError(
                self.name, "loading weights", f"{str(path)!r} does not fit the network ({type(exc).__name__}: {exc})"
            ) from None
        if model.in_channels != len(inputs) or model.n_classes != len(self.model_classes):
            raise SegmenterError(self.name, "loading weights", f"{str(path)!r}: inputs/classes do not match the network's")
        # channels-last: oneDNN's convolutions run about 1.7x faster on a (1, 6, 120, 160) input
        # in that layout than in torch's default one on one CPU thread (the same logits to 1e-4
        # of their scale: test_learned.py)
        self._model = _net.fuse_bn(model).eval().to(memory_format=torch.channels_last)
        size = p.size if p.size is not None else ckpt.get("size")
        self.size = (int(size[0]), int(size[1])) if size is not None else None
        self.classes = SEMANTIC_CLASSES
        lut = np.zeros(len(self.model_classes), dtype=np.uint8)
        for i, c in enumerate(self.model_classes):
            lut[i] = SEMANTIC_CLASSES.index(c) if c in SEMANTIC_CLASSES else 0
        self._lut = lut

    def logits(self, frame: RGBDFrame):
        """(1, n_classes, H, W) float32 torch logits over ``model_classes``."""
        torch = self._torch
        import torch.nn.functional as F

        h, w = check_frame(self.name, frame)
        if frame.depth is not None and np.shape(frame.depth) != (h, w):
            raise SegmenterError(self.name, "segment", f"depth shape {np.shape(frame.depth)} differs from the image {(h, w)}")
        x = torch.from_numpy(input_planes(frame, self.inputs, self.size, self._depth_scale))[None]
        x = x.contiguous(memory_format=torch.channels_last)
        with torch.inference_mode():
            out = self._model(x)
            if out.shape[-2:] != (h, w):
                out = F.interpolate(out, size=(h, w), mode="bilinear", align_corners=False)
        return out

    def segment(self, frame: RGBDFrame) -> Segmentation:
        logits = self.logits(frame)[0]
        labels = self._lut[first_argmax(logits.numpy())]
        p = self.params
        sure = None
        if p.min_confidence > 0:
            sure = self._torch.softmax(logits, 0).amax(0).numpy() >= p.min_confidence
        if p.boundary_px > 0:
            size = 2 * p.boundary_px + 1
            inside = (ndimage.maximum_filter(labels, size=size, mode="nearest") == labels) & (
                ndimage.minimum_filter(labels, size=size, mode="nearest") == labels)
            sure = inside if sure is None else sure & inside
        return Segmentation(labels=labels, classes=self.classes, sure=sure)
