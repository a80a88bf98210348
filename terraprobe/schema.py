"""The mission file schema (DESIGN section 4, a contract): the core's keys, as pydantic models.

The core mission is what every rig shares: the goal, the plugins, the terrain and probing
parameters, the tree, the limits and the expectations, plus the robot's start and top speed. A
rig may own more keys: the simulated rig's ``world`` and ``materials`` (its ground truth) and the
value of ``robot.model``. It declares them as a :class:`RigSections` model, which the loader finds
through the plugin registry (``mission_sections`` on the rig's factory) and validates with the
same ``FILE:LINE`` errors; the validated sections travel with the mission
(:attr:`Mission.rig_sections`). A mission for a real robot has no such keys.

Every model forbids unknown keys and validates strictly (YAML ``"3"`` is not the number 3). The
defaults are the paper's values: 0.05 m cells, plants 0.8, water 0.3, F_hard = 100 N, 5 Hz.
Plugin ``with:`` parameters, semantic class names (the segmenter's) and inline trees are checked
afterwards against the registry (:mod:`terraprobe.loader`), because only the plugins know them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, field_validator

if TYPE_CHECKING:
    from terraprobe.diagnostics import Locator, Problem

Name = Annotated[str, Field(pattern=r"^[a-z0-9][a-z0-9-]*$", max_length=64)]
#: A name of a ground-truth region (a simulated patch): what ``expect:`` and reports refer to.
PatchName = Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_-]*$", max_length=64)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
#: m, map frame.
Coordinate = Annotated[float, Field(allow_inf_nan=False, ge=-10_000, le=10_000)]
#: (xmin, ymin, xmax, ymax), m, map frame.
Bounds = tuple[float, float, float, float]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, populate_by_name=True)


class Robot(Strict):
    """The robot: its model (which ones a rig accepts is the rig's to check), start and speed."""

    model: Annotated[str, Field(min_length=1, max_length=64)] | None = None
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
    #: class -> traversability in [0, 1] (paper 4.1); class names are the segmenter's
    semantic_traversability: dict[str, Unit] = Field(default_factory=lambda: {"plants": 0.8, "water": 0.3})
    geometry: Geometry = Field(default_factory=Geometry)
    lethal_below: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.2
    #: classes whose heights are their cover's (blade tops, leaves), not the ground's: they enter
    #: no plane fit or step, and ground lethal by its geometry beside them is not relief to the
    #: body. Water is not: its surface is flat, and a block standing in it is a wall
    vegetation: list[str] = Field(default_factory=lambda: ["plants"])


class Probing(Strict):
    f_hard: Annotated[float, Field(gt=0, le=1000, allow_inf_nan=False)] = 100.0  # N (paper 6)
    #: classes probed before they are trusted; class names are the segmenter's
    questionable: list[str] = Field(default_factory=lambda: ["plants", "water"])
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
    #: m: probe points lie at least this deep inside their region (its border is where cover and
    #: ground need not agree)
    inset: Annotated[float, Field(ge=0, le=2, allow_inf_nan=False)] = 0.15
    #: m: an intermediate reading is confirmed only by an agreeing press of which one lies at
    #: least this deep inside the region (or as deep as it goes), and the follow-up press is
    #: chosen that deep; null: any agreeing press confirms
    confirm_depth: Annotated[float, Field(gt=0, le=2, allow_inf_nan=False)] | None = 0.25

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

    @property
    def period(self) -> float:
        """One tick, s (``1 / rate``): the time every motion command spans and the rig steps."""
        return 1.0 / self.rate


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
    """A whole mission file, less the keys its rig owns (those are :attr:`rig_sections`)."""

    terraprobe: Literal[1]
    name: Name
    description: str = ""
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    robot: Robot = Field(default_factory=Robot)
    goal: Goal
    plugins: Plugins = Field(default_factory=Plugins)
    terrain: Terrain = Field(default_factory=Terrain)
    probing: Probing = Field(default_factory=Probing)
    tree: str | dict[str, Any] = "default"
    limits: Limits = Field(default_factory=Limits)
    expect: Expect = Field(default_factory=Expect)

    _rig_sections: "RigSections | None" = PrivateAttr(default=None)

    def plugin(self, kind: str) -> PluginRef:
        """The ``plugins.<kind>`` reference."""
        return getattr(self.plugins, kind)

    @property
    def rig_sections(self) -> "RigSections | None":
        """The rig's own keys, validated by the rig's model; None for a rig that owns none."""
        return self._rig_sections

    def attach_rig_sections(self, sections: "RigSections | None") -> "Mission":
        """Set :attr:`rig_sections` (the loader does, once the rig's model has validated them);
        returns the mission itself."""
        self._rig_sections = sections
        return self

    def map_bounds(self) -> Bounds | None:
        """The extent (xmin, ymin, xmax, ymax; m) beyond which the rig knows nothing exists,
        for the terrain map; None (a real robot): the map grows with what is seen."""
        return None if self._rig_sections is None else self._rig_sections.map_bounds()

    def patch_names(self) -> list[str]:
        """The ground-truth region names the rig declares (``expect:`` refers to them)."""
        return [] if self._rig_sections is None else list(self._rig_sections.patch_names())


class RigSections(BaseModel):
    """Base of a rig's own mission keys (plugin API): subclass it with one field per key.

    The model is validated against the whole mission mapping and ignores the keys it does not
    declare. A field the core does not have (the simulated rig's ``world``, ``materials``) is a
    top-level key the rig owns: the core leaves it to this model. A field the core has too
    (``robot``) reads that mapping as well, to check what the core leaves open (``robot.model``).
    A rig's factory names its model as ``mission_sections`` (see
    :func:`terraprobe.components.rig_sections`).
    """

    model_config = ConfigDict(extra="ignore", strict=True, populate_by_name=True)

    @classmethod
    def owned_keys(cls) -> tuple[str, ...]:
        """The top-level keys this rig owns: its fields that are not the core's."""
        core = {f.alias or n for n, f in Mission.model_fields.items()}
        return tuple(k for k in (f.alias or n for n, f in cls.model_fields.items()) if k not in core)

    def map_bounds(self) -> Bounds | None:
        """The map's extent (xmin, ymin, xmax, ymax; m), or None: it grows with what is seen."""
        return None

    def patch_names(self) -> list[str]:
        """Names of the ground-truth regions reports and ``expect:`` may refer to."""
        return []

    def problems(self, mission: Mission, locator: "Locator") -> list["Problem"]:
        """Checks across this rig's keys and the core's (an area inside the world, the start
        inside its bounds), located by ``locator``; empty when there are none."""
        return []
