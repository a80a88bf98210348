import numpy as np
import pytest

from terraprobe.plugins.segmenters import LearnedSegmenter, SegmenterError
from terraprobe.plugins.segmenters.learned import shipped_weights_path
from terraprobe.plugins.segmenters.weights import save_weights
from terraprobe.types import SEMANTIC_CLASSES

from .conftest import down_looking_frame

torch = pytest.importorskip("torch")


def _frame(h=240, w=320):
    rgb = np.random.default_rng(0).integers(0, 256, size=(h, w, 3)).astype(np.uint8)
    return down_looking_frame(rgb)


def test_shipped_weights_load_and_are_small():
    path = shipped_weights_path()
    assert path.is_file()
    assert path.stat().st_size < 2_000_000
    seg = LearnedSegmenter(LearnedSegmenter.Params(), None)
    assert seg.weights_path == path
    assert seg.meta.get("source") == "rig", "the shipped weights must be trained on rig renders"


@pytest.mark.parametrize("shape", [(240, 320), (120, 160), (97, 131)])
def test_output_shape_dtype_classes(shape):
    out = LearnedSegmenter().segment(_frame(*shape))
    assert out.labels.shape == shape
    assert out.labels.dtype == np.uint8
    assert out.classes == SEMANTIC_CLASSES
    assert out.labels.max() < len(SEMANTIC_CLASSES)


def test_loads_a_user_weights_file(tmp_path):
    from terraprobe.plugins.segmenters._net import TinyFCN

    torch.manual_seed(0)
    model = TinyFCN(in_channels=3, n_classes=3, width=8)
    with torch.no_grad():  # a model that calls everything water: bias the head
        model.head.bias[:] = torch.tensor([-10.0, -10.0, 10.0])
    path = save_weights(tmp_path / "my.pt", model.eval(), inputs=("r", "g", "b"), size=(64, 48), meta={"who": "me"})
    seg = LearnedSegmenter({"weights": str(path)})
    assert seg.meta == {"who": "me"} and seg.size == (64, 48)
    labels = seg.segment(_frame(60, 80)).labels
    assert labels.shape == (60, 80) and (labels == 2).all()


def test_user_model_with_other_class_order_is_remapped(tmp_path):
    from terraprobe.plugins.segmenters._net import TinyFCN

    model = TinyFCN(in_channels=6, n_classes=2, width=8)
    with torch.no_grad():
        model.head.bias[:] = torch.tensor([-10.0, 10.0])
    path = save_weights(tmp_path / "p.pt", model.eval(), classes=("none", "plants"))
    assert (LearnedSegmenter({"weights": str(path)}).segment(_frame(30, 40)).labels == 1).all()


def test_missing_file_names_it(tmp_path):
    missing = tmp_path / "nope.pt"
    with pytest.raises(SegmenterError, match="nope.pt.*does not exist") as info:
        LearnedSegmenter({"weights": str(missing)})
    assert info.value.plugin == "learned"


def test_incompatible_files_error_clearly(tmp_path):
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a torch file")
    with pytest.raises(SegmenterError, match="junk.pt.*not a readable torch"):
        LearnedSegmenter({"weights": str(junk)})
    other = tmp_path / "other.pt"
    torch.save({"conv.weight": torch.zeros(3)}, other)
    with pytest.raises(SegmenterError, match="other.pt.*not a terraprobe segmenter weights file"):
        LearnedSegmenter({"weights": str(other)})
    ckpt = torch.load(shipped_weights_path(), weights_only=True)
    ckpt["state_dict"] = {k: v for k, v in ckpt["state_dict"].items() if not k.startswith("head")}
    broken = tmp_path / "broken.pt"
    torch.save(ckpt, broken)
    with pytest.raises(SegmenterError, match="broken.pt.*does not fit the network"):
        LearnedSegmenter({"weights": str(broken)})


def test_relative_weights_resolved_against_the_mission_folder(tmp_path):
    from terraprobe.plugins.segmenters._net import TinyFCN
    from terraprobe.plugins_api import PluginContext

    save_weights(tmp_path / "rel.pt", TinyFCN(in_channels=6, width=8).eval())
    ctx = PluginContext(mission=None, base_dir=str(tmp_path))
    assert LearnedSegmenter({"weights": "rel.pt"}, ctx).weights_path == tmp_path / "rel.pt"


