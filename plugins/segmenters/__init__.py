"""Built-in segmenters: ``oracle`` (ground truth), ``hsv`` (OpenCV colour + texture), ``learned``
(a small FCN in torch). See docs/segmenters.md.

Importing this package imports neither torch nor cv2: each segmenter imports what it needs when
it is built, so ``terraprobe plugins`` works on an install without the heavy extras.
"""

from __future__ import annotations

from terraprobe.hookspecs import hookimpl
from terraprobe.plugins.segmenters.common import SegmenterError
from terraprobe.plugins.segmenters.hsv import HsvParams, HsvSegmenter
from terraprobe.plugins.segmenters.learned import LearnedParams, LearnedSegmenter
from terraprobe.plugins.segmenters.oracle import OracleSegmenter

__all__ = [
    "HsvParams", "HsvSegmenter", "LearnedParams", "LearnedSegmenter", "OracleSegmenter", "SegmenterError",
    "terraprobe_segmenters",
]


@hookimpl
def terraprobe_segmenters():
    return {"oracle": OracleSegmenter, "hsv": HsvSegmenter, "learned": LearnedSegmenter}
