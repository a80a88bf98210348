"""ROS 2 messages from terraprobe's types, built with ``rosbags``' typestore (the ``ros`` extra).

Standard definitions come from rosbags' ROS 2 Humble store; ``grid_map_msgs/msg/GridMap`` and
``GridMapInfo`` (not part of ROS' core) are registered from their ``.msg`` text below, as in
grid_map's ROS 2 branch. Stamps are the mission clock (s) as ``builtin_interfaces/Time``: a
simulated run starts at 0 (play it with ``use_sim_time``). Frames follow REP 105:
``map -> odom -> base_link -> {camera_color_optical_frame, probe_tip}``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from terraprobe.terrain.grid import GridMap
from terraprobe.ros.occupancy import occupancy_from_traversability
from terraprobe.types import RGBDFrame

__all__ = [
    "MAP_FRAME", "ODOM_FRAME", "BASE_FRAME", "CAMERA_FRAME", "TIP_FRAME",
    "typestore", "stamp_ns", "header", "transform", "tf_message", "odometry", "rgb_image",
    "depth_image", "camera_info", "wrench", "path", "occupancy_grid", "grid_map", "string",
    "grid_from_message", "frame_from_messages", "pose_matrix",
]

MAP_FRAME, ODOM_FRAME, BASE_FRAME = "map", "odom", "base_link"
CAMERA_FRAME, TIP_FRAME = "camera_color_optical_frame", "probe_tip"

GRID_MAP_INFO_MSG = """\
# Resolution of the grid (m per cell).
float64 resolution
# Length in x (m).
float64 length_x
# Length in y (m).
float64 length_y
# Pose of the grid map's centre in the header's frame (m).
geometry_msgs/Pose pose
"""

GRID_MAP_MSG = """\
std_msgs/Header header
grid_map_msgs/GridMapInfo info
# Layer names, one per entry of data.
string[] layers
# Layers that must be valid for a cell to be valid (optional).
string[] basic_layers
# Column-major Eigen matrices: cell (0, 0) at the largest x and y.
std_msgs/Float32MultiArray[] data
# Circular-buffer start indices (0 here).
uint16 outer_start_index
uint16 inner_start_index
"""


@lru_cache(maxsize=1)
def typestore():
    """ROS 2 Humble's message definitions plus grid_map_msgs (one store per process)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    types.update(get_types_from_msg(GRID_MAP_INFO_MSG, "grid_map_msgs/msg/GridMapInfo"))
    types.update(get_types_from_msg(GRID_MAP_MSG, "grid_map_msgs/msg/GridMap"))
    store.register(types)
    return store


def _t(name: str):
    return typestore().types[name]


def stamp_ns(t: float) -> int:
    """Mission-clock seconds -> integer nanoseconds (a bag's timestamp)."""
    return int(round(float(t) * 1e9))


