"""The plugin module named by the ``terraprobe`` entry point.

It registers one component per hook, each a class called as ``factory(params, context)`` (a
behaviour: ``factory(name, params, context)``) with ``params`` an instance of its ``Params``
model (terraprobe validates the mission's ``with:`` mapping against it, so a typo in a mission
is an error that names the key):

- segmenter ``threshold``: labels pixels whose RGB lies inside a box as one class;
- path planner ``straight``: the straight cell line from start to goal, if it crosses no lethal
  cell, else :class:`terraprobe.errors.NoPathError`;
- probe planner ``closest-cell``: the region cell nearest the robot, pressed from the middle of
  the reach band (:mod:`terraprobe_example.probe_planner`);
- force sensor ``constant``: a fixed force at a fixed rate, for bench tests;
- behaviour ``look-around``: turn on the spot until the camera has swept the surroundings, and
  tree ``look-first``: one look round, then the built-in ``default`` tree
  (:mod:`terraprobe_example.behaviours`);
- rig ``point``: a kinematic point robot on a flat map with a scripted camera
  (:mod:`terraprobe_example.rig`).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

import terraprobe
from terraprobe.errors import GoalBlockedError, NoPathError, StartBlockedError
from terraprobe.hookspecs import hookimpl
from terraprobe.plugins_api import ForceSensor, PathPlanner, PluginContext, Segmenter
from terraprobe.types import SEMANTIC_CLASSES, ForceSample, Path, RGBDFrame, Segmentation

#: The plugin API this plugin was written against.
REQUIRES_PLUGIN_API = 1
if terraprobe.PLUGIN_API_VERSION != REQUIRES_PLUGIN_API:  # fail loudly at import: terraprobe names us
    raise ImportError(
        f"terraprobe-example needs plugin API {REQUIRES_PLUGIN_API}, terraprobe has {terraprobe.PLUGIN_API_VERSION}"
    )

# after the version check: these modules use the API it vouches for
from terraprobe_example.behaviours import LookAround, look_first_tree
from terraprobe_example.probe_planner import ClosestCellPlanner
from terraprobe_example.rig import PointRig

RGB = list[int]


class ThresholdParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    label: str = "plants"
    """Class given to pixels inside the box (one of terraprobe.types.SEMANTIC_CLASSES)."""
    rgb_min: RGB = Field(default_factory=lambda: [0, 90, 0], min_length=3, max_length=3)
    """Lower corner of the RGB box (0-255 per channel, inclusive)."""
    rgb_max: RGB = Field(default_factory=lambda: [110, 255, 110], min_length=3, max_length=3)
    """Upper corner of the RGB box (0-255 per channel, inclusive)."""

    @model_validator(mode="after")
    def _check(self) -> "ThresholdParams":
        if self.label not in SEMANTIC_CLASSES or self.label == "none":
            raise ValueError(f"label must be one of {list(SEMANTIC_CLASSES[1:])}; found {self.label!r}")
        for lo, hi in zip(self.rgb_min, self.rgb_max):
            if not 0 <= lo <= hi <= 255:
                raise ValueError("rgb_min and rgb_max must satisfy 0 <= rgb_min <= rgb_max <= 255 per channel")
        return self


class ThresholdSegmenter(Segmenter):
    """Labels every pixel whose colour lies in ``[rgb_min, rgb_max]`` as ``label``."""

    Params = ThresholdParams
    classes = SEMANTIC_CLASSES

    def __init__(self, params: ThresholdParams, context: PluginContext):
        self.params = params
        self.index = SEMANTIC_CLASSES.index(params.label)

    def segment(self, frame: RGBDFrame) -> Segmentation:
        rgb = np.asarray(frame.rgb)
        lo = np.asarray(self.params.rgb_min, dtype=rgb.dtype)
        hi = np.asarray(self.params.rgb_max, dtype=rgb.dtype)
        inside = np.all((rgb >= lo) & (rgb <= hi), axis=-1)
        labels = np.where(inside, self.index, 0).astype(np.uint8)
        return Segmentation(labels, SEMANTIC_CLASSES)


class StraightParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    allow_unknown: bool = True
    """Cross unobserved cells (False: they block the line)."""


class StraightPlanner(PathPlanner):
    """The straight 8-connected cell line from start to goal, or NoPathError."""

    Params = StraightParams

    def __init__(self, params: StraightParams, context: PluginContext):
        self.params = params

    def plan(self, costmap, start, goal) -> Path:
        geo = costmap.geometry
        cost = np.asarray(costmap.cost, dtype=np.float64)
        if not self.params.allow_unknown:
            cost = np.where(costmap.unknown, np.inf, cost)
        ends = []
        for what, xy, error in (("start", start, StartBlockedError), ("goal", goal, GoalBlockedError)):
            ij = geo.world_to_cell(np.asarray(xy, dtype=float)[None, :])[0]
            if not geo.inside(ij[None, :])[0]:
                raise error(f"straight: {what} {tuple(xy)} lies outside the map")
            if not math.isfinite(cost[ij[0], ij[1]]):
                raise error(f"straight: {what} {tuple(xy)} lies in a lethal cell")
            ends.append(ij)
        (i0, j0), (i1, j1) = ends
        n = max(abs(i1 - i0), abs(j1 - j0))
        t = np.arange(n + 1) / max(n, 1)
        cells = np.stack([np.rint(i0 + t * (i1 - i0)), np.rint(j0 + t * (j1 - j0))], axis=1).astype(int)
        c = cost[cells[:, 0], cells[:, 1]]
        if not np.all(np.isfinite(c)):
            raise NoPathError(f"straight: the line from {tuple(start)} to {tuple(goal)} crosses a lethal cell")
        steps = np.linalg.norm(np.diff(cells, axis=0), axis=1) * geo.resolution
        total = float(np.sum(steps * 0.5 * (c[:-1] + c[1:])))
        return Path(geo.cell_to_world(cells), total, {"planner": "straight"})


class ConstantParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    force_n: float = Field(default=100.0, ge=0, le=450)
    """The force every sample reads (N)."""
    rate_hz: float = Field(default=100.0, gt=0, le=10_000)
    """Sample rate (Hz)."""


class ConstantForceSensor(ForceSensor):
    """Reads ``force_n`` at ``rate_hz`` from ``start(now)`` on, every sample valid, while the
    tip is on the ground (the rig's arm pressing or holding) and 0 N while it is in the air,
    as an ideal sensor would: terraprobe does not believe a force read in free air
    (docs/reliability.md). Without a rig (a unit test) every sample reads ``force_n``."""

    Params = ConstantParams

    def __init__(self, params: ConstantParams, context: PluginContext):
        self.params = params
        self.rig = context.rig
        self._t0: float | None = None
        self._k = 0

    def start(self, now: float) -> None:
        self._t0, self._k = float(now), 1

    def poll(self, now: float) -> list[ForceSample]:
        if self._t0 is None:
            return []
        period = 1.0 / self.params.rate_hz
        last = int(math.floor((now - self._t0) / period + 1e-9))
        force = self.params.force_n if self._tip_down() else 0.0
        out = [ForceSample(self._t0 + k * period, force, True) for k in range(self._k, last + 1)]
        self._k = max(self._k, last + 1)
        return out

    def _tip_down(self) -> bool:
        if self.rig is None:
            return True
        return self.rig.arm_status().phase.value in ("pressing", "holding")

    def stop(self) -> None:
        self._t0 = None


@hookimpl
def terraprobe_segmenters():
    return {"threshold": ThresholdSegmenter}


@hookimpl
def terraprobe_path_planners():
    return {"straight": StraightPlanner}


@hookimpl
def terraprobe_probe_planners():
    return {"closest-cell": ClosestCellPlanner}


@hookimpl
def terraprobe_force_sensors():
    return {"constant": ConstantForceSensor}


@hookimpl
def terraprobe_behaviours():
    return {"look-around": LookAround}


@hookimpl
def terraprobe_trees():
    return {"look-first": look_first_tree}


@hookimpl
def terraprobe_rigs():
    return {"point": PointRig}
