"""Rendering through the pybullet rig (skips while the rig has no render_view)."""

import numpy as np
import pytest

from terraprobe.plugins.segmenters import training as st

pytestmark = pytest.mark.skipif(not st.rig_available(), reason="the rig has no render_view yet")


@pytest.mark.sim
def test_render_dataset_gives_labelled_frames():
    images, depths, labels = st.render_dataset(2, seed=5, views_per_scene=2)
    assert images.shape[0] == 2 and images.dtype == np.uint8 and images.shape[-1] == 3
    assert depths.shape == labels.shape == images.shape[:3]
    assert labels.max() < 3


@pytest.mark.sim
def test_oracle_is_perfect_on_rendered_frames():
    from terraprobe.plugins.segmenters import OracleSegmenter

    frames = st.render_frames(2, seed=6, views_per_scene=2)
    assert st.evaluate(OracleSegmenter(), frames)["none"] == 1.0
