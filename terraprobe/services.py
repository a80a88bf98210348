"""The live components of one mission run, shared by the behaviours.

Behaviours stay thin: they read and write the blackboard and call these services. Every call into
a plugin goes through :meth:`MissionServices.call`, the one place where a plugin that raises,
returns NaN or hangs is named and turned into an ``aborted`` mission.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import ndimage

from terraprobe.calls import CallThread
from terraprobe.errors import PlanningError
from terraprobe.navigation import disk_offsets, footprint_cells
from terraprobe.rig import ArmPhase, Rig
from terraprobe.schema import Mission
from terraprobe.terrain.costmap import Costmap
from terraprobe.terrain.grid import GridGeometry, regrid_array

#: Extra clearance (m) the planner keeps from lethal cells beyond the footprint, so that the
#: few centimetres by which the gait strays from the path never put a foot on them.
PLANNING_MARGIN = 0.1

#: Ground found blind is marked this far (m) beyond the footprint: the point the follower finds
#: blocked wanders by a few centimetres from tick to tick, and so do the cells it is blocked by.
BLIND_MARGIN = 0.05

#: Ground known at the start beyond the footprint (m): the robot starts where it was placed, and
#: the camera, looking ahead, cannot see the first half metre in front of its feet.
START_CLEARANCE = 0.5

#: Ticks the robot may wait in front of ground its camera does not see before it plans around it.
UNSEEN_PATIENCE_TICKS = 10
#: Blocked footprints this close together (m) are one place the robot waits at.
UNSEEN_SAME_PLACE_M = 0.15

#: Bit flags of :meth:`MissionServices.safety_layer`: what a footprint cell may not be.
UNSEEN, LETHAL, AVOIDED, UNPROBED = 1, 2, 4, 8
#: m: a give-up near a point avoids the unprobed cells this close to it: the arm's reach (0.7 m)
#: and the footprint (0.3 m), the ground a stand near there would have pressed.
GIVE_UP_RADIUS = 1.0

#: A plugin call that takes longer than this is considered hung (s, wall clock: a hang is a
#: property of the computer, not of the mission).
PLUGIN_CALL_TIMEOUT_S = 30.0


class PluginCallError(Exception):
    """A plugin call raised, hung or returned an unusable value; the message names it."""


class HazardKind(enum.Enum):
    """What makes a footprint unsafe (DESIGN section 3), in the order they are reported."""

    OUTSIDE_MAP = "outside the map"
    UNSEEN = "unobserved ground"
    LETHAL = "lethal ground"
    AVOIDED = "avoided region"
    UNPROBED = "questionable region not probed"


class Hazard(str):
    """Why a footprint is unsafe: the text a person reads (``"avoided region 3 (could not be
    probed)"``) and, in :attr:`kind`, what code decides on; code never parses the text."""

    kind: HazardKind

    def __new__(cls, kind: HazardKind, text: str | None = None) -> "Hazard":
        hazard = super().__new__(cls, kind.value if text is None else text)
        hazard.kind = kind
        return hazard


@dataclass
class SafetyPolicy:
    """What the footprint may enter. Unknown and lethal are never allowed; questionable ground
    (a questionable class whose collapsibility is unknown) only when the tree trusts vision. The
    runner sets it once, from the tree (``terraprobe.runner.tree_safety_policy``)."""

    allow_questionable: bool = False


