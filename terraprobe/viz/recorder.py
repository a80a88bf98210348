"""Mission recordings: a :class:`Recorder` protocol, a :class:`NullRecorder` and a rerun backend.

The runner calls one recorder every tick; without ``--record`` it is a :class:`NullRecorder`, so
callers never test for "recording on?" (they may check ``recorder.enabled`` before preparing
something expensive). :class:`RerunRecorder` writes a ``.rrd`` file with rerun's file sink
(``RecordingStream.save``): it never spawns or connects to a viewer. Open the file with
``rerun out/<mission>/mission.rrd``.

Entities (map frame, z up, metres; timelines ``sim_time`` (s, mission clock) and ``tick``):

========================  ======================================================================
``camera/rgb``            Image (JPEG-compressed unless ``jpeg_quality=None``)
``camera/depth``          DepthImage, float32 metres (``meter=1``), no return = 0
``camera/segmentation``   SegmentationImage + AnnotationContext (class names and colours)
``world/camera``          Transform3D map <- optical frame + Pinhole (RDF: x right, y down, z fwd)
``map/traversability``    Image, paper colours (:func:`terraprobe.viz.colors.colorize_traversability`)
``map/elevation``         Image, elevation on a colour ramp (NaN transparent)
``map/<layer>``           every other layer (``semantic/plants`` -> ``map/semantic/plants``)
``world/map``             GridMap: the traversability picture laid on the ground plane
``world/terrain``         Points3D: the elevation map as coloured points (down-sampled)
``world/robot``           Transform3D (x, y, z, yaw) + Boxes3D of the trunk
``world/trajectory``      LineStrips3D of the robot's positions (throttled like the maps, and at close)
``world/path``            LineStrips3D of the planned path
``world/probes``          Points3D of every probe so far, coloured and labelled by C
``world/probe_tip``       Points3D, the probe tip
``probe/force``           Scalars, the force sensor's normal force (N) at each sample's stamp
``probe/collapsibility``  Scalars, C of each probe
``tree/status``           TextDocument, the behaviour tree with its status
``events``                TextLog
========================  ======================================================================

Keeping it cheap: maps are sampled down to at most ``map_max_cells`` cells (optionally cropped
to a region of interest) and, like camera frames, are throttled on the mission clock
(``map_period_s``, ``frame_period_s``; pass ``force=True`` to log anyway); the trajectory's line
(``trajectory_period_s``) too, and once more when the recording closes, whole; the tree's text only
when it changed. :class:`Every` is the same throttle for a caller's own use.
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np

from terraprobe.terrain.grid import GridMap
from terraprobe.viz.colors import (
    class_colour,
    colorize_labels,
    colorize_scalar,
    colorize_traversability,
    collapsibility_colour,
    grid_to_image,
)

__all__ = ["Every", "NullRecorder", "Recorder", "Recorders", "RerunRecorder", "map_entity"]

#: Fixed colour ranges of known scalar layers (others use the data's range).
LAYER_RANGES: dict[str, tuple[float, float]] = {
    "collapsibility": (0.0, 1.0),
    "slope": (0.0, math.pi / 2),
    "roughness": (0.0, 0.2),
}

TRUNK_HALF_SIZES = (0.33, 0.15, 0.1)  # m, AlienGo-like trunk box


def map_entity(layer: str) -> str:
    """Entity path of a grid layer: ``map/<layer>``; ``semantic/plants`` -> ``map/semantic/plants``.
    Characters rerun reserves are escaped part by part."""
    import rerun as rr

    parts = [p for p in layer.split("/") if p]
    return "map/" + "/".join(rr.escape_entity_path_part(p) for p in parts)


class Every:
    """Throttle on the mission clock: ``every(t)`` is True at most once per ``period_s`` seconds
    (True the first time; ``period_s <= 0`` is always True)."""

    def __init__(self, period_s: float) -> None:
        self.period_s = float(period_s)
        self._last: float | None = None

    def __call__(self, t: float) -> bool:
        slack = 1e-6 * max(1.0, self.period_s)  # sim clocks sum steps: 1.2 - 0.2 < 1.0
        if self.period_s <= 0 or self._last is None or t - self._last >= self.period_s - slack \
                or t < self._last:
            self._last = t
            return True
        return False


@runtime_checkable
class Recorder(Protocol):
    """What the runner logs. Every method is cheap to call on a :class:`NullRecorder`."""

    enabled: bool

    def set_time(self, sim_time_s: float, tick: int) -> None:
        """Set the current time: ``sim_time_s`` (s, mission clock) and the tick number."""

    def log_frame(self, frame: Any, segmentation: Any = None, *, force: bool = False) -> None:
        """An :class:`~terraprobe.types.RGBDFrame` and its optional Segmentation."""

    def log_maps(self, grid_map: GridMap, lethal_below: float = 0.2, *,
                 layers: Sequence[str] | None = None,
                 roi: tuple[float, float, float, float] | None = None,
                 force: bool = False, max_cells: int | None = None) -> None:
        """Grid layers as pictures (``roi`` = (xmin, ymin, xmax, ymax) m crops them; each is
        strided down to at most ``max_cells`` cells, by default the recorder's own budget)."""

    def log_robot(self, pose_xyz_yaw: Sequence[float], trajectory: Any = None, *,
                  roll_pitch: Sequence[float] = (0.0, 0.0)) -> None:
        """Robot pose (x, y, z m; yaw rad; roll and pitch rad) and the (N, 2+) trajectory so
        far (m: an array, or a list of points the caller goes on appending to; a recorder
        may keep it and log it later, whole)."""

    def log_tip(self, tip_xyz: Sequence[float]) -> None:
        """The probe tip's position in the map frame (m), after :meth:`log_robot`."""

    def log_path(self, points: Any) -> None:
        """The planned path, (N, 2) m or a :class:`~terraprobe.types.Path`; empty clears it."""

    def log_probe(self, point_xy: Sequence[float], force_n: float, collapsibility: float) -> None:
        """One finished probe: where (m), the estimated force (N) and C."""

    def log_force(self, stamp: float, force_n: float) -> None:
        """One force-sensor sample: ``stamp`` (s, mission clock), normal force (N)."""

    def log_tree(self, text: str, status: str) -> None:
        """The behaviour tree as text and its root status."""

    def log_event(self, text: str, level: str = "INFO") -> None:
        """A line of the mission log."""

    def close(self) -> None:
        """Flush and finalise (idempotent)."""


class NullRecorder:
    """A recorder that records nothing (``enabled`` is False)."""

    enabled = False

    def set_time(self, sim_time_s: float, tick: int) -> None:
        pass

    def log_frame(self, frame: Any, segmentation: Any = None, *, force: bool = False) -> None:
        pass

    def log_maps(self, grid_map: GridMap, lethal_below: float = 0.2, *, layers=None, roi=None,
                 force: bool = False, max_cells: int | None = None) -> None:
        pass

    def log_robot(self, pose_xyz_yaw: Sequence[float], trajectory: Any = None, *,
                  roll_pitch: Sequence[float] = (0.0, 0.0)) -> None:
        pass

    def log_tip(self, tip_xyz: Sequence[float]) -> None:
        pass

    def log_path(self, points: Any) -> None:
        pass

    def log_probe(self, point_xy: Sequence[float], force_n: float, collapsibility: float) -> None:
        pass

    def log_force(self, stamp: float, force_n: float) -> None:
        pass

    def log_tree(self, text: str, status: str) -> None:
        pass

    def log_event(self, text: str, level: str = "INFO") -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> "NullRecorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _xy(a: Any) -> np.ndarray:
    a = getattr(a, "points", a)
    if a is None:
        return np.zeros((0, 2))
    a = np.asarray(a, dtype=np.float64)
    if a.size == 0:
        return np.zeros((0, 2))
    return np.atleast_2d(a)


def _lift(xy: np.ndarray, z: float) -> np.ndarray:
    """(N, 2) or (N, 3) -> (N, 3) with z where missing; rows with NaN dropped."""
    if xy.shape[1] >= 3:
        out = xy[:, :3].copy()
    else:
        out = np.column_stack([xy[:, :2], np.full(len(xy), z)])
    return out[np.all(np.isfinite(out), axis=1)]


def _thin(points: np.ndarray, max_points: int) -> np.ndarray:
    if len(points) <= max_points:
        return points
    idx = np.unique(np.linspace(0, len(points) - 1, max_points).round().astype(np.int64))
    return points[idx]


class RerunRecorder:
    """Writes a rerun recording to ``path`` (a ``.rrd`` file); see the module docstring.

    ``frame_period_s`` / ``map_period_s``: least mission-clock time (s) between two logged camera
    frames / map sets (0 = every call); ``trajectory_period_s`` the same for the trajectory's
    line (the robot's pose itself is logged at every call). ``map_max_cells``: maps are strided down to at most this
    many cells (50 000: the paper mission's 16 m x 10 m map at 0.1 m; logging every 0.05 m
    cell each second slows a recorded mission down), unless a call gives its own
    ``max_cells`` (the runner logs the final maps at full resolution). ``jpeg_quality``: RGB
    images are JPEG-compressed (None = raw). ``blueprint``: write a default viewer layout (3D
    world, camera, map, force plot, tree, events).
    """

    enabled = True

    def __init__(
        self,
        path: str | FsPath,
        application_id: str = "terraprobe",
        recording_name: str | None = None,
        *,
        recording_id: str | None = None,
        frame_period_s: float = 0.5,
        map_period_s: float = 1.0,
        trajectory_period_s: float = 1.0,
        map_max_cells: int = 50_000,
        terrain_max_points: int = 40_000,
        trajectory_max_points: int = 5_000,
        jpeg_quality: int | None = 85,
        blueprint: bool = True,
    ) -> None:
        import rerun as rr

        self._rr = rr
        self.path = FsPath(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream(application_id, recording_id=recording_id)
        self._stream.save(str(self.path), default_blueprint=self._blueprint() if blueprint else None)
        if recording_name:
            self._stream.send_recording_name(recording_name)
        self._frame_every = Every(frame_period_s)
        self._map_every = Every(map_period_s)
        self._trajectory_every = Every(trajectory_period_s)
        self._trajectory: Any = None  # the last trajectory handed in
        self._trajectory_logged: tuple[int, int] | None = None  # (id, length) of the one last logged
        self._tree_text: str | None = None
        self.map_max_cells = int(map_max_cells)
        self.terrain_max_points = int(terrain_max_points)
        self.trajectory_max_points = int(trajectory_max_points)
        self.jpeg_quality = jpeg_quality
        self._sim_time = 0.0
        self._tick = 0
        self._classes: tuple[str, ...] | None = None
        self._robot_static = False
        self._force_static = False
        self._probes: list[tuple[float, float, float, float]] = []  # x, y, force, C
        self._closed = False
        self._stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    # -- time ------------------------------------------------------------------------------
    def set_time(self, sim_time_s: float, tick: int) -> None:
        if self._closed:
            return
        self._sim_time = float(sim_time_s)
        self._tick = int(tick)
        self._stream.set_time("sim_time", duration=self._sim_time)
        self._stream.set_time("tick", sequence=self._tick)

    # -- camera ----------------------------------------------------------------------------
    def log_frame(self, frame: Any, segmentation: Any = None, *, force: bool = False) -> None:
        if self._closed or not (force or self._frame_every(self._sim_time)):
            return
        rr, s = self._rr, self._stream
        rgb = np.ascontiguousarray(frame.rgb, dtype=np.uint8)
        img = rr.Image(rgb, color_model="RGB")
        if self.jpeg_quality is not None:
            img = img.compress(jpeg_quality=int(self.jpeg_quality))
        s.log("camera/rgb", img)
        depth = np.asarray(frame.depth, dtype=np.float32)
        k = frame.intrinsics
        depth = np.where(np.isfinite(depth) & (depth >= k.min_range) & (depth <= k.max_range),
                         depth, 0.0).astype(np.float32)
        s.log("camera/depth", rr.DepthImage(depth, meter=1.0))
        if segmentation is not None:
            classes = tuple(segmentation.classes)
            if classes != self._classes:
                self._classes = classes
                s.log("camera/segmentation", rr.AnnotationContext(
                    [rr.AnnotationInfo(id=i, label=name, color=class_colour(name, i))
                     for i, name in enumerate(classes)]), static=True)
            s.log("camera/segmentation",
                  rr.SegmentationImage(np.ascontiguousarray(segmentation.labels, dtype=np.uint8)))
        pose = np.asarray(frame.camera_pose, dtype=np.float64)
        s.log("world/camera", rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))
        s.log("world/camera", rr.Pinhole(
            image_from_camera=[[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]],
            resolution=[k.width, k.height], camera_xyz=rr.ViewCoordinates.RDF,
            image_plane_distance=0.5))

    # -- maps ------------------------------------------------------------------------------
    def log_maps(self, grid_map: GridMap, lethal_below: float = 0.2, *,
                 layers: Sequence[str] | None = None,
                 roi: tuple[float, float, float, float] | None = None,
                 force: bool = False, max_cells: int | None = None) -> None:
        if self._closed or not (force or self._map_every(self._sim_time)):
            return
        rr, s = self._rr, self._stream
        g = grid_map.geometry
        nx, ny = g.shape
        i0, j0, i1, j1 = 0, 0, nx, ny
        if roi is not None:
            lo = g.world_to_cell(np.array([roi[:2]]))[0]
            hi = g.world_to_cell(np.array([roi[2:]]))[0] + 1
            i0, j0 = int(np.clip(lo[0], 0, nx)), int(np.clip(lo[1], 0, ny))
            i1, j1 = int(np.clip(hi[0], i0, nx)), int(np.clip(hi[1], j0, ny))
            if i1 <= i0 or j1 <= j0:
                return
        cells = (i1 - i0) * (j1 - j0)
        budget = self.map_max_cells if max_cells is None else int(max_cells)
        stride = max(1, int(math.ceil(math.sqrt(cells / max(budget, 1)))))
        crop = (slice(i0, i1, stride), slice(j0, j1, stride))
        corner = (g.origin[0] + i0 * g.resolution, g.origin[1] + j0 * g.resolution)
        cell = g.resolution * stride

        names = list(grid_map.layers) if layers is None else [n for n in layers if n in grid_map]
        for name in names:
            a = np.asarray(grid_map[name])[crop]
            if name == "traversability":
                pic = colorize_traversability(a, lethal_below)
            elif name == "region":
                pic = colorize_labels(a)
            elif name.startswith("semantic/"):
                pic = colorize_scalar(a, 0.0, 1.0)
            else:
                lo_hi = LAYER_RANGES.get(name)
                pic = colorize_scalar(a, *(lo_hi or (None, None)))
            pic = np.ascontiguousarray(grid_to_image(pic))
            # naming the colour model spares rerun guessing it for every image
            s.log(map_entity(name), rr.Image(pic, color_model="RGBA" if pic.shape[-1] == 4 else "RGB"))
            if name == "traversability":
                h, w = pic.shape[:2]
                s.log("world/map", rr.GridMap(
                    data=pic.tobytes(),
                    format=rr.components.ImageFormat(width=w, height=h, color_model="RGB",
                                                     channel_datatype="U8"),
                    cell_size=cell, translation=[corner[0], corner[1], -0.01], opacity=0.8))

        if "elevation" in grid_map and (layers is None or "elevation" in layers):
            self._log_terrain(grid_map, crop, lethal_below)

    def _log_terrain(self, grid_map: GridMap, crop: tuple[slice, slice], lethal_below: float) -> None:
        rr = self._rr
        xs, ys = grid_map.geometry.cell_centres()
        z = np.asarray(grid_map["elevation"])[crop]
        x, y = xs[crop], ys[crop]
        ok = np.isfinite(z)
        if "traversability" in grid_map:
            col = colorize_traversability(np.asarray(grid_map["traversability"])[crop], lethal_below)
        else:
            col = colorize_scalar(z)[..., :3]
        pts = np.column_stack([x[ok], y[ok], z[ok]])
        col = col[ok]
        if len(pts) > self.terrain_max_points:
            idx = np.linspace(0, len(pts) - 1, self.terrain_max_points).round().astype(np.int64)
            pts, col = pts[idx], col[idx]
        radius = grid_map.geometry.resolution * max(1, crop[0].step or 1) * 0.5
        self._stream.log("world/terrain", rr.Points3D(pts, colors=col, radii=radius))

    # -- robot, path, probes ---------------------------------------------------------------
    def log_robot(self, pose_xyz_yaw: Sequence[float], trajectory: Any = None, *,
                  roll_pitch: Sequence[float] = (0.0, 0.0)) -> None:
        if self._closed:
            return
        rr, s = self._rr, self._stream
        x, y, z, yaw = (float(v) for v in pose_xyz_yaw[:4])
        if not self._robot_static:
            self._robot_static = True
            s.log("world/robot", rr.Boxes3D(half_sizes=[TRUNK_HALF_SIZES], colors=[(230, 230, 230)],
                                            fill_mode="solid"), static=True)
            s.log("world/robot/heading", rr.Arrows3D(vectors=[[0.5, 0.0, 0.0]],
                                                     colors=[(255, 80, 0)]), static=True)
        s.log("world/robot", rr.Transform3D(
            translation=[x, y, z], rotation_axis_angle=rr.RotationAxisAngle(axis=[0, 0, 1], radians=yaw)))
        if trajectory is not None:
            self._trajectory = trajectory
            if self._trajectory_every(self._sim_time):
                self._log_trajectory()

    def _log_trajectory(self) -> None:
        """The last trajectory handed to :meth:`log_robot` as a line (thinned to
        ``trajectory_max_points``), unless that same list was logged at this length already."""
        key = (id(self._trajectory), len(self._trajectory))
        if key == self._trajectory_logged:
            return
        self._trajectory_logged = key
        pts = _thin(_lift(_xy(self._trajectory), 0.02), self.trajectory_max_points)
        if len(pts) >= 2:
            self._stream.log("world/trajectory", self._rr.LineStrips3D([pts], colors=[(20, 60, 255)], radii=0.02))

    def log_tip(self, tip_xyz: Sequence[float]) -> None:
        if self._closed:
            return
        self._stream.log("world/probe_tip", self._rr.Points3D([[float(v) for v in tip_xyz[:3]]],
                                                              colors=[(255, 200, 0)], radii=0.02))

    def log_path(self, points: Any) -> None:
        if self._closed:
            return
        rr = self._rr
        pts = _lift(_xy(points), 0.04)
        if len(pts) < 2:
            self._stream.log("world/path", rr.Clear(recursive=False))
            return
        self._stream.log("world/path", rr.LineStrips3D([pts], colors=[(160, 32, 240)], radii=0.03))

    def log_probe(self, point_xy: Sequence[float], force_n: float, collapsibility: float) -> None:
        if self._closed:
            return
        rr, s = self._rr, self._stream
        self._probes.append((float(point_xy[0]), float(point_xy[1]), float(force_n),
                             float(collapsibility) if collapsibility is not None else math.nan))
        p = np.array(self._probes)
        labels = [f"C={c:.2f} F={f:.1f} N" if math.isfinite(c) else f"C=? F={f:.1f} N"
                  for _, _, f, c in self._probes]
        s.log("world/probes", rr.Points3D(
            np.column_stack([p[:, 0], p[:, 1], np.full(len(p), 0.05)]),
            colors=[collapsibility_colour(c) for c in p[:, 3]], radii=0.06, labels=labels))
        if math.isfinite(self._probes[-1][3]):
            s.log("probe/collapsibility", rr.Scalars([self._probes[-1][3]]))

    def log_force(self, stamp: float, force_n: float) -> None:
        if self._closed:
            return
        rr, s = self._rr, self._stream
        if not self._force_static:
            self._force_static = True
            s.log("probe/force", rr.SeriesLines(names=["normal force (N)"]), static=True)
        s.set_time("sim_time", duration=float(stamp))
        s.log("probe/force", rr.Scalars([float(force_n)]))
        s.set_time("sim_time", duration=self._sim_time)

    # -- text ------------------------------------------------------------------------------
    def log_tree(self, text: str, status: str) -> None:
        if self._closed:
            return
        text = f"status: {status}\n\n{text}"
        if text == self._tree_text:
            return
        self._tree_text = text
        self._stream.log("tree/status", self._rr.TextDocument(text, media_type=self._rr.MediaType.TEXT))

    def log_event(self, text: str, level: str = "INFO") -> None:
        if self._closed:
            return
        self._stream.log("events", self._rr.TextLog(str(text), level=level))

    # -- lifetime --------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Flush everything to the file and finalise it (footer). Idempotent; later calls to the
        logging methods do nothing."""
        if self._closed:
            return
        if self._trajectory is not None:
            self._log_trajectory()  # whole, whatever the throttle left out
        self._closed = True
        self._stream.flush()
        self._stream.disconnect()

    def __enter__(self) -> "RerunRecorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @staticmethod
    def _blueprint():
        import rerun.blueprint as rrb

        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.Spatial3DView(name="world", origin="world"),
                    rrb.Horizontal(
                        rrb.Spatial2DView(name="rgb", origin="camera/rgb"),
                        rrb.Spatial2DView(name="segmentation", origin="camera",
                                          contents=["camera/rgb", "camera/segmentation"]),
                        rrb.Spatial2DView(name="depth", origin="camera/depth"),
                    ),
                    row_shares=[3, 1],
                ),
                rrb.Vertical(
                    rrb.Spatial2DView(name="traversability", origin="map/traversability"),
                    rrb.TimeSeriesView(name="probe force (N)", origin="probe"),
                    rrb.TextDocumentView(name="tree", origin="tree/status"),
                    rrb.TextLogView(name="events", origin="events"),
                ),
                column_shares=[3, 2],
            ),
            collapse_panels=False,
        )


class Recorders:
    """Several recorders heard as one (``--record --bag``: rerun and the ROS 2 bag). A recorder
    that raises is reported on stderr once and dropped; the others go on: a recording must
    never end a mission."""

    def __init__(self, recorders: Sequence[Any]) -> None:
        self.recorders = list(recorders)
        self.enabled = any(getattr(r, "enabled", True) for r in self.recorders)

    def _each(self, method: str, *args: Any, **kwargs: Any) -> None:
        for rec in list(self.recorders):
            try:
                getattr(rec, method)(*args, **kwargs)
            except Exception as exc:
                import sys

                print(f"warning: {type(rec).__name__}.{method} failed ({type(exc).__name__}: {exc}); "
                      f"that recording stops here", file=sys.stderr)
                self.recorders.remove(rec)
                try:
                    rec.close()
                except Exception:
                    pass

    def set_time(self, sim_time_s: float, tick: int) -> None:
        self._each("set_time", sim_time_s, tick)

    def log_frame(self, frame: Any, segmentation: Any = None, *, force: bool = False) -> None:
        self._each("log_frame", frame, segmentation, force=force)

    def log_maps(self, grid_map: GridMap, lethal_below: float = 0.2, **kwargs: Any) -> None:
        self._each("log_maps", grid_map, lethal_below, **kwargs)

    def log_robot(self, pose_xyz_yaw: Sequence[float], trajectory: Any = None, *,
                  roll_pitch: Sequence[float] = (0.0, 0.0)) -> None:
        self._each("log_robot", pose_xyz_yaw, trajectory, roll_pitch=roll_pitch)

    def log_tip(self, tip_xyz: Sequence[float]) -> None:
        self._each("log_tip", tip_xyz)

    def log_path(self, points: Any) -> None:
        self._each("log_path", points)

    def log_probe(self, point_xy: Sequence[float], force_n: float, collapsibility: float) -> None:
        self._each("log_probe", point_xy, force_n, collapsibility)

    def log_force(self, stamp: float, force_n: float) -> None:
        self._each("log_force", stamp, force_n)

    def log_tree(self, text: str, status: str) -> None:
        self._each("log_tree", text, status)

    def log_event(self, text: str, level: str = "INFO") -> None:
        self._each("log_event", text, level)

    def close(self) -> None:
        self._each("close")
