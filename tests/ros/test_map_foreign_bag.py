"""``terraprobe map`` on a bag that terraprobe did not write: another robot's topic names, the
camera mount on /tf_static, 16UC1 millimetre depth, no mission. The scene is drawn by hand: a
flat grey floor with a blue puddle at x in [3, 4] m, |y| < 0.5 m, seen by a camera 0.6 m up,
pitched 30 degrees down, riding a base that walks 0.3 m per frame along +x."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("rosbags")

from terraprobe.ros import messages as m  # noqa: E402
from terraprobe.types import CameraIntrinsics, RGBDFrame  # noqa: E402

W, H = 160, 120
INTR = CameraIntrinsics(fx=120.0, fy=120.0, cx=79.5, cy=59.5, width=W, height=H)
PITCH = math.radians(30.0)
MOUNT = np.eye(4)  # base_link <- optical: x right (-y base), y down, z forward pitched down
MOUNT[:3, 2] = (math.cos(PITCH), 0.0, -math.sin(PITCH))
MOUNT[:3, 0] = (0.0, -1.0, 0.0)
MOUNT[:3, 1] = np.cross(MOUNT[:3, 2], MOUNT[:3, 0])
MOUNT[:3, 3] = (0.3, 0.0, 0.6)
PUDDLE = (3.0, 4.0, -0.5, 0.5)  # x0, x1, y0, y1 (m)
N_FRAMES = 10


def _render(base: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Depth (m, 0 = no return) and colour of the floor z = 0 seen from ``base``."""
    cam = base @ MOUNT
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    rays = np.stack([(u - INTR.cx) / INTR.fx, (v - INTR.cy) / INTR.fy, np.ones_like(u, dtype=float)], axis=-1)
    world = rays @ cam[:3, :3].T  # direction in the map frame per unit optical depth
    s = np.where(world[..., 2] < -1e-6, -cam[2, 3] / np.minimum(world[..., 2], -1e-6), np.inf)
    depth = np.where((s >= INTR.min_range) & (s <= INTR.max_range), s, 0.0)
    hit = cam[:3, 3] + world * np.where(np.isfinite(s), s, 0.0)[..., None]
    rgb = np.clip(rng.normal(128, 6, (H, W, 3)), 0, 255).astype(np.uint8)  # textured grey floor
    x0, x1, y0, y1 = PUDDLE
    wet = (depth > 0) & (hit[..., 0] >= x0) & (hit[..., 0] <= x1) & (hit[..., 1] >= y0) & (hit[..., 1] <= y1)
    rgb[wet] = (30, 80, 200)  # flat, saturated blue: water to the hsv segmenter
    return depth.astype(np.float32), rgb


@pytest.fixture(scope="module")
def foreign_bag(tmp_path_factory):
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = m.typestore()
    out = tmp_path_factory.mktemp("foreign") / "walk"
    rng = np.random.default_rng(0)
    types = {"/tf": "tf2_msgs/msg/TFMessage", "/tf_static": "tf2_msgs/msg/TFMessage",
             "/d435/color/image_raw": "sensor_msgs/msg/Image",
             "/d435/aligned_depth_to_color/image_raw": "sensor_msgs/msg/Image",
             "/d435/color/camera_info": "sensor_msgs/msg/CameraInfo"}
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {t: writer.add_connection(t, ty, typestore=store) for t, ty in types.items()}

        def put(topic, t, msg):
            writer.write(conns[topic], m.stamp_ns(t), store.serialize_cdr(msg, types[topic]))

        put("/tf_static", 0.0, m.tf_message([m.transform(0.0, "map", "odom", np.eye(4)),
                                            m.transform(0.0, "base_link", "d435_color_optical", MOUNT)]))
        for k in range(N_FRAMES):
            t = 0.5 * k
            base = m.pose_matrix(0.3 * k, 0.0, 0.0, 0.0)
            put("/tf", t, m.tf_message([m.transform(t, "odom", "base_link", base)]))
            depth, rgb = _render(base, rng)
            frame = RGBDFrame(rgb=rgb, depth=depth, intrinsics=INTR, camera_pose=base @ MOUNT, stamp=t)
            colour = m.rgb_image(frame)
            colour.header.frame_id = "d435_color_optical"
            mm = np.round(depth * 1000.0).astype("<u2")  # 16UC1 millimetres, 0 = no return
            d = store.types["sensor_msgs/msg/Image"](
                header=m.header(t, "d435_color_optical"), height=H, width=W, encoding="16UC1", is_bigendian=0,
                step=W * 2, data=np.frombuffer(mm.tobytes(), dtype=np.uint8))
            info = m.camera_info(frame)
            info.header.frame_id = "d435_color_optical"
            put("/d435/color/image_raw", t, colour)
            put("/d435/aligned_depth_to_color/image_raw", t, d)
            put("/d435/color/camera_info", t, info)
    return next(out.glob("*.mcap"))


