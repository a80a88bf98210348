"""ROS 2 message layouts (grid_map, OccupancyGrid, images), the tf buffer and the replay
sensor on a bag, against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rosbags")

from terraprobe.ros import messages as m  # noqa: E402
from terraprobe.ros.tf import TfBuffer  # noqa: E402
from terraprobe.terrain.grid import GridGeometry, GridMap  # noqa: E402
from terraprobe.types import CameraIntrinsics, RGBDFrame  # noqa: E402


def _grid() -> GridMap:
    grid = GridMap(GridGeometry((-1.0, 2.0), 0.5, (3, 2)))
    i, j = np.meshgrid(np.arange(3), np.arange(2), indexing="ij")
    grid["elevation"] = (10 * i + j).astype(np.float32)
    grid["traversability"] = np.array([[1.0, np.nan], [0.3, 0.75], [0.1, 1.0]], dtype=np.float32)
    return grid


def test_grid_map_uses_grid_maps_storage_order():
    msg = m.grid_map(1.5, _grid(), ["elevation"])
    assert msg.header.frame_id == "map" and msg.header.stamp.sec == 1 and msg.header.stamp.nanosec == 500_000_000
    assert (msg.info.length_x, msg.info.length_y, msg.info.resolution) == (1.5, 1.0, 0.5)
    assert (msg.info.pose.position.x, msg.info.pose.position.y) == (-0.25, 2.5)  # the map's centre
    dims = msg.data[0].layout.dim
    assert [(d.label, d.size) for d in dims] == [("column_index", 2), ("row_index", 3)]
    # grid_map index (0, 0) is the cell at the largest x and y; matrices are column-major:
    # column c (j = 1 - c) holds rows r (i = 2 - r): 21, 11, 1 then 20, 10, 0
    assert msg.data[0].data.tolist() == [21, 11, 1, 20, 10, 0]


def test_grid_map_round_trips_through_cdr():
    grid = _grid()
    store = m.typestore()
    raw = store.serialize_cdr(m.grid_map(0.0, grid), "grid_map_msgs/msg/GridMap")
    back = m.grid_from_message(store.deserialize_cdr(raw, "grid_map_msgs/msg/GridMap"))
    assert back.geometry == grid.geometry
    for name in grid.layers:
        np.testing.assert_array_equal(back[name], grid[name])


def test_occupancy_grid_is_row_major_along_y():
    msg = m.occupancy_grid(0.0, _grid(), 0.2)
    assert (msg.info.width, msg.info.height) == (3, 2)
    assert (msg.info.origin.position.x, msg.info.origin.position.y) == (-1.0, 2.0)
    # data[j * width + i]: j = 0 row: T = 1, 0.3, 0.1 -> 0, 70, 100; j = 1 row: NaN, 0.75, 1
    assert msg.data.tolist() == [0, 70, 100, -1, 25, 0]


def test_images_and_camera_info():
    depth = np.array([[0.0, 1.5], [7.0, 0.1]], dtype=np.float32)  # 0 and out of [0.2, 6] m: no return
    rgb = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    intr = CameraIntrinsics(fx=100.0, fy=101.0, cx=0.5, cy=0.6, width=2, height=2)
    frame = RGBDFrame(rgb=rgb, depth=depth, intrinsics=intr, camera_pose=np.eye(4), stamp=2.25)
    d = m.depth_image(frame)
    assert d.encoding == "32FC1" and d.step == 8
    back = m.image_array(d)
    assert np.isnan(back[0, 0]) and back[0, 1] == 1.5 and np.isnan(back[1, 0]) and np.isnan(back[1, 1])
    c = m.rgb_image(frame)
    assert c.encoding == "rgb8" and c.step == 6
    np.testing.assert_array_equal(m.image_array(c), rgb)
    info = m.camera_info(frame)
    assert info.k.tolist() == [100.0, 0, 0.5, 0, 101.0, 0.6, 0, 0, 1]
    assert info.p.tolist() == [100.0, 0, 0.5, 0, 0, 101.0, 0.6, 0, 0, 0, 1, 0]
    again = m.frame_from_messages(c, d, info, np.eye(4))
    assert again.stamp == 2.25 and again.depth[0, 0] == 0.0 and again.intrinsics.fy == 101.0


def test_tf_buffer_composes_the_chain_at_a_stamp():
    tf = TfBuffer()
    tf.add("map", "odom", 0.0, np.eye(4))
    tf.add("odom", "base_link", 0.0, m.pose_matrix(1.0, 0.0, 0.0, math.pi / 2))
    tf.add("odom", "base_link", 1.0, m.pose_matrix(2.0, 0.0, 0.0, 0.0))
    cam = np.eye(4)
    cam[:3, 3] = (0.3, 0.0, 0.5)
    tf.add("base_link", "camera", 0.0, cam, static=True)
    # at t = 0.5 the base is the t = 0 one: at (1, 0) facing +y, so the camera 0.3 m ahead is at (1, 0.3)
    np.testing.assert_allclose(tf.lookup("map", "camera", 0.5)[:3, 3], [1.0, 0.3, 0.5], atol=1e-12)
    np.testing.assert_allclose(tf.lookup("map", "camera", 1.0)[:3, 3], [2.3, 0.0, 0.5], atol=1e-12)
    # the inverse direction, and a transform message round trip
    np.testing.assert_allclose(tf.lookup("camera", "map", 1.0)[:3, 3], [-2.3, 0.0, -0.5], atol=1e-12)
    msg = m.tf_message([m.transform(3.0, "odom", "base_link", m.pose_matrix(5.0, 1.0, 0.4, 0.3))])
    tf.add_message(msg)
    np.testing.assert_allclose(tf.lookup("odom", "base_link", 3.0), m.pose_matrix(5.0, 1.0, 0.4, 0.3), atol=1e-12)


def _write_wrench_bag(path, stamps, forces, *, sign=1.0):
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = m.typestore()
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/probe/wrench", "geometry_msgs/msg/WrenchStamped", typestore=store)
        for t, f in zip(stamps, forces):
            writer.write(conn, m.stamp_ns(t), store.serialize_cdr(m.wrench(t, sign * f), "geometry_msgs/msg/WrenchStamped"))
    return next(path.glob("*.mcap"))


def test_replay_gives_the_same_collapsibility_from_a_bag_as_from_csv(tmp_path):
    from terraprobe.forces import sliding_window_mean
    from terraprobe.plugins.sensors.replay import ReplayForceSensor, save_force_log

    # a press: 0.5 s rising to 40 N, then a 1 s hold at 40 N (+-1 N ripple), sampled at 100 Hz
    stamps = np.round(np.arange(0, 1.5, 0.01), 6)
    forces = np.where(stamps < 0.5, 80.0 * stamps, 40.0 + np.sin(stamps * 40.0))
    csv = save_force_log(tmp_path / "press.csv", stamps, forces)
    bag = _write_wrench_bag(tmp_path / "press", stamps, forces)
    flipped = _write_wrench_bag(tmp_path / "flipped", stamps, forces, sign=-1.0)

    def collapsibility(params):
        sensor = ReplayForceSensor(params)
        sensor.start(10.0)
        samples = sensor.poll(11.5)
        f, n = sliding_window_mean(samples, 0.5)
        assert n == 50  # 0.5 s at 100 Hz
        return samples, max(100.0 - f, 0.0) / 100.0  # paper Eq. 5, F_hard 100 N

    s_csv, c_csv = collapsibility({"path": str(csv)})
    s_bag, c_bag = collapsibility({"path": str(bag)})
    s_neg, c_neg = collapsibility({"path": str(flipped), "scale": -1.0})
    assert len(s_csv) == len(s_bag) == 150
    np.testing.assert_allclose([(s.stamp, s.force_n) for s in s_bag], [(s.stamp, s.force_n) for s in s_csv], atol=1e-9)
    assert [s.valid for s in s_bag] == [s.valid for s in s_csv]
    assert c_bag == pytest.approx(c_csv, abs=1e-12) and c_neg == pytest.approx(c_csv, abs=1e-12)
    assert c_csv == pytest.approx(0.6, abs=0.01)  # (100 - 40) / 100


def test_replay_names_a_missing_topic(tmp_path):
    from pydantic import ValidationError

    from terraprobe.plugins.sensors.replay import ReplayParams

    bag = _write_wrench_bag(tmp_path / "press", [0.0, 0.01], [1.0, 2.0])
    with pytest.raises(ValidationError, match="no topic '/force'"):
        ReplayParams.model_validate({"path": str(bag), "topic": "/force"})
