"""The mission file schema (DESIGN section 4, a contract), as pydantic models.

Every model forbids unknown keys and validates strictly (YAML ``"3"`` is not the number 3). The
defaults are the paper's values: 0.05 m cells, plants 0.8, water 0.3, F_hard = 100 N, 5 Hz.
Plugin ``with:`` parameters and inline trees are checked afterwards against the registry
(:mod:`terraprobe.loader`), because only the plugins know their own parameters.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

Material = Literal["hard", "soft", "collapsible", "pit"]
Cover = Literal["none", "plants", "water"]
Name = Annotated[str, Field(pattern=r"^[a-z0-9][a-z0-9-]*$", max_length=64)]
PatchName = Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_-]*$", max_length=64)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Coordinate = Annotated[float, Field(allow_inf_nan=False, ge=-10_000, le=10_000)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, populate_by_name=True)


class Area(Strict):
    """Exactly one of ``box: [xmin, ymin, xmax, ymax]``, ``circle: [cx, cy, r]`` or
    ``polygon: [[x, y], ...]`` (m, map frame)."""

    box: Annotated[list[Coordinate], Field(min_length=4, max_length=4)] | None = None
    circle: Annotated[list[Coordinate], Field(min_length=3, max_length=3)] | None = None
    polygon: (
        Annotated[
            list[Annotated[list[Coordinate], Field(min_length=2, max_length=2)]],
            Field(min_length=3, max_length=1000),
        ]
        | None
    ) = None

    @model_validator(mode="after")
    def _one_shape(self) -> "Area":
        given = [k for k in ("box", "circle", "polygon") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"expected exactly one of box, circle, polygon; found {given or 'none'}")
        if self.box is not None and not (self.box[0] < self.box[2] and self.box[1] < self.box[3]):
            raise ValueError("box must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax")
        if self.circle is not None and not self.circle[2] > 0:
            raise ValueError("circle radius must be > 0")
        if self.polygon is not None and abs(_polygon_area(np.asarray(self.polygon))) < 1e-9:
            raise ValueError("polygon has zero area")
        return self

    def bounds(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounds (xmin, ymin, xmax, ymax) in m."""
        if self.box is not None:
            return tuple(self.box)  # type: ignore[return-value]
        if self.circle is not None:
            cx, cy, r = self.circle
            return (cx - r, cy - r, cx + r, cy + r)
        pts = np.asarray(self.polygon)
        return (float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max()))

    def contains(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Vectorised point-in-area test over arrays of x, y (m); boundaries count as inside."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.box is not None:
            x0, y0, x1, y1 = self.box
            return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        if self.circle is not None:
            cx, cy, r = self.circle
            return (x - cx) ** 2 + (y - cy) ** 2 <= r * r
        pts = np.asarray(self.polygon, dtype=float)
        inside = np.zeros(np.broadcast(x, y).shape, dtype=bool)
        xj, yj = pts[-1]
        for xi, yi in pts:  # even-odd rule, vectorised over the query points
            crosses = ((yi > y) != (yj > y)) & (x < (xj - xi) * (y - yi) / ((yj - yi) or 1e-300) + xi)
            inside ^= crosses
            xj, yj = xi, yi
        return inside


def _polygon_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


class Patch(Strict):
    """A region of ground: what the camera sees (``cover``) and what a probe finds (``ground``)."""

    name: PatchName
    area: Area
    cover: Cover = "none"
    ground: Material = "hard"
    depth: Annotated[float, Field(gt=0, le=5, allow_inf_nan=False)] | None = None  # m

    @model_validator(mode="after")
    def _depth(self) -> "Patch":
        if self.depth is not None and not (self.ground == "pit" or self.cover == "water"):
            raise ValueError("depth applies only to pits and water")
        return self


class Relief(Strict):
    """Geometry the depth camera sees: a ``ramp`` rising ``rise`` m along ``axis``, a field of
    ``rocks`` up to ``height`` m, or a ``block`` of ``height`` m."""

    area: Area
    kind: Literal["ramp", "rocks", "block"]
    rise: Annotated[float, Field(gt=0, le=3, allow_inf_nan=False)] | None = None
    axis: Literal["x", "y", "-x", "-y"] = "x"
    height: Annotated[float, Field(gt=0, le=3, allow_inf_nan=False)] | None = None
    #: Visual only: RGB in [0, 1]; lets a scene hold distractors (green rocks, blue blocks).
    color: Annotated[list[Annotated[float, Field(ge=0, le=1)]], Field(min_length=3, max_length=3)] | None = None

    @model_validator(mode="after")
    def _params(self) -> "Relief":
        if self.kind == "ramp" and self.rise is None:
            raise ValueError("a ramp needs rise (m)")
        if self.kind in ("rocks", "block") and self.height is None:
            raise ValueError(f"{self.kind} needs height (m)")
        if self.kind == "ramp" and self.area.box is None:
            raise ValueError("a ramp's area must be a box")
        return self


class World(Strict):
    """The simulated world: bounds (m), the ground everywhere else, patches and relief."""

    bounds: Annotated[list[Coordinate], Field(min_length=4, max_length=4)]
    ground: Material = "hard"
    patches: Annotated[list[Patch], Field(max_length=500)] = Field(default_factory=list)
    relief: Annotated[list[Relief], Field(max_length=500)] = Field(default_factory=list)

    @field_validator("bounds")
    @classmethod
    def _consistent(cls, bounds: list[float]) -> list[float]:
        # a field validator, so the error names world.bounds (and its line), not world
        x0, y0, x1, y1 = bounds
        if not (x0 < x1 and y0 < y1):
            raise ValueError("bounds must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax")
        if (x1 - x0) > 1000 or (y1 - y0) > 1000:
            raise ValueError("bounds larger than 1000 m x 1000 m")
        return bounds

    def outside(self, area: Area) -> bool:
        """Whether ``area`` reaches outside the bounds."""
        ax0, ay0, ax1, ay1 = area.bounds()
        x0, y0, x1, y1 = self.bounds
        eps = 1e-9
        return ax0 < x0 - eps or ay0 < y0 - eps or ax1 > x1 + eps or ay1 > y1 + eps


class MaterialParams(Strict):
    """A ground material: contact stiffness (N/m), damping (N s/m), bearing capacity (N)."""

    stiffness: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    damping: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None
    capacity: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None


class Robot(Strict):
    model: Literal["aliengo"] = "aliengo"
    start: Annotated[list[Coordinate], Field(min_length=3, max_length=3)] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0]
    )  # x (m), y (m), yaw (rad)
    speed: Annotated[float, Field(gt=0, le=2.0, allow_inf_nan=False)] = 0.4  # m/s