def _map(bag, out, *extra):
    cmd = [sys.executable, "-m", "terraprobe.cli", "map", str(bag), "--out", str(out),
           "--rgb-topic", "/d435/color/image_raw", "--depth-topic", "/d435/aligned_depth_to_color/image_raw",
           "--camera-info-topic", "/d435/color/camera_info", *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_maps_another_robots_bag(foreign_bag, tmp_path):
    result = _map(foreign_bag, tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["frames"] == N_FRAMES and report["frames_without_pose"] == 0 and report["frames_left_out"] == 0
    assert report["segmenter"] == "hsv"  # the paper's defaults for a bag without a mission
    water = [r for r in report["regions"] if r["class"] == "water"]
    assert len(water) == 1, report["regions"]
    cx, cy = water[0]["centroid"]
    assert abs(cx - 3.5) < 0.15 and abs(cy) < 0.15  # the puddle's centre
    assert 0.6 < water[0]["area_m2"] < 1.1  # 1 m^2, less its unseen or eroded rim
    for name in ("map.png", "map.yaml", "map.pgm", "terrain.mcap"):
        assert (tmp_path / name).is_file(), name

    from rosbags.highlevel import AnyReader

    with AnyReader([tmp_path / "terrain.mcap"], default_typestore=m.typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == "/terrain"]
        (conn, _, raw), = reader.messages(connections=conns)
        grid = m.grid_from_message(reader.deserialize(raw, conn.msgtype))
    # the bounds are the walked positions (x 0 .. 2.7 m) plus the camera's 7 m
    assert grid.geometry.bounds[0] == pytest.approx(-7.0) and grid.geometry.bounds[2] == pytest.approx(9.7, abs=0.05)
    floor = grid.at("elevation", np.array([[2.0, 0.0], [5.0, 1.0]]))
    assert np.all(np.abs(floor) < 0.02)  # flat floor at z = 0
    # flat floor: traversable (mm-quantised depth leaves sub-mm roughness, T just under 1)
    assert grid.at("traversability", np.array([[2.0, 0.0]]))[0] == pytest.approx(1.0, abs=0.01)
    assert np.isnan(grid.at("traversability", np.array([[-3.0, 0.0]]))[0])  # behind the camera: unseen
    assert grid.at("traversability", np.array([[3.5, 0.0]]))[0] == pytest.approx(0.3, abs=0.05)  # water 0.3


def test_a_missing_topic_is_named(foreign_bag, tmp_path):
    result = subprocess.run([sys.executable, "-m", "terraprobe.cli", "map", str(foreign_bag), "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert "no topic /camera/color/image_raw" in result.stderr and "/d435/color/image_raw" in result.stderr


def test_a_segmenter_with_a_rate_maps_the_frames_perceive_would_give_it(foreign_bag, tmp_path):
    # frames every 0.5 s; learned at 1 Hz takes the first of each 1 s slot: 0, 1.0, ..., 4.0 s
    pytest.importorskip("torch")
    result = _map(foreign_bag, tmp_path, "--segmenter", "learned", "--set", "plugins.segmenter.with.rate_hz=1")
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["frames"] == 5 and report["frames_left_out"] == 5 and report["frames_without_pose"] == 0


def test_the_oracle_segmenter_is_refused(foreign_bag, tmp_path):
    result = _map(foreign_bag, tmp_path)
    assert result.returncode == 0
    again = subprocess.run([sys.executable, "-m", "terraprobe.cli", "map", str(foreign_bag), "--out", str(tmp_path),
                            "--segmenter", "oracle", "--rgb-topic", "/d435/color/image_raw",
                            "--depth-topic", "/d435/aligned_depth_to_color/image_raw",
                            "--camera-info-topic", "/d435/color/camera_info"], capture_output=True, text=True, timeout=120)
    assert again.returncode == 2 and "true labels" in again.stderr
