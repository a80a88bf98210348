"""``oracle``: the rig's ground-truth labels, for evaluation and for isolating planner behaviour."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict

from terraprobe.plugins.segmenters.common import SegmenterError, check_frame, remap_classes
from terraprobe.plugins_api import Segmenter, as_params
from terraprobe.types import SEMANTIC_CLASSES, RGBDFrame, Segmentation


class OracleSegmenter(Segmenter):
    """Returns ``frame.truth`` (re-indexed onto :data:`SEMANTIC_CLASSES` by class name).

    Only a simulated rig provides ``truth``; on a real camera this segmenter raises
    :class:`SegmenterError` naming itself.
    """

    name = "oracle"
    #: The classes it labels (what a mission's semantic class names are checked against).
    classes = SEMANTIC_CLASSES

    class Params(BaseModel):
        """The oracle takes no parameters."""

        model_config = ConfigDict(extra="forbid", strict=True)

    def __init__(self, params: "OracleSegmenter.Params | dict | None" = None, context: Any = None):
        self.params = as_params(self.Params, params)
        self.classes = SEMANTIC_CLASSES

    def segment(self, frame: RGBDFrame) -> Segmentation:
        h, w = check_frame(self.name, frame)
        if frame.truth is None:
            raise SegmenterError(
                self.name,
                "segment",
                "the rig gives no ground truth (frame.truth is None); the oracle segmenter works only "
                "on a simulated rig. Use 'hsv' or 'learned' on a real camera.",
            )
        truth = np.asarray(frame.truth)
        if truth.shape != (h, w):
            raise SegmenterError(self.name, "segment", f"truth has shape {truth.shape}, the image {(h, w)}")
        labels = remap_classes(truth, tuple(frame.classes), self.classes)
        return Segmentation(labels=np.array(labels, dtype=np.uint8, copy=True), classes=self.classes)
