"""The example's rig ``point``: a kinematic point robot on a flat map with a scripted camera.

Not a simulator: the robot is a disk that moves exactly as commanded (a unicycle), the camera
ray-casts the flat ground z = 0, painted plain grey-brown except inside the ``patches`` the
mission's ``with:`` lists, and a press reads the force the patch under the tip names. It is
built on :class:`terraprobe.testing.FakeRig`, the authoring kit's rig; everything a rig must do
(command deadlines, speed limits, no walking with the arm out, a force stream, falls) comes
from there. Its missions have no ``world``: the rig owns no mission keys, its scene is
``patches``, and the map grows with what the camera sees, as on a real robot.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from terraprobe.plugins_api import PluginContext, as_params
from terraprobe.rig import Footprint, SpeedLimits
from terraprobe.testing import GROUND_RGB, HARD_GROUND_N, FakeRig, FlatGroundCamera, ScriptedPatch

RGB = list[int]


class PatchParams(BaseModel):
    """One patch of the scene: where (a box), what the camera sees, what a press reads."""

    model_config = ConfigDict(extra="forbid")

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_-]*$", max_length=64)
    box: list[float] = Field(min_length=4, max_length=4)
    """xmin, ymin, xmax, ymax (m, map frame)."""
    rgb: RGB = Field(default_factory=lambda: [40, 160, 50], min_length=3, max_length=3)
    """Colour the camera paints the patch (0-255 per channel)."""
    force_n: float = Field(default=HARD_GROUND_N, ge=0, le=450)
    """What a press on the patch reads (N)."""
    cover: Literal["none", "plants", "water"] = "plants"
    """Ground truth: what covers it (for the report; the robot sees only the colour)."""
    ground: Literal["hard", "soft", "collapsible", "pit"] = "hard"
    """Ground truth: what lies under it; a base centre on collapsible ground or a pit falls."""

    @model_validator(mode="after")
    def _check(self) -> "PatchParams":
        x0, y0, x1, y1 = self.box
        if not (x0 < x1 and y0 < y1):
            raise ValueError("box must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax")
        if not all(0 <= c <= 255 for c in self.rgb):
            raise ValueError("rgb channels must lie in 0..255")
        return self


class PointParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    patches: list[PatchParams] = Field(default_factory=list, max_length=100)
    """The scene, later patches over earlier ones."""
    ground_rgb: RGB = Field(default_factory=lambda: list(GROUND_RGB), min_length=3, max_length=3)
    """Colour of plain ground (0-255 per channel)."""
    ground_force_n: float = Field(default=HARD_GROUND_N, ge=0, le=450)
    """What a press on plain ground reads (N)."""
    footprint_radius: float = Field(default=0.3, gt=0, le=2.0)
    """Radius of the robot's disk (m); its body box is the disk's bounding square."""
    max_speed: float = Field(default=1.0, gt=0, le=3.0)
    """Fastest forward speed the base accepts (m/s)."""
    max_yaw_rate: float = Field(default=0.8, gt=0, le=5.0)
    """Fastest turn the base accepts (rad/s)."""
    camera_width: int = Field(default=64, ge=8, le=640)
    """Image width (px)."""
    camera_height: int = Field(default=48, ge=8, le=480)
    """Image height (px)."""
    camera_mount_height: float = Field(default=0.45, gt=0.05, le=3.0)
    """Camera height above the ground (m); it sits 0.33 m ahead of the base centre."""
    camera_pitch_deg: float = Field(default=30.0, gt=0, lt=90)
    """Camera tilt below the horizon (deg)."""
    depth_noise: bool = True
    """D435 depth noise on the camera (a real camera's frames never repeat bit for bit)."""


class PointRig(FakeRig):
    """A kinematic point robot on a flat map with a scripted camera (module docstring)."""

    Params = PointParams

    def __init__(self, params: PointParams | dict | None, context: PluginContext):
        p = as_params(PointParams, params)
        mission = context.mission
        r = p.footprint_radius
        camera = FlatGroundCamera(width=p.camera_width, height=p.camera_height,
                                  mount=(0.33, 0.0, p.camera_mount_height), pitch=math.radians(p.camera_pitch_deg),
                                  depth_noise=p.depth_noise, seed=context.seed)
        patches = [ScriptedPatch(q.name, tuple(q.box), tuple(q.rgb), q.force_n, q.cover, q.ground) for q in p.patches]
        super().__init__(
            start=tuple(mission.robot.start) if mission is not None else (0.0, 0.0, 0.0),
            footprint=Footprint(r, 2 * r, 2 * r),
            speed_limits=SpeedLimits(p.max_speed, p.max_yaw_rate),
            reach=tuple(mission.probing.reach) if mission is not None else (0.4, 0.7),
            camera=camera, patches=patches, ground_rgb=tuple(p.ground_rgb), ground_force_n=p.ground_force_n,
        )
