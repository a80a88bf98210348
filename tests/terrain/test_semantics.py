"""Semantic fusion: a constant-variance Kalman on class fractions; 'known' needs >= 2 agreeing frames."""

import numpy as np
import pytest

from terraprobe.terrain import (
    SEMANTIC_KNOWN_VARIANCE,
    SEMANTIC_MEASUREMENT_VARIANCE,
    GridGeometry,
    TerrainMapper,
    class_fractions,
    semantic_known,
)
from terraprobe.terrain.semantics import fuse_semantics
from terraprobe.types import Segmentation


def test_class_fractions_by_hand():
    # cell 0: labels 1, 1, 0, 2 -> plants 2/4, water 1/4 ; cell 1: none ; cell 2: one water point
    cell = np.array([0, 0, 0, 0, 2])
    labels = np.array([1, 1, 0, 2, 2])
    count = np.bincount(cell, minlength=3)
    f = class_fractions(cell, labels, count, [1, 2])
    np.testing.assert_allclose(f[1], [0.5, np.nan, 0.0])
    np.testing.assert_allclose(f[2], [0.25, np.nan, 1.0])


def test_constants_need_two_observations():
    r, thr = SEMANTIC_MEASUREMENT_VARIANCE, SEMANTIC_KNOWN_VARIANCE
    assert r / 2 <= thr < r  # after 1 frame var = r (not known), after 2 frames r / 2 (known)


def test_single_false_positive_does_not_flip():
    p = np.full(2, np.nan, np.float32)
    v = np.full(2, np.nan, np.float32)
    # cell 0 fresh; cell 1 seen twice as "no plants" first: p = 0, var = 0.1 / 2 = 0.05
    for _ in range(2):
        fuse_semantics(p[1:], v[1:], np.array([0.0], np.float32))
    fuse_semantics(p, v, np.array([1.0, 1.0], np.float32))  # one false positive on both
    # cell 0: p = 1 but var = 0.1 > 0.06 ; cell 1: p = (0.1 * 0 + 0.05 * 1) / 0.15 = 1/3 < 0.5
    np.testing.assert_allclose(p, [1.0, 1 / 3], rtol=1e-6)
    np.testing.assert_allclose(v, [0.1, 0.1 * 0.05 / 0.15], rtol=1e-6)
    assert not semantic_known(p, v).any()


def test_agreeing_frames_flip():
    p = np.full(1, np.nan, np.float32)
    v = np.full(1, np.nan, np.float32)
    fuse_semantics(p, v, np.array([0.9], np.float32))
    fuse_semantics(p, v, np.array([0.7], np.float32))
    # mean of two equal-variance measurements = 0.8, var = 0.05 <= 0.06
    assert p[0] == pytest.approx(0.8) and v[0] == pytest.approx(0.05)
    assert semantic_known(p, v).all()
    # after a long run of "not plants" (variance at its floor 0.01), three plant frames bring it back:
    # p: 0 -> 0.0909 -> 0.174 -> 0.248 ... (gain 0.01 / 0.11 each); eventually known again
    for _ in range(30):
        fuse_semantics(p, v, np.array([0.0], np.float32))
    assert v[0] == pytest.approx(0.01) and not semantic_known(p, v).any()
    for _ in range(12):
        fuse_semantics(p, v, np.array([1.0], np.float32))
    assert semantic_known(p, v).all()


def test_mapper_one_false_positive_frame_then_agreeing_frames(helpers):
    geo = GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05)
    mapper = TerrainMapper(geo)
    labels = np.ones((60, 80), np.uint8)  # every pixel "plants"
    frame, seg = helpers.down_frame(labels=labels)
    mapper.integrate(frame, seg)
    assert np.nanmax(mapper.map["semantic/plants"]) == pytest.approx(1.0)
    assert mapper.regions.ids() == []  # one frame: not known yet
    t = mapper.map["traversability"]
    assert np.nanmin(t) > 0.99  # still geometry (flat ground)
    mapper.integrate(frame, seg)
    assert mapper.regions.ids() == [1] and mapper.regions.info(1).cls == "plants"
    seen = np.isfinite(mapper.map["slope"])
    np.testing.assert_allclose(t[mapper.map["region"] > 0], 0.8)  # plants score
    assert (mapper.map["region"] > 0).sum() == mapper.observed.sum() >= seen.sum()


def test_the_maps_take_a_questionable_class_only_from_sure_pixels(helpers):
    """``Segmentation.sure``: every pixel says plants, but the segmenter stands behind only the
    image's left half (map +y, image right being map -y): after two frames the cells under the
    sure half are a plants region; those under the unsure half read plants 0 (class 0)."""
    geo = GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05)
    mapper = TerrainMapper(geo)
    frame, _ = helpers.down_frame()
    labels = np.ones((60, 80), np.uint8)
    sure = np.zeros((60, 80), bool)
    sure[:, :40] = True
    seg = Segmentation(labels, sure=sure)
    for _ in range(2):
        mapper.integrate(frame, seg)
    xs, ys = geo.cell_centres()
    p = mapper.map["semantic/plants"]
    seen = mapper.observed
    left, right = seen & (ys > 0.1), seen & (ys < -0.1)  # clear of the seam at y = 0
    assert left.any() and right.any()
    np.testing.assert_allclose(p[left], 1.0)
    np.testing.assert_allclose(p[right], 0.0)
    assert (mapper.map["region"][left] > 0).all() and not (mapper.map["region"][right] > 0).any()
