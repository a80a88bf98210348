"""Perceive: frame -> segmenter -> terrain maps; detect questionable regions on the path."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.behaviours.base import InputsMemo, MissionBehaviour, Status
from terraprobe.navigation import disk_offsets, points_ahead
from terraprobe.calls import PluginCallError
from terraprobe.plugins_api import rate_slot
from terraprobe.safety import UNPROBED
from terraprobe.types import Segmentation


class Perceive(MissionBehaviour):
    """Take the rig's newest RGB-D frame, segment it, integrate both into the terrain maps
    (SUCCESS). A frame already integrated (a camera slower than the tree, or one whose latency
    hands the same capture to two ticks) is not integrated twice. A segmenter with a
    ``rate_hz`` gets one frame in each ``1 / rate_hz`` s slot of the mission clock (the first
    the camera delivers in it); the frames between are left out whole, never mapped without
    their labels (a cell only ever counts as seen with its classes)."""

    writes = ("frame", "segmentation")

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        self._last_stamp: float | None = None
        self._last_depth: np.ndarray | None = None
        self._last_slot: int | None = None  # the segmenter's rate slot of the last frame taken

    def _unusable(self, frame) -> str | None:
        """Why a new frame must not reach the maps, or None: stamped before the last one, no
        valid depth return at all, or the very same depth image as the last (a real depth
        camera's noise never repeats bit for bit: the stream is frozen)."""
        if self._last_stamp is not None and frame.stamp < self._last_stamp:
            return f"frame stamped {frame.stamp:.2f} s, before the last one ({self._last_stamp:.2f} s)"
        depth = np.asarray(frame.depth)
        intr = frame.intrinsics
        with np.errstate(invalid="ignore"):
            valid = np.isfinite(depth) & (depth >= intr.min_range) & (depth <= intr.max_range)
        if not valid.any():
            return f"frame at {frame.stamp:.2f} s has no valid depth"
        if self._last_depth is not None and depth.shape == self._last_depth.shape and np.array_equal(depth, self._last_depth):
            return f"frame at {frame.stamp:.2f} s repeats the last depth image: the camera is frozen"
        return None

    def update(self) -> Status:
        services = self.services
        try:
            frame = services.calls.call("rig.frame", services.rig.frame)
            if frame.stamp == self._last_stamp:
                self.feedback_message = f"no new frame since {frame.stamp:.2f} s"
                return Status.SUCCESS
            slot = rate_slot(services.segmenter, frame.stamp)
            if slot is not None and slot == self._last_slot:
                self.feedback_message = (f"frame at {frame.stamp:.2f} s left out: the segmenter runs at "
                                         f"{services.segmenter.rate_hz:g} Hz")
                return Status.SUCCESS
            problem = self._unusable(frame)
            if problem is not None:  # not integrated: the frame age grows, the runner stops the base
                self._last_stamp = frame.stamp
                services.maps.perception_problem = problem
                self.feedback_message = problem
                return Status.SUCCESS
            seg = services.calls.call(f"segmenter {services.mission.plugins.segmenter.use!r}", services.segmenter.segment, frame)
            label = f"segmenter {services.mission.plugins.segmenter.use!r}"
            if not isinstance(seg, Segmentation) or np.shape(seg.labels) != frame.depth.shape:
                raise PluginCallError(f"{label} returned {type(seg).__name__} (expected a Segmentation of shape {frame.depth.shape})")
            labels = np.asarray(seg.labels)
            if not np.issubdtype(labels.dtype, np.integer):
                raise PluginCallError(f"{label} returned labels of type {labels.dtype} (expected integer class indices)")
            top = int(labels.max()) if labels.size else 0
            if top >= len(seg.classes) or (labels.size and int(labels.min()) < 0):
                raise PluginCallError(f"{label} returned class index {top}, out of range for its {len(seg.classes)} classes")
        except PluginCallError as exc:
            return self.plugin_failed(exc)
        services.calls.timed(services.mapper.integrate, frame, seg)
        self._last_stamp = frame.stamp
        self._last_depth = frame.depth
        self._last_slot = slot
        services.maps.last_frame_stamp = float(frame.stamp)
        services.maps.perception_problem = None
        services.safety.mark_stood_on()
        services.maps.invalidate()
        self.bb.frame = frame
        self.bb.segmentation = seg
        if services.recorder is not None:
            services.recorder.log_frame(frame, seg)
        self.feedback_message = f"{int(np.count_nonzero(seg.labels))} labelled px"
        return Status.SUCCESS


class DetectQuestionableParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    lookahead: float = Field(3.0, gt=0, le=50)  # m along the path
    margin: float = Field(0.4, ge=0, le=5)  # m either side of the path


class DetectQuestionable(MissionBehaviour):
    """SUCCESS with ``region`` set when a questionable region of unknown collapsibility lies on
    or near the path within ``lookahead`` m; FAILURE when there is none."""

    Params = DetectQuestionableParams
    reads = ("path",)
    writes = ("region",)

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        self._memo = InputsMemo()  # the last search's region id or None

    def update(self) -> Status:
        services = self.services
        path = self.get("path")
        if path is None:
            return self.fail("no path")
        state = services.rig.state()
        if not self._memo.holds(services, state, path):  # a new map, path or pose
            self._memo.remember(services, state, path, self._first_unprobed(path, state.pose.xy))
        rid = self._memo.value
        if rid is None:
            return self.fail("nothing questionable ahead")
        self.bb.region = rid
        self.feedback_message = f"region {rid} ahead"
        return Status.SUCCESS

    def _first_unprobed(self, path, xy: np.ndarray) -> int | None:
        """The id of the first unprobed, not avoided questionable region within the margin of
        the path ahead, in order along the path; None when there is none."""
        services = self.services
        geom = services.mapper.map.geometry
        ahead = points_ahead(path.points, xy, self.params.lookahead, geom.resolution)
        if len(ahead) == 0:
            return None
        offsets = disk_offsets(self.params.margin + services.footprint_radius, geom.resolution)
        unprobed = services.safety.safety_layer() & UNPROBED  # questionable, unknown C, not avoided
        centres = geom.world_to_cell(ahead)
        # most ticks nothing unprobed lies near the path: one test over its bounding box
        n = int(np.abs(offsets).max())
        lo = np.maximum(centres.min(axis=0) - n, 0)
        hi = np.minimum(centres.max(axis=0) + n + 1, geom.shape)
        if not unprobed[lo[0]:hi[0], lo[1]:hi[1]].any():
            return None
        # every cell within the margin of every point ahead, nearest point first
        cells = (centres[:, None, :] + offsets[None, :, :]).reshape(-1, 2)
        cells = cells[geom.inside(cells)]
        cells = cells[unprobed[cells[:, 0], cells[:, 1]] > 0]
        if len(cells) == 0:
            return None
        return int(services.mapper.map["region"][cells[0, 0], cells[0, 1]])  # the first along the path