def test_threads_param_sets_torch_threads():
    before = torch.get_num_threads()
    try:
        LearnedSegmenter({"threads": 1})
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_unsure_pixels_are_marked_and_labels_stay_the_arg_max():
    frame = _frame()
    plain = LearnedSegmenter({"boundary_px": 0, "min_confidence": 0.0})
    assert plain.segment(frame).sure is None
    seg = LearnedSegmenter({"boundary_px": 1, "min_confidence": 0.95})
    out = seg.segment(frame)
    np.testing.assert_array_equal(out.labels, plain.segment(frame).labels)  # the scored labels
    top = torch.softmax(seg.logits(frame)[0], 0).amax(0).numpy()
    lab = out.labels.astype(int)
    # a pixel beside one of another label (its 3 x 3 square, edges repeated) is unsure
    padded = np.pad(lab, 1, mode="edge")
    same = np.ones(lab.shape, bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            same &= padded[1 + di:1 + di + lab.shape[0], 1 + dj:1 + dj + lab.shape[1]] == lab
    np.testing.assert_array_equal(out.sure, same & (top >= 0.95))


def test_first_argmax_is_the_arg_max_with_the_first_class_on_ties():
    from terraprobe.plugins.segmenters.learned import first_argmax

    rng = np.random.default_rng(3)
    scores = rng.normal(size=(3, 24, 32)).astype(np.float32)
    scores[:, :4] = np.round(scores[:, :4])  # whole numbers: many ties
    scores[1, 0, 0] = scores[2, 0, 0] = scores[0, 0, 0] + 1.0  # classes 1 and 2 tie: 1 wins
    got = first_argmax(scores)
    assert got.dtype == np.uint8 and got[0, 0] == 1
    np.testing.assert_array_equal(got, scores.argmax(0))
    np.testing.assert_array_equal(first_argmax(scores[:1]), np.zeros((24, 32), np.uint8))


def test_labels_are_the_networks_arg_max():
    frame = _frame()
    seg = LearnedSegmenter({"boundary_px": 0, "min_confidence": 0.0})
    idx = seg.logits(frame)[0].argmax(0).numpy()
    np.testing.assert_array_equal(seg.segment(frame).labels, seg._lut[idx])


def test_the_fused_channels_last_network_gives_the_trained_networks_logits():
    """The segmenter runs the network with its batch norms folded into the convolutions and in
    the channels-last layout; both are speed-ups only: the logits are the trained network's, as
    built from the weights file and run in torch's default layout."""
    from terraprobe.plugins.segmenters import _net
    from terraprobe.plugins.segmenters.features import input_planes
    from terraprobe.plugins.segmenters.weights import load_weights

    seg = LearnedSegmenter({"boundary_px": 0, "min_confidence": 0.0})
    ckpt = load_weights(seg.weights_path, "learned")
    trained = _net.build(ckpt["arch"], **ckpt["arch_kwargs"])
    trained.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in ckpt["state_dict"].items()})
    trained.eval()
    frame = _frame()
    x = torch.from_numpy(input_planes(frame, seg.inputs, seg.size, seg._depth_scale))[None]
    assert x.is_contiguous()
    with torch.inference_mode():
        want = torch.nn.functional.interpolate(trained(x), size=(240, 320), mode="bilinear", align_corners=False)
    got = seg.logits(frame)
    assert got.shape == want.shape == (1, 3, 240, 320)
    scale = float(want.abs().max())
    assert scale > 1.0  # real logits, not zeros
    np.testing.assert_allclose(got.numpy(), want.numpy(), atol=1e-4 * scale, rtol=0)
    # the labels agree wherever the top two logits are not within that tolerance of a tie
    top2 = np.sort(want[0].numpy(), axis=0)[-2:]
    clear = (top2[1] - top2[0]) > 1e-3 * scale
    assert clear.mean() > 0.99
    np.testing.assert_array_equal(seg.segment(frame).labels[clear], seg._lut[want[0].argmax(0).numpy()][clear])
