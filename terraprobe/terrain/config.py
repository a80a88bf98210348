"""What the terrain mapper needs to know, in its own terms (no mission schema): the semantic
scores and questionable classes, Algorithm 1's geometric weights, the lethal threshold and the
local window. The defaults are the paper's; :func:`terraprobe.mapping.mapper_config` fills one
from a mission."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType


#: The highest step (m) the simulated AlienGo's trot walks over (docs/terrain.md, measured with
#: ``python -m terraprobe.benchmarks.step_calibration``).
CRITICAL_STEP_M: float = 0.045


#: How far (m) one press speaks for the ground around it. The paper gives a press's C to its whole
#: segmented region; but a region is a label, and two patches a few cells apart (a bush on hard
#: ground beside one over collapsible soil) join into one: a press on the first would "clear"
#: the second, and the robot would walk in. 2 m covers the generated scenes' 2 m-radius patches
#: from a press near their edge across most of their width; farther cells of the region are
#: questionable until a press near them.
PROBE_COVERAGE_M: float = 2.0

#: m: how far a press with an intermediate reading (above :data:`FIRM_BELOW`, short of lethal)
#: speaks, as lethal, until a second press within coverage agrees with it: one press near a
#: pit's rim reads half the force the hard rim gives, and the ground beyond may be the pit.
INTERMEDIATE_COVERAGE_M: float = 0.5
#: C at or below which a press reads firm ground: it speaks for its whole coverage at once.
FIRM_BELOW: float = 0.2

#: m: probe points are chosen at least this far inside their region (from a cell's centre to the
#: nearest cell outside it): its border is where the cover's edge and the ground's edge need
#: not agree, so a press there may read the neighbouring ground.
PROBE_INSET_M: float = 0.15

#: m: an intermediate reading is confirmed only by an agreeing press of which one is at least
#: this deep inside the region (or as deep as the region goes): a press a tenth of a metre inside
#: a pit's or a crust's edge reads 30-50 N off the rim, and a second one beside it agrees. The
#: follow-up press is chosen this deep. 0.25 m leaves a stand: the reference arm reaches 0.7 m,
#: and the stand keeps its 0.35 m footprint off the region.
CONFIRM_DEPTH_M: float = 0.25

#: Fused class probability at or above which a region's cell is confidently its class: a press
#: that finds lethal ground speaks, beyond its coverage, only for such cells joined to the
#: pressed ground through such cells. The segmenters' false positives that join a region at
#: its rim (a learned segmenter's halo around a bush, fading over a metre) mostly fuse below it,
#: and stay questionable for a press of their own instead of walling the robot in.
SPREAD_CONFIDENCE: float = 0.9

#: Cells (8-connected steps) around that sure ground a lethal press speaks for too: a patch's
#: edge cells are only partly covered by it, and their class probability fuses lower.
SPREAD_RIM_CELLS: int = 2

#: Cells: a press that does not find lethal ground speaks, within its coverage, only for the
#: region's ground it lies on: the cells joined to it through cells whose square of
#: 2 * NECK_CELLS + 1 cells (0.35 m) lies in the region, and the cells within
#: :data:`NECK_RIM_CELLS` of that ground. Two patches the segmenters' stray cells join (a bush
#: on hard ground beside one over a pit, 0.7 m of bare ground between) meet through such a thin
#: neck, and a press on the first would otherwise clear the second's near side.
NECK_CELLS: int = 3

#: Cells (along each axis: a square of 2 * NECK_RIM_CELLS + 1) round the ground a press lies
#: on that it speaks for too: NECK_CELLS out to its patch's edge and corners, and
#: 2 * ``regions.GAP_CELLS`` (0.2 m) beyond, the specks the cluster tolerance joins to the
#: patch. Left unprobed, one such cell 0.15 m off a grass patch's edge stopped the approach to
#: the next press, and the robot gave the grass up (soft-but-walkable, learned, seed 2).
NECK_RIM_CELLS: int = 7


@dataclass(frozen=True)
class GeometryWeights:
    """Algorithm 1, line 7: T = 1 - (w1 G1/c1 + w2 G2/c2), G1 roughness (m), G2 slope (rad),
    both over a ``window`` m square plane-fit window; and T = 0 where the step height in that
    window exceeds ``critical_step`` (m; None: no step gate, the paper's formula alone)."""

    w_roughness: float = 0.5
    w_slope: float = 0.5
    critical_roughness: float = 0.1  # m
    critical_slope: float = 0.5  # rad
    window: float = 0.25  # m
    critical_step: float | None = CRITICAL_STEP_M


@dataclass(frozen=True)
class MapperConfig:
    """The mapper's parameters: ``semantic_traversability`` (class -> T in [0, 1], paper 4.1:
    plants 0.8, water 0.3), ``questionable`` (classes whose connected cells form regions to
    probe), ``geometry``, ``lethal_below`` (T at or below it is lethal), ``local_size`` (m,
    side of the robot-centred local window) and ``probe_coverage`` (m: a press speaks for the
    region's cells within this distance of its point, :data:`PROBE_COVERAGE_M`; None: for every
    cell of the region, as the paper assigns one press to its whole segmented region) and
    ``spread_confidence`` (fused class probability: a lethal press speaks, beyond its coverage,
    for the cells at least this sure of their class joined to it through such cells,
    :data:`SPREAD_CONFIDENCE`; None: for every cell no press covers) and
    ``intermediate_coverage`` (m: how far a press whose C is neither firm, at most
    :data:`FIRM_BELOW`, nor lethal speaks, as lethal, until a second press within
    ``probe_coverage`` agrees with it, :data:`INTERMEDIATE_COVERAGE_M`; None: its whole
    coverage at once, with what it read) and ``probe_inset`` (m: probe points lie at least this
    deep inside their region, :data:`PROBE_INSET_M`) and ``confirm_depth`` (m: how deep one of two
    agreeing presses must be for them to confirm an intermediate reading, and how deep the
    follow-up press is chosen, :data:`CONFIRM_DEPTH_M`; None: any agreeing press confirms) and
    ``vegetation`` (classes whose heights are their cover's, not the ground's: left out of the
    plane fits and steps)."""

    semantic_traversability: Mapping[str, float] = field(
        default_factory=lambda: MappingProxyType({"plants": 0.8, "water": 0.3}))
    questionable: tuple[str, ...] = ("plants", "water")
    geometry: GeometryWeights = field(default_factory=GeometryWeights)
    lethal_below: float = 0.2
    local_size: float = 4.0  # m
    probe_coverage: float | None = PROBE_COVERAGE_M
    spread_confidence: float | None = SPREAD_CONFIDENCE
    intermediate_coverage: float | None = INTERMEDIATE_COVERAGE_M
    probe_inset: float = PROBE_INSET_M
    confirm_depth: float | None = CONFIRM_DEPTH_M
    vegetation: tuple[str, ...] = ("plants",)