def _time(t: float):
    ns = stamp_ns(t)
    return _t("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def header(t: float, frame_id: str):
    """``std_msgs/Header`` at mission time ``t`` (s) in ``frame_id``."""
    return _t("std_msgs/msg/Header")(stamp=_time(t), frame_id=frame_id)


def pose_matrix(x: float, y: float, z: float, yaw: float, roll: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    """4x4 homogeneous transform of a base pose (m, rad; intrinsic z-y-x: yaw, pitch, roll)."""
    out = np.eye(4)
    out[:3, :3] = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
    out[:3, 3] = (x, y, z)
    return out


def _pose(matrix: np.ndarray):
    qx, qy, qz, qw = Rotation.from_matrix(np.asarray(matrix)[:3, :3]).as_quat()
    px, py, pz = (float(v) for v in np.asarray(matrix)[:3, 3])
    return _t("geometry_msgs/msg/Pose")(
        position=_t("geometry_msgs/msg/Point")(x=px, y=py, z=pz),
        orientation=_t("geometry_msgs/msg/Quaternion")(x=float(qx), y=float(qy), z=float(qz), w=float(qw)),
    )


def transform(t: float, parent: str, child: str, matrix: np.ndarray):
    """``geometry_msgs/TransformStamped``: ``child``'s pose in ``parent`` (4x4, m)."""
    p = _pose(matrix)
    return _t("geometry_msgs/msg/TransformStamped")(
        header=header(t, parent), child_frame_id=child,
        transform=_t("geometry_msgs/msg/Transform")(
            translation=_t("geometry_msgs/msg/Vector3")(x=p.position.x, y=p.position.y, z=p.position.z),
            rotation=p.orientation,
        ),
    )


def tf_message(transforms: Sequence[Any]):
    """``tf2_msgs/TFMessage`` of ``TransformStamped`` messages."""
    return _t("tf2_msgs/msg/TFMessage")(transforms=list(transforms))


def _vec(x: float = 0.0, y: float = 0.0, z: float = 0.0):
    return _t("geometry_msgs/msg/Vector3")(x=float(x), y=float(y), z=float(z))


def odometry(t: float, base: np.ndarray, forward_mps: float, yaw_rate: float):
    """``nav_msgs/Odometry``: pose in ``odom``, twist in ``base_link`` (m/s, rad/s).
    Covariances are zero: the simulated odometry is exact."""
    zeros = np.zeros(36, dtype=np.float64)
    return _t("nav_msgs/msg/Odometry")(
        header=header(t, ODOM_FRAME), child_frame_id=BASE_FRAME,
        pose=_t("geometry_msgs/msg/PoseWithCovariance")(pose=_pose(base), covariance=zeros),
        twist=_t("geometry_msgs/msg/TwistWithCovariance")(
            twist=_t("geometry_msgs/msg/Twist")(linear=_vec(forward_mps), angular=_vec(z=yaw_rate)),
            covariance=zeros.copy(),
        ),
    )


def rgb_image(frame: RGBDFrame):
    """``sensor_msgs/Image``, ``rgb8``."""
    rgb = np.ascontiguousarray(frame.rgb, dtype=np.uint8)
    h, w = rgb.shape[:2]
    return _t("sensor_msgs/msg/Image")(
        header=header(frame.stamp, CAMERA_FRAME), height=h, width=w, encoding="rgb8",
        is_bigendian=0, step=w * 3, data=rgb.reshape(-1),
    )


def depth_image(frame: RGBDFrame):
    """``sensor_msgs/Image``, ``32FC1`` metres along the optical axis (REP 118), registered to
    the colour image; no return (0, out of range) is NaN."""
    intr = frame.intrinsics
    d = np.asarray(frame.depth, dtype=np.float32).copy()
    d[~np.isfinite(d) | (d < intr.min_range) | (d > intr.max_range)] = np.nan
    h, w = d.shape
    return _t("sensor_msgs/msg/Image")(
        header=header(frame.stamp, CAMERA_FRAME), height=h, width=w, encoding="32FC1",
        is_bigendian=0, step=w * 4, data=np.frombuffer(d.astype("<f4").tobytes(), dtype=np.uint8),
    )


def camera_info(frame: RGBDFrame):
    """``sensor_msgs/CameraInfo`` of the (undistorted, pinhole) camera."""
    i = frame.intrinsics
    return _t("sensor_msgs/msg/CameraInfo")(
        header=header(frame.stamp, CAMERA_FRAME), height=int(i.height), width=int(i.width),
        distortion_model="plumb_bob", d=np.zeros(5),
        k=np.array([i.fx, 0, i.cx, 0, i.fy, i.cy, 0, 0, 1], dtype=np.float64),
        r=np.eye(3).reshape(-1),
        p=np.array([i.fx, 0, i.cx, 0, 0, i.fy, i.cy, 0, 0, 0, 1, 0], dtype=np.float64),
        binning_x=0, binning_y=0,
        roi=_t("sensor_msgs/msg/RegionOfInterest")(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
    )


def wrench(t: float, force_n: float):
    """``geometry_msgs/WrenchStamped`` in ``probe_tip``: the ground's normal push on the tip as
    +z force (N); no torque is measured."""
    return _t("geometry_msgs/msg/WrenchStamped")(
        header=header(t, TIP_FRAME),
        wrench=_t("geometry_msgs/msg/Wrench")(force=_vec(z=force_n), torque=_vec()),
    )


def path(t: float, points: np.ndarray, z: float = 0.0):
    """``nav_msgs/Path`` in ``map`` of (N, 2) points (m); each pose faces the next point."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2) if np.size(points) else np.zeros((0, 2))
    poses = []
    for k, (x, y) in enumerate(pts):
        nxt = pts[min(k + 1, len(pts) - 1)] - pts[max(k - 1, 0) if k == len(pts) - 1 else k]
        yaw = float(np.arctan2(nxt[1], nxt[0])) if np.any(nxt) else 0.0
        poses.append(_t("geometry_msgs/msg/PoseStamped")(header=header(t, MAP_FRAME), pose=_pose(pose_matrix(x, y, z, yaw))))
    return _t("nav_msgs/msg/Path")(header=header(t, MAP_FRAME), poses=poses)


def occupancy_grid(t: float, grid: GridMap, lethal_below: float = 0.2):
    """``nav_msgs/OccupancyGrid`` of ``grid['traversability']`` (:mod:`terraprobe.ros.occupancy`)."""
    g = grid.geometry
    occ = occupancy_from_traversability(grid["traversability"], lethal_below)
    nx, ny = g.shape
    return _t("nav_msgs/msg/OccupancyGrid")(
        header=header(t, MAP_FRAME),
        info=_t("nav_msgs/msg/MapMetaData")(
            map_load_time=_time(t), resolution=float(g.resolution), width=nx, height=ny,
            origin=_pose(pose_matrix(g.origin[0], g.origin[1], 0.0, 0.0)),
        ),
        data=np.ascontiguousarray(occ.T).reshape(-1),
    )


def grid_map(t: float, grid: GridMap, layers: Sequence[str] | None = None):
    """``grid_map_msgs/GridMap`` with every layer (or ``layers``) as float32 (bool and int
    layers converted; NaN stays NaN). grid_map's storage: index (0, 0) at the largest x and y,
    each layer a column-major matrix of ``nx`` rows (along -x) and ``ny`` columns (along -y)."""
    g = grid.geometry
    names = list(layers) if layers is not None else sorted(grid.layers)
    nx, ny = g.shape
    dim = _t("std_msgs/msg/MultiArrayDimension")
    data = []
    for name in names:
        m = np.asarray(grid[name], dtype=np.float32)[::-1, ::-1]
        data.append(_t("std_msgs/msg/Float32MultiArray")(
            layout=_t("std_msgs/msg/MultiArrayLayout")(
                dim=[dim(label="column_index", size=ny, stride=nx * ny), dim(label="row_index", size=nx, stride=nx)],
                data_offset=0,
            ),
            data=np.ascontiguousarray(m.T).reshape(-1),
        ))
    sx, sy = g.size
    centre = (g.origin[0] + sx / 2.0, g.origin[1] + sy / 2.0)
    return _t("grid_map_msgs/msg/GridMap")(
        header=header(t, MAP_FRAME),
        info=_t("grid_map_msgs/msg/GridMapInfo")(
            resolution=float(g.resolution), length_x=float(sx), length_y=float(sy),
            pose=_pose(pose_matrix(centre[0], centre[1], 0.0, 0.0)),
        ),
        layers=names, basic_layers=["elevation"] if "elevation" in names else [],
        data=data, outer_start_index=0, inner_start_index=0,
    )


def grid_from_message(msg) -> GridMap:
    """A :class:`GridMap` back from a decoded ``grid_map_msgs/GridMap`` (start indices 0)."""
    from terraprobe.terrain.grid import GridGeometry

    info = msg.info
    res = float(info.resolution)
    nx, ny = int(round(info.length_x / res)), int(round(info.length_y / res))
    x0 = float(info.pose.position.x) - info.length_x / 2.0
    y0 = float(info.pose.position.y) - info.length_y / 2.0
    out = GridMap(GridGeometry((x0, y0), res, (nx, ny)))
    for name, arr in zip(msg.layers, msg.data):
        m = np.asarray(arr.data, dtype=np.float32).reshape(ny, nx).T  # column-major matrix (nx, ny)
        out[name] = np.ascontiguousarray(m[::-1, ::-1])
    return out


def string(text: str):
    """``std_msgs/String``."""
    return _t("std_msgs/msg/String")(data=str(text))


def image_array(msg) -> np.ndarray:
    """A decoded ``sensor_msgs/Image`` (rgb8, bgr8, mono8, 32FC1, 16UC1 mm) as an array."""
    h, w, enc = int(msg.height), int(msg.width), msg.encoding
    raw = np.asarray(msg.data, dtype=np.uint8)
    rows = raw.reshape(h, int(msg.step))
    if enc in ("rgb8", "bgr8"):
        img = rows[:, : w * 3].reshape(h, w, 3)
        return img[..., ::-1].copy() if enc == "bgr8" else img.copy()
    if enc == "mono8":
        return rows[:, :w].copy()
    if enc == "32FC1":
        return rows[:, : w * 4].copy().view(">f4" if msg.is_bigendian else "<f4").reshape(h, w).astype(np.float32)
    if enc in ("16UC1", "mono16"):  # millimetres (REP 118)
        mm = rows[:, : w * 2].copy().view(">u2" if msg.is_bigendian else "<u2").reshape(h, w)
        out = mm.astype(np.float32) / 1000.0
        out[mm == 0] = np.nan
        return out
    raise ValueError(f"unsupported image encoding {enc!r} (expected rgb8, bgr8, mono8, 32FC1 or 16UC1)")


def frame_from_messages(rgb_msg, depth_msg, info_msg, camera_pose: np.ndarray) -> RGBDFrame:
    """An :class:`RGBDFrame` from decoded colour, depth and camera_info messages and the camera's
    pose (4x4, map <- optical) at the colour image's stamp."""
    from terraprobe.types import CameraIntrinsics

    k = np.asarray(info_msg.k, dtype=np.float64)
    rgb = image_array(rgb_msg)
    if rgb.ndim == 2:  # mono8: grey in all three channels
        rgb = np.repeat(rgb[:, :, None], 3, axis=2)
    depth = image_array(depth_msg)
    depth = np.nan_to_num(depth, nan=0.0, posinf=0.0, neginf=0.0).astype(np.float32)
    intr = CameraIntrinsics(fx=float(k[0]), fy=float(k[4]), cx=float(k[2]), cy=float(k[5]),
                            width=int(info_msg.width), height=int(info_msg.height))
    st = rgb_msg.header.stamp
    return RGBDFrame(rgb=rgb, depth=depth, intrinsics=intr, camera_pose=np.asarray(camera_pose, dtype=np.float64),
                     stamp=st.sec + st.nanosec * 1e-9)
