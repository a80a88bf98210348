import numpy as np
import pytest

from terraprobe.errors import PluginError
from terraprobe.plugins.segmenters import OracleSegmenter, SegmenterError
from terraprobe.types import SEMANTIC_CLASSES, RGBDFrame

from .conftest import down_looking_frame


def test_returns_truth_exactly():
    rng = np.random.default_rng(0)
    truth = rng.integers(0, 3, size=(24, 32)).astype(np.uint8)
    frame = down_looking_frame(np.zeros((24, 32, 3), np.uint8), truth)
    seg = OracleSegmenter(OracleSegmenter.Params(), None).segment(frame)
    assert seg.classes == SEMANTIC_CLASSES
    assert seg.labels.dtype == np.uint8
    np.testing.assert_array_equal(seg.labels, truth)
    assert seg.labels is not frame.truth  # a copy: the caller may modify it


def test_remaps_other_class_orders_by_name():
    truth = np.array([[0, 1, 2, 3]], np.uint8)
    base = down_looking_frame(np.zeros((1, 4, 3), np.uint8), truth)
    frame = RGBDFrame(rgb=base.rgb, depth=base.depth, intrinsics=base.intrinsics, camera_pose=base.camera_pose,
                      stamp=0.0, truth=truth, classes=("water", "none", "rock", "plants"))
    seg = OracleSegmenter().segment(frame)
    np.testing.assert_array_equal(seg.labels, [[2, 0, 0, 1]])


def test_errors_clearly_without_truth():
    frame = down_looking_frame(np.zeros((8, 8, 3), np.uint8), None)
    with pytest.raises(SegmenterError, match="oracle.*no ground truth") as info:
        OracleSegmenter().segment(frame)
    assert isinstance(info.value, PluginError) and info.value.plugin == "oracle"