@dataclass
class MissionServices:
    """Everything the behaviours call during a run."""

    mission: Mission
    rig: Rig
    mapper: Any  # terraprobe.terrain.TerrainMapper
    segmenter: Any
    path_planner: Any
    probe_planner: Any
    force_sensor: Any
    recorder: Any = None
    #: m: the disk the feet cover (lethal cells are inflated by it, every step is tested with it);
    #: None: the rig's ``footprint.radius``, its one owner.
    footprint_radius: float | None = None
    policy: SafetyPolicy = field(default_factory=SafetyPolicy)
    abort_reason: str | None = None
    no_path_reason: str | None = None
    #: Why the mission is stuck (no progress, recoveries exhausted): the runner ends ``stuck``.
    stuck_reason: str | None = None
    #: Map-frame positions (m) of the base after each tick it walked (arm stowed, odometry
    #: trusted), oldest first: ground the legs carried the robot over, the way to back up along.
    #: Ticks with the arm out are left out: the trunk leans over planted feet to probe.
    trail: list[tuple[float, float]] = field(default_factory=list)
    avoid_regions: dict[int, str] = field(default_factory=dict)  # region id -> why
    events: list[tuple[float, str]] = field(default_factory=list)
    probes: list[dict] = field(default_factory=list)
    #: Mission time (s) of the capture of the newest frame integrated into the maps (None:
    #: none yet). The runner stops the base while it is older than ``limits.max_frame_age``.
    last_frame_stamp: float | None = None
    #: Why the newest frames were not integrated (missing, frozen, no depth), or None.
    perception_problem: str | None = None
    #: Set by the runner after an odometry jump until a frame captured since arrives: no ground
    #: counts as stood on meanwhile (the pose may be wrong).
    odometry_suspect: bool = False
    stood_on: np.ndarray | None = None  # cells the legs have carried the robot on
    blind: np.ndarray | None = None  # unobserved cells the camera failed to see from close by
    #: The cells each avoided region held when the tree gave up on it (see :meth:`avoided_mask`).
    avoided: np.ndarray | None = None
    #: Where a footprint was last blocked by unobserved ground (m; None: never): what a
    #: recovery turns the camera to.
    unseen_at: np.ndarray | None = None
    #: Where the footprint was last blocked by unobserved ground (m) and for how many ticks
    _unseen: tuple[np.ndarray, int] | None = None
    call_timeout_s: float = PLUGIN_CALL_TIMEOUT_S
    work_time_s: float = 0.0  # wall time spent in plugin calls and map updates (for benchmarks)
    #: Counts the map changes a path must answer at once (probe results, avoided regions, ground
    #: found blind); new frames do not count (the planner replans for them on its own period).
    revision: int = 0
    #: Counts every change of what the behaviours derive from the maps (costmap, safety layer):
    #: a result computed at one version and robot state holds until either changes.
    version: int = 0
    _costmap: Costmap | None = None
    _safety: tuple[np.ndarray, int] | None = None  # padded safety layer, rim (cells)
    _geometry: GridGeometry | None = None  # the map geometry stood_on and blind cover
    _worker: CallThread = field(default_factory=lambda: CallThread("terraprobe-plugin-call"))

    def __post_init__(self) -> None:
        if self.footprint_radius is None:
            self.footprint_radius = float(self.rig.footprint.radius)
        self._geometry = self.mapper.map.geometry
        self.stood_on = np.zeros(self._geometry.shape, dtype=bool)
        self.blind = np.zeros(self._geometry.shape, dtype=bool)
        self.avoided = np.zeros(self._geometry.shape, dtype=bool)
        self.mark_stood_on(self.footprint_radius + START_CLEARANCE)

    def _follow_map(self) -> None:
        """A growing map moved its window (the geometry changed): move ``stood_on``, ``blind``
        and ``avoided`` with it, cell values at the same world positions (cells that left the
        window are forgotten: ground stood on there is observed too, and ground found blind is
        found again), and forget what was derived from the old window."""
        geo = self.mapper.map.geometry
        if geo == self._geometry:
            return
        self.stood_on = regrid_array(self.stood_on, self._geometry, geo, False)
        self.blind = regrid_array(self.blind, self._geometry, geo, False)
        self.avoided = regrid_array(self.avoided, self._geometry, geo, False)
        self._geometry = geo
        self._costmap = None
        self._safety = None
        self.version += 1

    # --- clock and events ------------------------------------------------------------------
    def now(self) -> float:
        """Mission clock (s)."""
        return self.rig.time

    def event(self, text: str) -> None:
        self.events.append((self.now(), text))
        if self.recorder is not None:
            self.recorder.log_event(text)

    def abort(self, reason: str) -> None:
        """Stop the robot and end the mission as ``aborted`` (the first reason wins)."""
        if self.abort_reason is None:
            self.abort_reason = reason
            self.event(f"abort: {reason}")
        try:  # bounded: the rig may be what hung; the runner stops it again at the end
            self.call("rig stop", self.rig.stop)
        except PluginCallError as exc:
            self.event(f"{exc}")

    # --- plugin calls ----------------------------------------------------------------------
    def call(self, label: str, fn: Callable[..., Any], *args: Any) -> Any:
        """Run a plugin call; raise PluginCallError naming ``label`` if it raises or hangs.

        Typed planning errors (NoPathError, NoProbePointError) pass through: they are outcomes.
        """
        started = time.perf_counter()
        try:
            return self._worker.run(fn, args, self.call_timeout_s)
        except PlanningError:
            raise
        except TimeoutError as exc:
            raise PluginCallError(f"{label} hung: {exc}") from None
        except Exception as exc:
            raise PluginCallError(f"{label} raised {type(exc).__name__}: {exc}") from exc
        finally:
            self.work_time_s += time.perf_counter() - started

    def timed(self, fn: Callable[..., Any], *args: Any) -> Any:
        """Run core work (map updates) and count its wall time in ``work_time_s``."""
        started = time.perf_counter()
        try:
            return fn(*args)
        finally:
            self.work_time_s += time.perf_counter() - started

    # --- maps --------------------------------------------------------------------------------
    def invalidate(self) -> None:
        """Forget the cached costmap and safety layer (after the maps, the cells stood on or
        the avoided regions changed)."""
        self._follow_map()
        self._costmap = None
        self._safety = None
        self.version += 1

    def revise(self) -> None:
        """The map changed in a way the current path must answer at once (see ``revision``)."""
        self.revision += 1
        self.invalidate()

    def avoid_region(self, region_id: int, why: str, near: tuple[float, float] | None = None) -> None:
        """Make region ``region_id`` lethal for planning and unsafe for the footprint
        (:meth:`avoided_mask` says which cells that covers as the regions change): its cells
        no press speaks for; with ``near`` (m), only those within :data:`GIVE_UP_RADIUS` of it
        (a try that failed there speaks for the ground a stand near there would have reached)."""
        self._follow_map()
        self.avoid_regions[region_id] = why
        if region_id in self.mapper.regions:
            cells = self.mapper.unprobed_cells(region_id)  # the cells the give-up is about
            reach = GIVE_UP_RADIUS
            if near is not None and self.mission.probing.coverage is not None and len(cells):
                d = self.mapper.map.geometry.cell_to_world(cells) - np.asarray(near, dtype=np.float64)
                cells = cells[np.einsum("ij,ij->i", d, d) <= reach * reach]
            if len(cells) == 0:  # a region a press spoke for everywhere: all of it
                cells = self.mapper.regions.cell_indices(region_id)
            self.avoided[cells[:, 0], cells[:, 1]] = True
        self.revise()

    def avoided_mask(self) -> np.ndarray:
        """Boolean grid of the questionable cells to avoid because the tree gave up on their
        region: the cells no press spoke for when it gave up; and, while no press has spoken
        for any of the region (or one spoke for all of it), every cell it grows to (the give-up
        stands for ground still unknown). Cells of a partly pressed region seen later are left
        to ``detect-questionable``: a press may reach them from a stand the first try had not.
        A press speaks for its own ground, not for cells nobody could probe: an unreachable speck
        that joins a probed bush does not make the ground the bush's press cleared lethal."""
        region = self.mapper.map["region"]
        regions = self.mapper.regions
        ids = [r for r in {regions.resolve(r) for r in self.avoid_regions} if r is not None]
        whole = [r for r in ids if regions.region(r).collapsibility is None or None in regions.region(r).probes]
        mask = self.avoided & (region > 0)
        if whole:
            mask |= np.isin(region, whole)
        return mask

    def apply_probe(self, region_id: int, collapsibility: float, at: tuple[float, float] | None = None) -> None:
        """Fuse a press's collapsibility into region ``region_id`` of the map (paper Alg. 1): into
        its cells near the press point ``at`` (m), or all of them with None
        (:meth:`TerrainMapper.apply_probe`)."""
        self.timed(self.mapper.apply_probe, region_id, collapsibility, at)
        self.revise()

    def costmap(self) -> Costmap:
        """The mapper's costmap, with regions the robot must avoid made lethal (cached)."""
        self._follow_map()
        if self._costmap is None:
            self._costmap = self.timed(self._compute_costmap)
        return self._costmap

    def _compute_costmap(self) -> Costmap:
        """The mapper's costmap inflated by the footprint plus the planning margin, with cells
        the camera failed to see from close by and avoided regions made lethal."""
        cm = self.mapper.costmap(self.footprint_radius + PLANNING_MARGIN)
        blind = self.blind & ~self.mapper.observed
        if blind.any():
            # inflated like every lethal cell (footprint plus planning margin): a plan that grazes
            # ground found blind is one the step check refuses, and the robot would stand before it
            blind = ndimage.binary_dilation(blind, structure=self._disk(self.footprint_radius + PLANNING_MARGIN))
            cm = cm.copy()  # the mapper's costmap is live: never write into it
            cm.cost[blind] = np.inf
            cm.lethal |= blind
        if self.avoid_regions:
            cm = cm.copy()
            avoid = self.avoided_mask()
            # inflated like every lethal cell: a plan that grazes an avoided region is one the
            # footprint check refuses, and the robot would stand before it
            avoid = ndimage.binary_dilation(avoid, structure=self._disk(self.footprint_radius + PLANNING_MARGIN))
            cm.cost[avoid] = np.inf
            cm.lethal |= avoid
        return cm

    def _disk(self, radius: float | None = None) -> np.ndarray:
        """Boolean structuring element of a disk of ``radius`` m (default the footprint's)."""
        offsets = disk_offsets(self.footprint_radius if radius is None else radius, self.mapper.map.geometry.resolution)
        n = int(np.abs(offsets).max())
        disk = np.zeros((2 * n + 1, 2 * n + 1), dtype=bool)
        disk[offsets[:, 0] + n, offsets[:, 1] + n] = True
        return disk

    def note_unseen(self, xy: np.ndarray) -> None:
        """The footprint at ``xy`` (m) is blocked by unobserved ground. After
        ``UNSEEN_PATIENCE_TICKS`` such ticks within :data:`UNSEEN_SAME_PLACE_M` of the first,
        the unobserved cells under those footprints (widened by :data:`BLIND_MARGIN`) count as
        lethal for planning until the camera sees them (unknown is never safe, and waiting will
        not reveal them). The place is compared in metres, not cells: the point the follower
        finds blocked wanders by a few centimetres from tick to tick."""
        self._follow_map()
        xy = np.asarray(xy, dtype=np.float64).reshape(2)
        self.unseen_at = self._unseen_centre(xy)
        if self._unseen is not None and float(np.linalg.norm(xy - self._unseen[0])) <= UNSEEN_SAME_PLACE_M:
            first, ticks = self._unseen[0], self._unseen[1] + 1
        else:
            first, ticks = xy, 1
        self._unseen = (first, ticks)
        if ticks >= UNSEEN_PATIENCE_TICKS:
            geo = self.mapper.map.geometry
            for at in (first, xy):
                cells = footprint_cells(geo, at, self.footprint_radius + BLIND_MARGIN)
                unseen = ~(self.mapper.observed[cells[:, 0], cells[:, 1]] | self.stood_on[cells[:, 0], cells[:, 1]])
                self.blind[cells[unseen, 0], cells[unseen, 1]] = True
            self._unseen = None
            self.revise()
            self.event(f"ground near ({xy[0]:.2f}, {xy[1]:.2f}) stays unseen: planning around it")

    def _unseen_centre(self, xy: np.ndarray) -> np.ndarray:
        """The centre (m) of the unobserved cells under the footprint at ``xy`` (m), or ``xy``
        when it holds none."""
        geo = self.mapper.map.geometry
        cells = footprint_cells(geo, xy, self.footprint_radius)
        unseen = cells[~(self.mapper.observed[cells[:, 0], cells[:, 1]] | self.stood_on[cells[:, 0], cells[:, 1]])]
        if len(unseen) == 0:
            return xy.copy()
        return np.asarray(geo.origin) + (unseen.mean(axis=0) + 0.5) * geo.resolution

    def mark_stood_on(self, radius: float | None = None) -> None:
        """Cells under the feet (within ``radius`` m, default the footprint) are known ground:
        the legs carry the robot there."""
        self._follow_map()
        if self.odometry_suspect or self.rig.arm_status().phase != ArmPhase.STOWED:
            return  # a pose not to be trusted, or the trunk leaning over planted feet to probe
        state = self.rig.state()
        cells = footprint_cells(self.mapper.map.geometry, state.pose.xy, radius or self.footprint_radius)
        if not self.stood_on[cells[:, 0], cells[:, 1]].all():
            self.stood_on[cells[:, 0], cells[:, 1]] = True
            self._safety = None
            self.version += 1

    def safety_layer(self) -> np.ndarray:
        """Per-cell uint8 flags of what a footprint must not touch (cached until
        :meth:`invalidate`): ``UNSEEN`` (neither observed nor stood on, unless a single-cell gap
        whose four neighbours are seen: a leaf that hides one 5 cm cell hides no hole a foot
        could drop into), ``LETHAL`` (traversability at or below ``terrain.lethal_below``),
        ``AVOIDED`` (a region the tree gave up on), ``UNPROBED`` (a questionable region of
        unknown collapsibility, not avoided). Cells stood on hold no flag: the legs carried the
        robot there, so the ground bears it whatever the map reads now. Derived from the map
        once per map update, so every footprint test afterwards is one gather (counted as map
        work)."""
        padded, n = self._padded_safety()
        return padded[n:-n, n:-n]

    def _padded_safety(self) -> tuple[np.ndarray, int]:
        """The safety layer with a rim of footprint radius (cells) of zeros, and that rim."""
        self._follow_map()
        if self._safety is None:
            self._safety = self.timed(self._compute_safety)
        return self._safety

    def _compute_safety(self) -> tuple[np.ndarray, int]:
        grid = self.mapper.map
        seen = self.mapper.observed | self.stood_on
        padded = np.pad(seen, 1)  # beyond the map counts as unseen: no gap there is isolated
        isolated = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
        flags = (~seen & ~isolated).astype(np.uint8) * UNSEEN
        flags[grid["traversability"] <= self.mission.terrain.lethal_below] |= LETHAL
        if self.mapper.regions.ids():
            flags[(grid["region"] > 0) & ~self.mapper.probed_cells()] |= UNPROBED
        if self.avoid_regions:
            avoid = self.avoided_mask()
            flags[avoid] = (flags[avoid] & ~np.uint8(UNPROBED)) | AVOIDED
        # ground the legs have carried the robot over bears it, whatever the map reads there
        # now (a press's reach, a halo or an avoided speck spread over it): walking off it is safe
        flags[self.stood_on] = 0
        rim = int(np.abs(disk_offsets(self.footprint_radius, grid.geometry.resolution)).max()) + 1
        return np.pad(flags, rim), rim

    def path_problem(self, points: np.ndarray) -> tuple[int, Hazard] | None:
        """The first of (N, 2) footprint centres ``points`` (m) that would be unsafe, as
        (index, why), or None when all are safe.

        Never an unobserved cell, a lethal cell, an avoided region, or (unless the policy trusts
        vision) a cell of a questionable region no press spoke for (DESIGN section 3). Cells
        beyond the map's edge are not tested; a footprint wholly outside is ``outside the map``.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0:
            return None
        padded, rim = self._padded_safety()  # first: it follows a moved map
        geo = self.mapper.map.geometry
        offsets = disk_offsets(self.footprint_radius, geo.resolution)
        forbidden = np.full(len(offsets), UNSEEN | LETHAL | AVOIDED | (0 if self.policy.allow_questionable else UNPROBED),
                            dtype=np.uint8)
        centre = np.floor((pts - geo.origin) / geo.resolution).astype(np.intp)
        nx, ny = geo.shape
        # the footprints of centres on the map stay within the zero rim: one gather, no clipping
        on_map = (centre >= 0).all(axis=1) & (centre[:, 0] < nx) & (centre[:, 1] < ny)
        i = centre[:, 0, None] + offsets[None, :, 0]
        j = centre[:, 1, None] + offsets[None, :, 1]
        if on_map.all():
            flags = padded[i + rim, j + rim] & forbidden
            inside = None
        else:
            inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
            flags = padded[np.clip(i, 0, nx - 1) + rim, np.clip(j, 0, ny - 1) + rim] & forbidden
            flags[~inside] = 0
        bad = flags.any(axis=1)
        if inside is not None:
            bad |= ~inside.any(axis=1)
        if not bad.any():
            return None
        k = int(np.argmax(bad))
        f = flags[k]
        if inside is not None and not inside[k].any():
            return k, Hazard(HazardKind.OUTSIDE_MAP)
        if np.any(f & UNSEEN):
            return k, Hazard(HazardKind.UNSEEN)
        if np.any(f & LETHAL):
            return k, Hazard(HazardKind.LETHAL)
        # the flags left are AVOIDED or UNPROBED, on region cells: name the lowest id
        avoided = (f & AVOIDED) > 0
        hit = avoided if avoided.any() else f > 0
        ii, jj = np.clip(i[k][hit], 0, nx - 1), np.clip(j[k][hit], 0, ny - 1)
        rid = int(self.mapper.map["region"][ii, jj].min())
        if avoided.any():
            regions = self.mapper.regions
            why = {regions.resolve(r): w for r, w in self.avoid_regions.items()}.get(rid, "could not be probed")
            return k, Hazard(HazardKind.AVOIDED, f"avoided region {rid} ({why})")
        return k, Hazard(HazardKind.UNPROBED, f"questionable region {rid} not probed")

    def lethal_under(self, points: np.ndarray) -> np.ndarray:
        """Per (N, 2) footprint centre ``points`` (m): whether the footprint there holds a
        lethal cell or a cell of an avoided region (bool, N)."""
        flags = self.safety_layer()
        geo = self.mapper.map.geometry
        out = np.zeros(len(points), dtype=bool)
        for k, xy in enumerate(np.asarray(points, dtype=np.float64).reshape(-1, 2)):
            cells = footprint_cells(geo, xy, self.footprint_radius)
            out[k] = bool(np.any(flags[cells[:, 0], cells[:, 1]] & (LETHAL | AVOIDED)))
        return out

    def footprint_problem(self, xy: np.ndarray) -> Hazard | None:
        """Why the footprint at ``xy`` (m) would be unsafe, or None when it is safe
        (see :meth:`path_problem`)."""
        found = self.path_problem(np.asarray(xy, dtype=np.float64).reshape(1, 2))
        return None if found is None else found[1]


def finite_or_raise(label: str, value: float) -> float:
    """``value`` if finite, else a PluginCallError naming ``label``."""
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PluginCallError(f"{label} returned a non-finite value: {value!r}")
    return float(value)
