"""A mission as a ROS 2 bag: :class:`BagRecorder` writes ``mission.mcap`` (``run --bag``).

A :class:`~terraprobe.viz.recorder.Recorder` like the rerun one, so the runner and behaviours log
once and every recorder hears it. Topics (DESIGN section 9; docs/ros.md):

==============================  ==================================  ===========================
topic                           type                                when
==============================  ==================================  ===========================
``/tf``                         tf2_msgs/TFMessage                  every tick (map -> odom ->
                                                                    base_link -> probe_tip) and
                                                                    every frame (-> camera)
``/odom``                       nav_msgs/Odometry                   every tick
``/camera/color/image_raw``     sensor_msgs/Image (rgb8)            every frame integrated
``/camera/color/camera_info``   sensor_msgs/CameraInfo              with each colour image
``/camera/depth/image_rect_raw``  sensor_msgs/Image (32FC1, m)      with each colour image
``/camera/depth/camera_info``   sensor_msgs/CameraInfo              with each depth image
``/probe/wrench``               geometry_msgs/WrenchStamped         every force sample
``/plan``                       nav_msgs/Path                       every new plan
``/map``                        nav_msgs/OccupancyGrid              ``map_period_s`` and at the end
``/terrain``                    grid_map_msgs/GridMap               ``terrain_period_s`` and at the end
``/terraprobe/events``          std_msgs/String (JSON)              every event and probe
``/terraprobe/mission``         std_msgs/String (YAML)              once, first
==============================  ==================================  ===========================

An event is ``{"t": s, "type": "event", "text": ...}``; a probe is ``{"t": s, "type": "probe",
"at": [x, y], "force_n": N, "collapsibility": C}``. Messages are logged at the mission time the
mission used them; header stamps give when they were measured (a camera frame's capture time,
which the base_link -> camera transform shares). The odometry is the simulator's, exact, so
``map -> odom`` is the identity. The depth image is registered to the colour camera (one optical
frame). Chunks are zstd-compressed. rosbags writes a rosbag2 directory; its single MCAP file is
moved to ``mission.mcap`` (``ros2 bag info``, Foxglove and both Python readers open the file).
"""

from __future__ import annotations

import json
import math
import shutil
from collections import deque
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from terraprobe.ros import messages as m
from terraprobe.terrain.grid import GridMap
from terraprobe.viz.recorder import Every

__all__ = ["BagRecorder", "TOPICS"]

BASE_HISTORY = 64  # base poses kept to place a camera frame captured up to this many ticks ago

#: Topic -> message type, in the order the connections are added.
TOPICS: dict[str, str] = {
    "/terraprobe/mission": "std_msgs/msg/String",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/odom": "nav_msgs/msg/Odometry",
    "/camera/color/image_raw": "sensor_msgs/msg/Image",
    "/camera/color/camera_info": "sensor_msgs/msg/CameraInfo",
    "/camera/depth/image_rect_raw": "sensor_msgs/msg/Image",
    "/camera/depth/camera_info": "sensor_msgs/msg/CameraInfo",
    "/probe/wrench": "geometry_msgs/msg/WrenchStamped",
    "/plan": "nav_msgs/msg/Path",
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/terrain": "grid_map_msgs/msg/GridMap",
    "/terraprobe/events": "std_msgs/msg/String",
}


