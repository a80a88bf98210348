import numpy as np

from terraprobe.plugins.segmenters import HsvSegmenter
from terraprobe.plugins.segmenters.training import evaluate
from terraprobe.types import SEMANTIC_CLASSES

from .conftest import down_looking_frame


def test_labels_known_regions(known_scene):
    seg = HsvSegmenter().segment(known_scene)
    assert seg.labels.shape == known_scene.truth.shape and seg.labels.dtype == np.uint8
    assert seg.classes == SEMANTIC_CLASSES
    scores = evaluate(HsvSegmenter(), [known_scene])
    assert scores["plants"] > 0.9
    assert scores["water"] > 0.9


def test_flat_green_block_is_not_plants(known_scene):
    labels = HsvSegmenter().segment(known_scene).labels
    block = labels[30:130, 190:290]
    assert (block == 1).mean() < 0.02


def test_without_texture_cue_the_block_turns_into_plants(known_scene):
    # the texture threshold is what rejects the block: turning it off must let the block through
    labels = HsvSegmenter({"plants_min_texture": 0.0}).segment(known_scene).labels
    assert (labels[30:130, 190:290] == 1).mean() > 0.9


def test_water_above_max_height_is_rejected(known_scene):
    # the same blue seen 0.5 m above the ground (a blue box top) is not water
    f = known_scene
    raised = down_looking_frame(f.rgb, f.truth, height_m=1.0)
    object.__setattr__(raised, "depth", np.full_like(f.depth, 0.5))
    labels = HsvSegmenter().segment(raised).labels
    assert (labels[140:220, 30:200] == 2).mean() < 0.01
    labels = HsvSegmenter({"water_max_height": None}).segment(raised).labels
    assert (labels[140:220, 30:200] == 2).mean() > 0.9


def test_plain_soil_is_none():
    rng = np.random.default_rng(1)
    soil = np.clip(np.array([125, 100, 75]) * (1 + 0.1 * rng.standard_normal((60, 80, 1))), 0, 255).astype(np.uint8)
    assert HsvSegmenter().segment(down_looking_frame(soil)).labels.max() == 0
