"""The simulated rig's mission keys: ``world`` (ground truth: bounds, ground, patches, relief),
``materials`` (overrides of the ground materials) and the value of ``robot.model``.

They are written at the top of a mission file, beside the core's keys, but they are the pybullet
rig's: its factory names :class:`SimSections` as its ``mission_sections``, and the loader
validates them through the plugin registry with the same ``FILE:LINE: key.path`` errors as the
core's (DESIGN section 4). A mission for a real robot has none of them.

Code that needs the simulated world reads it typed from here: :func:`sim_world` and
:func:`sim_sections` of a loaded mission, or :func:`sim_mission` to build one from a mapping.
Imports no pybullet.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from terraprobe.schema import Bounds, Coordinate, Mission, PatchName, RigSections, Strict

if TYPE_CHECKING:
    from terraprobe.diagnostics import Locator, Problem

#: What a probe finds (ground truth): DESIGN section 4.
Material = Literal["hard", "soft", "collapsible", "pit"]
#: What the camera sees on a patch: the rig renders these covers (and labels them for the oracle).
Cover = Literal["none", "plants", "water"]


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

    def depth_inside(self, x: float, y: float) -> float:
        """m from the point (x, y) (m) to the area's border: positive inside, 0 on it, the
        distance negated outside."""
        if self.box is not None:
            x0, y0, x1, y1 = self.box
            inner = min(x - x0, x1 - x, y - y0, y1 - y)
            if inner >= 0:
                return float(inner)
            dx, dy = max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)
            return -float(np.hypot(dx, dy))
        if self.circle is not None:
            cx, cy, r = self.circle
            return float(r - np.hypot(x - cx, y - cy))
        pts = np.asarray(self.polygon, dtype=float)
        a, b = pts, np.roll(pts, -1, axis=0)
        ab = b - a
        t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / np.maximum((ab ** 2).sum(1), 1e-300), 0, 1)
        d = float(np.hypot(a[:, 0] + t * ab[:, 0] - x, a[:, 1] + t * ab[:, 1] - y).min())
        return d if bool(self.contains(x, y)) else -d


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


class SimRobot(BaseModel):
    """What the rig reads of ``robot``: the model it simulates (the core checks the rest)."""

    model_config = ConfigDict(extra="ignore", strict=True)

    model: Literal["aliengo"] = "aliengo"


class SimSections(RigSections):
    """The pybullet rig's mission keys (module docstring)."""

    world: World
    materials: dict[Material, MaterialParams] = Field(default_factory=dict)
    robot: SimRobot = Field(default_factory=SimRobot)

    def map_bounds(self) -> Bounds:
        """The world's bounds (m): nothing exists beyond them in simulation."""
        x0, y0, x1, y1 = self.world.bounds
        return (x0, y0, x1, y1)

    def patch_names(self) -> list[str]:
        """The patch names, in file order, each once."""
        return list(dict.fromkeys(p.name for p in self.world.patches))

    def problems(self, mission: Mission, locator: "Locator") -> list["Problem"]:
        """Unique patch names; every patch and relief area, the start and the goal inside the bounds."""
        problems: list[Problem] = []
        world = self.world
        seen: dict[str, int] = {}
        for i, patch in enumerate(world.patches):
            if patch.name in seen:
                problems.append(locator.problem(("world", "patches", i, "name"), f"duplicate patch name {patch.name!r} (first at world.patches[{seen[patch.name]}])"))
            seen.setdefault(patch.name, i)
            if world.outside(patch.area):
                problems.append(locator.problem(("world", "patches", i, "area"), f"expected an area inside the bounds {world.bounds}, found one spanning {list(patch.area.bounds())}"))
        for i, relief in enumerate(world.relief):
            if world.outside(relief.area):
                problems.append(locator.problem(("world", "relief", i, "area"), f"expected an area inside the bounds {world.bounds}, found one spanning {list(relief.area.bounds())}"))
        x0, y0, x1, y1 = world.bounds
        sx, sy = mission.robot.start[:2]
        if not (x0 <= sx <= x1 and y0 <= sy <= y1):
            problems.append(locator.problem(("robot", "start"), f"expected a start inside the bounds {world.bounds}, found {mission.robot.start[:2]}"))
        gx, gy = mission.goal.position
        if not (x0 <= gx <= x1 and y0 <= gy <= y1):
            problems.append(locator.problem(("goal", "position"), f"expected a goal inside the bounds {world.bounds}, found {mission.goal.position}"))
        return problems


def sim_sections(mission: Mission) -> SimSections:
    """The simulated rig's keys of a mission loaded for it (or built by :func:`sim_mission`)."""
    sections = mission.rig_sections
    if not isinstance(sections, SimSections):
        raise ValueError(
            f"mission {mission.name!r} has no simulated world: load it for the pybullet rig "
            "(plugins.rig: pybullet, the default) or build it with terraprobe.sim.mission_schema.sim_mission")
    return sections


def sim_world(mission: Mission) -> World:
    """The mission's simulated world (``world:``), typed."""
    return sim_sections(mission).world


def sim_mission(doc: Mapping[str, Any], *, strict: bool = True) -> Mission:
    """A mission for the simulated rig from a mapping in mission-file syntax, core and rig keys
    validated and checked across (raises :class:`terraprobe.errors.MissionError`, or pydantic's
    ``ValidationError`` for a malformed key); for code that builds missions (tests,
    benchmarks, training scenes). Files go through :func:`terraprobe.loader.load_mission`."""
    from terraprobe.diagnostics import Locator
    from terraprobe.errors import MissionError

    owned = SimSections.owned_keys()
    mission = Mission.model_validate({k: v for k, v in doc.items() if k not in owned}, strict=strict)
    sections = SimSections.model_validate(dict(doc), strict=strict)
    problems = sections.problems(mission, Locator(f"mission {mission.name!r}"))
    if problems:
        raise MissionError(problems)
    return mission.attach_rig_sections(sections)
