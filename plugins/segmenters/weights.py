"""The ``learned`` segmenter's weights file: a torch checkpoint dict with ``format``
``terraprobe-segmenter``, ``version``, the network's ``arch`` and ``arch_kwargs``, ``classes``, the
input planes (``inputs``), ``depth_scale`` (m), ``size`` (px) and the ``state_dict``. Written by
training, read by the segmenter; neither needs the other to read or write one."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from terraprobe.plugins.segmenters.common import SegmenterError
from terraprobe.types import SEMANTIC_CLASSES

FORMAT = "terraprobe-segmenter"
VERSION = 1


def load_weights(path: str | os.PathLike, name: str = "learned") -> dict:
    """Read and check a weights file; raise :class:`SegmenterError` naming the file otherwise."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise SegmenterError(name, "loading weights", f"weights file {str(path)!r} does not exist")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise SegmenterError(
            name, "loading weights", f"{str(path)!r} is not a readable torch weights file ({type(exc).__name__}: {exc})"
        ) from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        raise SegmenterError(
            name, "loading weights",
            f"{str(path)!r} is not a terraprobe segmenter weights file (expected format {FORMAT!r}; "
            "write one with terraprobe.plugins.segmenters.training.train or save_weights)",
        )
    if ckpt.get("version") != VERSION:
        raise SegmenterError(name, "loading weights", f"{str(path)!r} has format version {ckpt.get('version')!r}, expected {VERSION}")
    for key in ("arch", "arch_kwargs", "classes", "inputs", "state_dict"):
        if key not in ckpt:
            raise SegmenterError(name, "loading weights", f"{str(path)!r} lacks the key {key!r}")
    return ckpt


#: Input planes of the shipped model (see :mod:`terraprobe.plugins.segmenters.features`).
DEFAULT_INPUTS: tuple[str, ...] = ("r", "g", "b", "depth", "height", "normal_z")


def save_weights(path: str | os.PathLike, model: Any, *, classes=SEMANTIC_CLASSES, inputs=DEFAULT_INPUTS,
                 depth_scale: float = 6.0, size: tuple[int, int] = (160, 120), meta: dict | None = None,
                 half: bool = True) -> Path:
    """Write ``model`` (a :class:`TinyFCN`) in the format :class:`LearnedSegmenter` loads.

    ``half`` stores float tensors as float16 (half the file size; loaded back as float32).
    """
    import torch

    from terraprobe.plugins.segmenters._net import ARCH

    state = {}
    for k, v in model.state_dict().items():
        v = v.detach().cpu()
        state[k] = v.half() if (half and v.is_floating_point()) else v
    ckpt = {
        "format": FORMAT, "version": VERSION, "arch": ARCH,
        "arch_kwargs": {"in_channels": model.in_channels, "n_classes": model.n_classes, "width": model.width},
        "classes": list(classes), "inputs": list(inputs), "depth_scale": float(depth_scale),
        "size": [int(size[0]), int(size[1])], "state_dict": state, "meta": dict(meta or {}),
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(ckpt, path)
    return path