class Goal(Strict):
    position: Annotated[list[Coordinate], Field(min_length=2, max_length=2)]  # m
    tolerance: Annotated[float, Field(gt=0, le=5, allow_inf_nan=False)] = 0.3  # m


class PluginRef(Strict):
    """``use`` a registered name ``with`` its parameters (validated by the plugin)."""

    use: Annotated[str, Field(min_length=1, max_length=100)]
    with_: dict[str, Any] = Field(default_factory=dict, alias="with")


def _ref(name: str, **params: Any) -> Any:
    return Field(default_factory=lambda: PluginRef(use=name, with_=dict(params)))


class Plugins(Strict):
    segmenter: PluginRef = _ref("hsv")
    path_planner: PluginRef = _ref("dijkstra")
    probe_planner: PluginRef = _ref("nearest")
    force_sensor: PluginRef = _ref("sim")
    rig: PluginRef = _ref("pybullet")


Unit = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]


class Geometry(Strict):
    """Algorithm 1, line 7: T = 1 - (w1 G1/c1 + w2 G2/c2), G1 roughness (m), G2 slope (rad)."""

    w_roughness: Unit = 0.5
    w_slope: Unit = 0.5
    critical_roughness: Annotated[float, Field(gt=0, le=2, allow_inf_nan=False)] = 0.1  # m
    critical_slope: Annotated[float, Field(gt=0, le=1.5708, allow_inf_nan=False)] = 0.5  # rad
    window: Annotated[float, Field(gt=0, le=2, allow_inf_nan=False)] = 0.25  # m, side of the fit window
    #: The highest step (m) the legs take: above it a cell is untraversable (null: no step gate).
    critical_step: Annotated[float, Field(gt=0, le=2, allow_inf_nan=False)] | None = 0.045


