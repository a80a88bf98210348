import math

import numpy as np
import pytest

from terraprobe.plugins.segmenters import training as st
from terraprobe.sim.mission_schema import sim_world
from terraprobe.types import Segmentation

from .conftest import down_looking_frame


class FixedSegmenter:
    def __init__(self, labels):
        self.labels = labels

    def segment(self, frame):
        return Segmentation(labels=self.labels)


def test_evaluate_hand_computed_iou():
    truth = np.array([[0, 1, 1], [2, 2, 0]], np.uint8)
    pred = np.array([[0, 1, 0], [2, 1, 0]], np.uint8)
    frame = down_looking_frame(np.zeros((2, 3, 3), np.uint8), truth)
    out = st.evaluate(FixedSegmenter(pred), [frame])
    # none: TP 2, pred 3, truth 2 -> 2/3; plants: TP 1, union 3 -> 1/3; water: TP 1, union 2 -> 1/2
    assert out["none"] == pytest.approx(2 / 3)
    assert out["plants"] == pytest.approx(1 / 3)
    assert out["water"] == pytest.approx(1 / 2)
    assert out["miou"] == pytest.approx((1 / 3 + 1 / 2) / 2)
    assert out["pixel_accuracy"] == pytest.approx(4 / 6)
    assert out["frames"] == 1


def test_evaluate_accumulates_over_frames():
    # frame 1: plants perfect (4 px); frame 2: plants all missed (4 px) -> IoU 4 / 8
    t1 = np.ones((2, 2), np.uint8)
    f1 = down_looking_frame(np.zeros((2, 2, 3), np.uint8), t1)
    seg = FixedSegmenter(t1)
    a = st.evaluate(seg, [f1])
    assert a["plants"] == 1.0 and math.isnan(a["water"]) and a["miou"] == 1.0
    f2 = down_looking_frame(np.zeros((2, 2, 3), np.uint8), t1)

    class Two:
        calls = 0

        def segment(self, frame):
            Two.calls += 1
            return Segmentation(labels=t1 if Two.calls == 1 else np.zeros_like(t1))

    b = st.evaluate(Two(), [f1, f2])
    assert b["plants"] == pytest.approx(0.5)


def test_evaluate_needs_truth():
    frame = down_looking_frame(np.zeros((2, 2, 3), np.uint8), None)
    with pytest.raises(ValueError, match="truth"):
        st.evaluate(FixedSegmenter(np.zeros((2, 2), np.uint8)), [frame])


def test_random_scene_mission_is_valid_and_varied():
    rng = np.random.default_rng(3)
    missions = [st.random_scene_mission(rng) for _ in range(10)]
    covers = {p.cover for m in missions for p in sim_world(m).patches}
    assert {"plants", "water"} <= covers
    colours = [r.color for m in missions for r in sim_world(m).relief]
    assert colours and all(c is not None for c in colours)
    assert any(c[1] > c[0] and c[1] > c[2] for c in colours)  # a green distractor
    assert any(c[2] > c[0] and c[2] > c[1] for c in colours)  # a blue distractor
    again = st.random_scene_mission(np.random.default_rng(3))
    assert again == missions[0]


def test_synthetic_frames_are_deterministic():
    a, b = st.synthetic_frames(2, 5, 64, 48), st.synthetic_frames(2, 5, 64, 48)
    for fa, fb in zip(a, b):
        np.testing.assert_array_equal(fa.rgb, fb.rgb)
        np.testing.assert_array_equal(fa.truth, fb.truth)


def test_tiny_training_lowers_loss_deterministically(tmp_path):
    pytest.importorskip("torch")
    frames = st.synthetic_frames(8, 11, 64, 48)
    kw = dict(n_frames=8, epochs=5, seed=4, size=(64, 48), batch_size=4, width=8, lr=1e-2, frames=frames)
    m1 = st.train(tmp_path / "a.pt", **kw)
    m2 = st.train(tmp_path / "b.pt", **kw)
    assert m1["steps"] == 10
    assert m1["losses"] == m2["losses"]
    assert m1["losses"][-1] < 0.8 * m1["losses"][0]
    m3 = st.train(tmp_path / "c.pt", **{**kw, "seed": 5})
    assert m3["losses"] != m1["losses"]
    from terraprobe.plugins.segmenters import LearnedSegmenter

    seg = LearnedSegmenter({"weights": str(tmp_path / "a.pt")})
    assert seg.meta["seed"] == 4 and seg.size == (64, 48)
    assert seg.inputs == ("r", "g", "b", "depth", "height", "normal_z")


def test_train_reports_progress(tmp_path):
    pytest.importorskip("torch")
    lines = []
    frames = st.synthetic_frames(4, 1, 32, 24)
    st.train(tmp_path / "p.pt", n_frames=4, epochs=2, seed=0, size=(32, 24), batch_size=4, width=8, frames=frames,
             progress=lines.append)
    assert any(line.startswith("epoch 2/2") for line in lines)


def test_train_with_rgb_only_inputs(tmp_path):
    pytest.importorskip("torch")
    frames = st.synthetic_frames(4, 2, 32, 24)
    st.train(tmp_path / "rgb.pt", epochs=1, seed=0, size=(32, 24), batch_size=4, width=8, frames=frames,
             inputs=("r", "g", "b"))
    from terraprobe.plugins.segmenters import LearnedSegmenter

    seg = LearnedSegmenter({"weights": str(tmp_path / "rgb.pt")})
    assert seg.inputs == ("r", "g", "b")
    assert seg.segment(frames[0]).labels.shape == (24, 32)