class BagRecorder:
    """Writes a mission's topics to ``path`` (an ``.mcap`` file, created; never overwritten).

    ``mission_yaml`` is published once on ``/terraprobe/mission`` so ``terraprobe map`` can take
    the run's terrain settings from the bag. ``map_period_s`` and ``terrain_period_s`` throttle the
    live maps on the mission clock (s); the last maps are always written (``force=True``)."""

    enabled = True

    def __init__(self, path: str | Path, *, mission_yaml: str = "", map_period_s: float = 1.0,
                 terrain_period_s: float = 5.0) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"{self.path} exists already, not overwriting")
        self._dir = self.path.with_name(f".{self.path.stem}.rosbag2")
        if self._dir.exists():
            shutil.rmtree(self._dir)
        self._store = m.typestore()
        self._writer = Writer(self._dir, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._conns = {topic: self._writer.add_connection(topic, msgtype, typestore=self._store)
                       for topic, msgtype in TOPICS.items()}
        self._t = 0.0
        self._base: np.ndarray | None = None  # map <- base_link at self._base_t
        self._base_t: float | None = None
        self._yaw: float | None = None
        self._history: deque[tuple[float, np.ndarray]] = deque(maxlen=BASE_HISTORY)
        self._map_every = Every(map_period_s)
        self._terrain_every = Every(terrain_period_s)
        self._closed = False
        if mission_yaml:
            self._write("/terraprobe/mission", 0.0, m.string(mission_yaml))

    # --- Recorder protocol ---------------------------------------------------------------
    def set_time(self, sim_time_s: float, tick: int) -> None:
        self._t = float(sim_time_s)

    def log_frame(self, frame: Any, segmentation: Any = None, *, force: bool = False) -> None:
        t, now = float(frame.stamp), self._t  # header stamps say when it was captured, the
        base = self._base_at(t)  # bag's log time when the mission used it (as a bag records)
        if base is not None:
            base_cam = np.linalg.solve(base, np.asarray(frame.camera_pose, dtype=np.float64))
            self._write("/tf", now, m.tf_message([m.transform(t, m.BASE_FRAME, m.CAMERA_FRAME, base_cam)]))
        info = m.camera_info(frame)
        self._write("/camera/color/image_raw", now, m.rgb_image(frame))
        self._write("/camera/color/camera_info", now, info)
        self._write("/camera/depth/image_rect_raw", now, m.depth_image(frame))
        self._write("/camera/depth/camera_info", now, info)

    def log_maps(self, grid_map: GridMap, lethal_below: float = 0.2, *, layers: Sequence[str] | None = None,
                 roi: Any = None, force: bool = False, max_cells: int | None = None) -> None:
        t = self._t
        if force or self._map_every(t):
            self._write("/map", t, m.occupancy_grid(t, grid_map, lethal_below))
        if force or self._terrain_every(t):
            self._write("/terrain", t, m.grid_map(t, grid_map, layers))

    def log_robot(self, pose_xyz_yaw: Sequence[float], trajectory: Any = None, *,
                  roll_pitch: Sequence[float] = (0.0, 0.0)) -> None:
        x, y, z, yaw = (float(v) for v in pose_xyz_yaw[:4])
        t = self._t
        base = m.pose_matrix(x, y, z, yaw, float(roll_pitch[0]), float(roll_pitch[1]))
        forward = yaw_rate = 0.0
        if self._base is not None and self._base_t is not None and t > self._base_t:
            dt = t - self._base_t
            dx, dy = x - self._base[0, 3], y - self._base[1, 3]
            forward = (dx * math.cos(yaw) + dy * math.sin(yaw)) / dt
            yaw_rate = math.remainder(yaw - (self._yaw or 0.0), math.tau) / dt
        self._base, self._base_t, self._yaw = base, t, yaw
        self._history.append((t, base))
        self._write("/tf", t, m.tf_message([
            m.transform(t, m.MAP_FRAME, m.ODOM_FRAME, np.eye(4)),
            m.transform(t, m.ODOM_FRAME, m.BASE_FRAME, base),
        ]))
        self._write("/odom", t, m.odometry(t, base, forward, yaw_rate))

    def log_tip(self, tip_xyz: Sequence[float]) -> None:
        if self._base is None:
            return
        t = self._t
        tip = np.eye(4)
        tip[:3, 3] = np.linalg.solve(self._base, np.append(np.asarray(tip_xyz, dtype=np.float64)[:3], 1.0))[:3]
        self._write("/tf", t, m.tf_message([m.transform(t, m.BASE_FRAME, m.TIP_FRAME, tip)]))

    def log_path(self, points: Any) -> None:
        pts = getattr(points, "points", points)
        self._write("/plan", self._t, m.path(self._t, np.zeros((0, 2)) if pts is None else pts))

    def log_probe(self, point_xy: Sequence[float], force_n: float, collapsibility: float) -> None:
        self._event({"type": "probe", "at": [round(float(v), 4) for v in point_xy[:2]],
                     "force_n": float(force_n), "collapsibility": float(collapsibility)})

    def log_force(self, stamp: float, force_n: float) -> None:
        self._write("/probe/wrench", float(stamp), m.wrench(float(stamp), float(force_n)))

    def log_tree(self, text: str, status: str) -> None:
        pass  # the tree is rerun's and the report's; a bag carries what a robot would publish

    def log_event(self, text: str, level: str = "INFO") -> None:
        self._event({"type": "event", "level": level, "text": str(text)})

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._writer.close()
        (mcap,) = self._dir.glob("*.mcap")
        mcap.replace(self.path)
        shutil.rmtree(self._dir, ignore_errors=True)

    # --- internals ----------------------------------------------------------------------
    def _base_at(self, t: float) -> np.ndarray | None:
        """The base pose (map <- base_link) logged last at or before ``t`` (s), as a tf buffer
        looking it up would find; the oldest kept when ``t`` is older still."""
        best = None
        for stamp, base in self._history:
            if stamp <= t + 1e-9:
                best = base
            elif best is None:
                return base
        return best

    def _event(self, payload: dict) -> None:
        payload = {"t": round(self._t, 6), **payload}
        self._write("/terraprobe/events", self._t, m.string(json.dumps(payload)))

    def _write(self, topic: str, t: float, msg: Any) -> None:
        if self._closed:
            return
        data = self._store.serialize_cdr(msg, TOPICS[topic])
        self._writer.write(self._conns[topic], m.stamp_ns(t), data)