class Terrain(Strict):
    resolution: Annotated[float, Field(ge=0.01, le=1.0, allow_inf_nan=False)] = 0.05  # m
    local_size: Annotated[float, Field(gt=0.5, le=50, allow_inf_nan=False)] = 4.0  # m
    semantic_traversability: dict[str, Unit] = Field(default_factory=lambda: {"plants": 0.8, "water": 0.3})
    geometry: Geometry = Field(default_factory=Geometry)
    lethal_below: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.2


class Probing(Strict):
    f_hard: Annotated[float, Field(gt=0, le=1000, allow_inf_nan=False)] = 100.0  # N (paper 6)
    questionable: list[Literal["plants", "water"]] = Field(default_factory=lambda: ["plants", "water"])
    reach: Annotated[list[Annotated[float, Field(gt=0, le=3, allow_inf_nan=False)]], Field(min_length=2, max_length=2)] = (
        Field(default_factory=lambda: [0.4, 0.7])
    )  # m; the reference rig presses F_hard without tipping out to about 0.7 m
    window: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] = 0.5  # s, sliding mean over the hold
    retries: Annotated[int, Field(ge=0, le=5)] = 2  # presses again after one not believed
    #: m: a press speaks for its region's cells this close to its point (farther ones stay
    #: questionable until pressed near); null: for the whole region, as in the paper
    coverage: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] | None = 2.0
    #: a press that finds lethal ground speaks, beyond its coverage, for the region's cells whose
    #: class probability is at least this, joined to it through such cells; null: every cell
    spread_confidence: Annotated[float, Field(ge=0.5, le=1, allow_inf_nan=False)] | None = 0.9
    #: m: a press whose C is neither firm (<= 0.2) nor lethal speaks only this far, as lethal,
    #: until a second press within coverage agrees with it (within 0.2); null: its whole
    #: coverage at once, with what it read
    intermediate_coverage: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] | None = 0.5

    @field_validator("reach")
    @classmethod
    def _reach(cls, reach: list[float]) -> list[float]:
        # a field validator, so the error names probing.reach (and its line), not probing
        if not reach[0] < reach[1]:
            raise ValueError("reach must be [min, max] with min < max")
        return reach


class Limits(Strict):
    sim_time: Annotated[float, Field(gt=0, le=36_000, allow_inf_nan=False)] = 300.0  # s
    rate: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] = 5.0  # Hz, tree ticks (paper)
    max_frame_age: Annotated[float, Field(gt=0, le=60, allow_inf_nan=False)] = 1.0  # s: older perception stops the base


#: The values of :class:`terraprobe.report.Outcome` (a test keeps the two equal).
Outcome = Literal["reached", "fell", "no_path", "stuck", "timeout", "aborted", "error"]
Band = Annotated[list[Annotated[float, Field(ge=0, le=1)]], Field(min_length=2, max_length=2)]


class Expect(Strict):
    """What should happen (optional): checked by the tests and ``terraprobe bench missions``."""

    outcome: Outcome | None = None
    probed: list[PatchName] = Field(default_factory=list)  # patches probed at least once
    entered: list[PatchName] = Field(default_factory=list)  # patches the robot walks on
    avoided: list[PatchName] = Field(default_factory=list)  # patches the robot never enters
    collapsibility: dict[PatchName, Band] = Field(default_factory=dict)  # patch -> [C min, C max]

    @field_validator("collapsibility")
    @classmethod
    def _bands(cls, bands: dict[str, list[float]]) -> dict[str, list[float]]:
        # an inverted band could never be met: say so instead of failing every run
        for name, (low, high) in bands.items():
            if low > high:
                raise ValueError(f"the band for {name!r} must be [min, max] with min <= max, found {[low, high]}")
        return bands


class Mission(Strict):
    """A whole mission file."""

    terraprobe: Literal[1]
    name: Name
    description: str = ""
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    world: World
    materials: dict[Material, MaterialParams] = Field(default_factory=dict)
    robot: Robot = Field(default_factory=Robot)
    goal: Goal
    plugins: Plugins = Field(default_factory=Plugins)
    terrain: Terrain = Field(default_factory=Terrain)
    probing: Probing = Field(default_factory=Probing)
    tree: str | dict[str, Any] = "default"
    limits: Limits = Field(default_factory=Limits)
    expect: Expect = Field(default_factory=Expect)

    def plugin(self, kind: str) -> PluginRef:
        """The ``plugins.<kind>`` reference."""
        return getattr(self.plugins, kind)
