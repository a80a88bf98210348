"""A recorded paper mission as a ROS 2 bag (real pybullet physics): both Python readers open it
with every topic, /map matches the final map's classes, tf reproduces the camera pose, and
``terraprobe map`` over the bag rebuilds the live run's map and regions."""

from __future__ import annotations

import collections

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from terraprobe.loader import load_mission  # noqa: E402
from terraprobe.plugin_manager import load_registry  # noqa: E402
from terraprobe.ros.bag import TOPICS  # noqa: E402
from terraprobe.ros.occupancy import classes_from_occupancy  # noqa: E402
from terraprobe.runner import MissionRunner  # noqa: E402
from terraprobe.viz.colors import classify_traversability  # noqa: E402

pytestmark = [pytest.mark.sim, pytest.mark.slow]

# The paper's mission with a real segmenter (the oracle's labels are not in a bag), 40 s of it:
# long enough to meet the bush, probe it (about 12 s) and walk on.
OVERRIDES = ["plugins.segmenter.use=hsv", "limits.sim_time=40"]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("bag-run")
    registry = load_registry(autoload=False)
    loaded = load_mission("plants-on-soft-soil", OVERRIDES, registry)
    runner = MissionRunner(loaded, registry, out_dir=out, bag=True)
    runner.setup()
    runner.run()
    frame = runner.blackboard["frame"]
    report = runner.finish()
    return runner, report, frame, out


def test_every_topic_decodes_with_both_readers(recorded):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from terraprobe.ros.messages import typestore

    _, report, _, out = recorded
    bag = out / "mission.mcap"
    assert report["probes"], "the run should have probed the bush"
    counts = collections.Counter()
    with Reader(bag) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TOPICS
        standard = get_typestore(Stores.ROS2_HUMBLE)
        for conn, _, raw in reader.messages():
            store = typestore() if conn.msgtype.startswith("grid_map_msgs/") else standard
            store.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] += 1
    assert set(counts) == set(TOPICS), f"topics without messages: {set(TOPICS) - set(counts)}"
    assert counts["/probe/wrench"] >= 20 and counts["/terrain"] >= 2 and counts["/terraprobe/mission"] == 1
    mcap_counts = collections.Counter()
    with open(bag, "rb") as fh:  # the second reader decodes with the schemas the file carries
        for _, channel, _, decoded in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            assert decoded is not None
            mcap_counts[channel.topic] += 1
    assert mcap_counts == counts


def _last(bag, topic):
    from rosbags.highlevel import AnyReader

    from terraprobe.ros.messages import typestore

    with AnyReader([bag], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        *_, (conn, _, raw) = reader.messages(connections=conns)
        return reader.deserialize(raw, conn.msgtype)


def test_final_occupancy_grid_has_the_map_pngs_classes(recorded):
    runner, _, _, out = recorded
    grid = _last(out / "mission.mcap", "/map")
    occ = np.asarray(grid.data).reshape(grid.info.height, grid.info.width).T  # back to [i, j]
    expected = classify_traversability(runner.mapper.map["traversability"], runner.mission.terrain.lethal_below)
    np.testing.assert_array_equal(classes_from_occupancy(occ), expected)
    assert (out / "map.yaml").is_file() and (out / "map.pgm").is_file()


def test_tf_reproduces_the_last_camera_pose(recorded):
    from rosbags.highlevel import AnyReader

    from terraprobe.ros.messages import CAMERA_FRAME, typestore
    from terraprobe.ros.tf import TfBuffer

    _, _, frame, out = recorded
    tf = TfBuffer()
    with AnyReader([out / "mission.mcap"], default_typestore=typestore()) as reader:
        for conn, _, raw in reader.messages(connections=[c for c in reader.connections if c.topic == "/tf"]):
            tf.add_message(reader.deserialize(raw, conn.msgtype))
    np.testing.assert_allclose(tf.lookup("map", CAMERA_FRAME, frame.stamp), frame.camera_pose, atol=1e-6)


def test_offline_map_of_the_bag_reproduces_the_live_map(recorded, tmp_path):
    from terraprobe.ros.offline import map_bag

    runner, report, _, out = recorded
    result = map_bag(out / "mission.mcap", tmp_path, registry=load_registry(autoload=False))
    live, offline = runner.mapper, result.mapper
    lethal = runner.mission.terrain.lethal_below
    a = classify_traversability(live.map["traversability"], lethal)
    b = classify_traversability(offline.map["traversability"], lethal)
    known = (a < 4) & (b < 4)
    assert known.sum() > 10_000
    assert (a[known] == b[known]).mean() >= 0.98
    live_regions = sorted((live.regions.info(r).cls, live.regions.info(r).size) for r in live.regions.ids())
    offline_regions = sorted((offline.regions.info(r).cls, offline.regions.info(r).size) for r in offline.regions.ids())
    assert offline_regions == live_regions
    assert len(result.report["probes"]) == len(report["probes"])
    for name in ("map.png", "map.yaml", "map.pgm", "terrain.mcap", "report.json"):
        assert (tmp_path / name).is_file(), name
