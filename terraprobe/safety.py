"""What the robot's footprint may touch (DESIGN section 3): the safety monitor.

Unknown is never safe. The footprint never covers a cell that is neither observed nor stood on,
a lethal cell, a region the tree gave up on, or (unless the mission's tree trusts vision) a
questionable region no press spoke for. Nothing but the feet touches the world: no step, and no
turn on the spot, sweeps the body's box (the rig's :class:`~terraprobe.rig.Footprint`) over
relief. The runner owns one :class:`SafetyMonitor` per mission and sets its
:class:`SafetyPolicy` once, from the tree; followers consult it before each step, and the runner
records every step it would have refused as a safety violation.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from terraprobe.map_view import MapView
from terraprobe.mission_log import MissionLog
from terraprobe.navigation import box_offsets, disk_offsets, footprint_cells
from terraprobe.rig import ArmPhase, Rig
from terraprobe.types import Pose2D

#: Bit flags of :meth:`SafetyMonitor.safety_layer`: what a footprint cell may not be (the
#: first four: under the feet's disk; ``RELIEF``: under the body's box).
UNSEEN, LETHAL, AVOIDED, UNPROBED, RELIEF = 1, 2, 4, 8, 16

#: Cells about vegetation (``terrain.vegetation`` evidence) whose geometric lethality is the
#: cover's, not relief: blade tops with too little class evidence to be left out of the plane
#: fits read as steep there (0.2 m).
FRINGE_CELLS = 4

#: rad: a turn is tested for the body's sweep at least this often along its arc (0.05 m at a
#: corner 0.5 m out, one cell).
SWEEP_STEP_RAD = 0.1

#: m: how much deeper a step may bring the body's box over a relief cell's centre before it is
#: held to push the body on into relief (:meth:`SafetyMonitor.body_problem`): rounding only.
DEEPER_M = 1e-4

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


class HazardKind(enum.Enum):
    """What makes a footprint unsafe, in the order they are reported."""

    OUTSIDE_MAP = "outside the map"
    UNSEEN = "unobserved ground"
    LETHAL = "lethal ground"
    AVOIDED = "avoided region"
    UNPROBED = "questionable region not probed"
    RELIEF = "relief in the body's sweep"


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


class SafetyMonitor:
    """Tests footprints against the maps: which cells a footprint must not touch (the safety
    layer), whether a step is safe, and the bookkeeping of ground stood on and ground unseen.

    ``maps`` is the mission's :class:`MapView` (its ``stood_on`` overlay is written here);
    ``rig`` gives the base's pose and the arm's phase; ``log`` records what the monitor decides;
    ``lethal_below`` is ``terrain.lethal_below`` (traversability at or below it is lethal)."""

    def __init__(self, maps: MapView, rig: Rig, log: MissionLog, lethal_below: float,
                 policy: SafetyPolicy | None = None) -> None:
        self.maps = maps
        self.rig = rig
        self.log = log
        self.lethal_below = lethal_below
        self.policy = policy if policy is not None else SafetyPolicy()
        #: Set by the runner after an odometry jump until a frame captured since arrives: no
        #: ground counts as stood on meanwhile (the pose may be wrong).
        self.odometry_suspect = False
        #: Map-frame positions (m) of the base after each tick it walked (arm stowed, odometry
        #: trusted), oldest first: ground the legs carried the robot over, the way to back up
        #: along. Ticks with the arm out are left out: the trunk leans over planted feet to probe.
        self.trail: list[tuple[float, float]] = []
        #: Where a footprint was last blocked by unobserved ground (m; None: never): what a
        #: recovery turns the camera to.
        self.unseen_at: np.ndarray | None = None
        self._unseen: tuple[np.ndarray, int] | None = None  # first blocked place (m), ticks there
        self._safety: tuple[int, np.ndarray, int] | None = None  # version, padded layer, rim (cells)
        self._refused_at: np.ndarray | None = None  # where a step was last refused for the body (m)
        self.mark_stood_on(maps.footprint_radius + START_CLEARANCE)

    @property
    def footprint_radius(self) -> float:
        """m, the footprint disk every test uses (the rig's)."""
        return self.maps.footprint_radius

    def mark_stood_on(self, radius: float | None = None) -> None:
        """Cells under the feet (within ``radius`` m, default the footprint) are known ground:
        the legs carry the robot there. Not those the map holds lethal as the footprint comes
        over them: the feet stand inside the disk, not on all of it, and a disk whose rim came
        onto lethal ground (the map turned it so as the robot arrived) would otherwise clear it
        (batch 31415, s002: the cells of a pit's corner, and the robot backed out over them)."""
        maps = self.maps
        maps.follow()
        if self.odometry_suspect or self.rig.arm_status().phase != ArmPhase.STOWED:
            return  # a pose not to be trusted, or the trunk leaning over planted feet to probe
        state = self.rig.state()
        cells = footprint_cells(maps.geometry, state.pose.xy, radius or self.footprint_radius)
        with np.errstate(invalid="ignore"):
            lethal = maps.mapper.map["traversability"][cells[:, 0], cells[:, 1]] <= self.lethal_below
        cells = cells[~lethal]
        if not maps.stood_on[cells[:, 0], cells[:, 1]].all():
            maps.stood_on[cells[:, 0], cells[:, 1]] = True
            maps.touch()

    def safety_layer(self) -> np.ndarray:
        """Per-cell uint8 flags of what a footprint must not touch (cached until the maps'
        ``version`` moves): ``UNSEEN`` (neither observed nor stood on, unless a single-cell gap
        whose four neighbours are seen: a leaf that hides one 5 cm cell hides no hole a foot
        could drop into), ``LETHAL`` (traversability at or below ``lethal_below``), ``AVOIDED`` (a
        region the tree gave up on), ``UNPROBED`` (a questionable region of unknown
        collapsibility, not avoided), ``RELIEF`` (what the body must not touch: a lethal cell that
        is lethal by its geometry, not by a press, and lies more than ``FRINGE_CELLS`` from
        any vegetation: a block standing in water is relief). Cells stood on hold no
        flag: the legs carried the robot there, so the ground bears it whatever the map reads
        now. Derived from the map once per map update, so every footprint test afterwards is one
        gather (counted as map work)."""
        padded, n = self._padded_safety()
        return padded[n:-n, n:-n]

    def _padded_safety(self) -> tuple[np.ndarray, int]:
        """The safety layer with a rim of zeros as wide as the body's sweep (cells), and that rim."""
        self.maps.follow()
        if self._safety is None or self._safety[0] != self.maps.version:
            padded, rim = self.maps.timed(self._compute_safety)
            self._safety = (self.maps.version, padded, rim)
        return self._safety[1], self._safety[2]

    def _compute_safety(self) -> tuple[np.ndarray, int]:
        maps = self.maps
        mapper = maps.mapper
        grid = mapper.map
        seen = mapper.observed | maps.stood_on
        padded = np.pad(seen, 1)  # beyond the map counts as unseen: no gap there is isolated
        isolated = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
        flags = (~seen & ~isolated).astype(np.uint8) * UNSEEN
        lethal = grid["traversability"] <= self.lethal_below
        flags[lethal] |= LETHAL
        # relief: lethal by its geometry, with no press behind it, and not among vegetation or at
        # its fringe, where blade tops read as steep (vegetation is not geometry); a block in
        # water is relief. Ground found blind is not relief either: it is unseen, kept from the
        # feet, not a wall.
        relief = lethal & ~np.isfinite(grid["collapsibility"])
        relief |= mapper.walls()  # a step is a wall whatever a press on it read
        if relief.any():
            vegetation = mapper.vegetation()
            if vegetation.any():
                relief &= ~ndimage.binary_dilation(vegetation, iterations=FRINGE_CELLS)
        flags[relief] |= RELIEF
        if mapper.regions.ids():
            flags[(grid["region"] > 0) & ~mapper.probed_cells()] |= UNPROBED
        if maps.avoid_regions:
            avoid = maps.avoided_mask()
            flags[avoid] = (flags[avoid] & ~np.uint8(UNPROBED)) | AVOIDED
        # ground the legs have carried the robot over bears it, whatever the map reads there
        # now (a press's reach, a halo or an avoided speck spread over it): walking off it is safe
        flags[maps.stood_on] = 0
        reach = max(self.footprint_radius, self.rig.footprint.swept_radius)
        rim = int(np.abs(disk_offsets(reach, grid.geometry.resolution)).max()) + 2
        return np.pad(flags, rim), rim

    def path_problem(self, points: np.ndarray, radius: float | None = None) -> tuple[int, Hazard] | None:
        """The first of (N, 2) footprint centres ``points`` (m) that would be unsafe, as
        (index, why), or None when all are safe.

        Never an unobserved cell, a lethal cell, an avoided region, or (unless the policy trusts
        vision) a cell of a questionable region no press spoke for (DESIGN section 3). Cells
        beyond the map's edge are not tested; a footprint wholly outside is ``outside the map``.
        ``radius`` (m): the disk tested, the footprint's by default; at most the body's sweep.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0:
            return None
        padded, rim = self._padded_safety()  # first: it follows a moved map
        geo = self.maps.geometry
        radius = self.footprint_radius if radius is None else float(radius)
        if radius > max(self.footprint_radius, self.rig.footprint.swept_radius):
            raise ValueError(f"a footprint disk of {radius} m is wider than the safety layer's rim")
        offsets = disk_offsets(radius, geo.resolution)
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
        mapper = self.maps.mapper
        rid = int(mapper.map["region"][ii, jj].min())
        if avoided.any():
            regions = mapper.regions
            why = {regions.resolve(r): w for r, w in self.maps.avoid_regions.items()}.get(rid, "could not be probed")
            return k, Hazard(HazardKind.AVOIDED, f"avoided region {rid} ({why})")
        return k, Hazard(HazardKind.UNPROBED, f"questionable region {rid} not probed")

    def body_problem(self, pose: Pose2D, forward: float, yaw_rate: float, dt: float) -> Hazard | None:
        """Why commanding ``forward`` (m/s) and ``yaw_rate`` (rad/s) for ``dt`` s from ``pose``
        would sweep the body's box over relief (``RELIEF`` cells), or None when it would not.

        The box is tested at headings no more than :data:`SWEEP_STEP_RAD` apart along the step,
        each at the position the command reaches by then. A relief cell it covers there is a
        problem when the box holds the cell's centre deeper (m from the box's nearest edge,
        negative outside it) than at ``pose``: a step that brings the body no deeper into
        relief never worsens a contact, so the robot may leave relief the map found beside it
        after it came there, and a cell the box's edge takes in by a few millimetres at one
        position and not the next does not hold it; a step that would push the body on into
        relief, a turn that swings a corner into a block the box already touches included, is
        refused, so the robot cannot turn its legs into a wall it has seen."""
        fp = self.rig.footprint
        padded, rim = self._padded_safety()
        geo = self.maps.geometry
        res = geo.resolution
        turn = yaw_rate * dt
        n = max(1, int(math.ceil(abs(turn) / SWEEP_STEP_RAD)))
        fracs = np.arange(1, n + 1) / n
        heading = pose.yaw + turn * fracs / 2.0
        xs = pose.x + forward * dt * fracs * np.cos(heading)
        ys = pose.y + forward * dt * fracs * np.sin(heading)
        nx, ny = geo.shape
        shape = (nx + 2 * rim, ny + 2 * rim)

        def covered(x: float, y: float, yaw: float) -> np.ndarray:
            centre = np.floor((np.array([x, y]) - geo.origin) / res).astype(np.intp)
            cells = centre + box_offsets(fp.length, fp.width, fp.offset, yaw, res) + rim
            cells = cells[(cells >= 0).all(axis=1) & (cells[:, 0] < shape[0]) & (cells[:, 1] < shape[1])]
            return np.ravel_multi_index((cells[:, 0], cells[:, 1]), shape)

        def depth(cells: np.ndarray, x: float, y: float, yaw: float) -> np.ndarray:
            i, j = np.unravel_index(cells, shape)
            dx = geo.origin[0] + (i - rim + 0.5) * res - x
            dy = geo.origin[1] + (j - rim + 0.5) * res - y
            c, s = math.cos(yaw), math.sin(yaw)
            return np.minimum(fp.length / 2 - np.abs(c * dx + s * dy - fp.offset), fp.width / 2 - np.abs(c * dy - s * dx))

        flat = padded.ravel()
        for x, y, yaw in zip(xs, ys, pose.yaw + turn * fracs):
            cells = covered(float(x), float(y), float(yaw))
            hit = cells[(flat[cells] & RELIEF) > 0]
            if len(hit):
                hit = hit[depth(hit, float(x), float(y), float(yaw)) > depth(hit, pose.x, pose.y, pose.yaw) + DEEPER_M]
            if len(hit):
                i, j = np.unravel_index(int(hit[0]), shape)
                at = np.asarray(geo.origin) + (np.array([i, j]) - rim + 0.5) * res
                what = "a turn on the spot" if abs(forward) < 1e-9 else "the step"
                text = f"{what} would sweep the body over relief at ({at[0]:.2f}, {at[1]:.2f})"
                hazard = Hazard(HazardKind.RELIEF, text)
                self._note_refused(pose, hazard)
                return hazard
        return None

    def _note_refused(self, pose: Pose2D, hazard: Hazard) -> None:
        """Log a step refused for the body's sweep, once per place (a robot held there asks
        every tick)."""
        here = np.array([pose.x, pose.y])
        if self._refused_at is None or float(np.linalg.norm(here - self._refused_at)) > UNSEEN_SAME_PLACE_M:
            self._refused_at = here
            self.log.event(f"refused at ({pose.x:.2f}, {pose.y:.2f}): {hazard}")

    def guard(self, pose: Pose2D, forward: float, yaw_rate: float, dt: float) -> tuple[float, float, Hazard | None]:
        """The command to give for ``forward`` (m/s) and ``yaw_rate`` (rad/s) over the next ``dt``
        s: itself when the body's sweep is clear (:meth:`body_problem`); without its turn when
        only the turn brings the body against relief (``(forward, 0, hazard)``); else
        ``(0, 0, hazard)``. Every motion behaviour passes its command through here, so the body's
        box has one owner, the rig's footprint."""
        problem = self.body_problem(pose, forward, yaw_rate, dt)
        if problem is None:
            return forward, yaw_rate, None
        if forward != 0.0 and yaw_rate != 0.0 and self.body_problem(pose, forward, 0.0, dt) is None:
            return forward, 0.0, problem
        return 0.0, 0.0, problem

    def footprint_problem(self, xy: np.ndarray, radius: float | None = None) -> Hazard | None:
        """Why the footprint (or the disk of ``radius`` m) at ``xy`` (m) would be unsafe, or None
        when it is safe (see :meth:`path_problem`)."""
        found = self.path_problem(np.asarray(xy, dtype=np.float64).reshape(1, 2), radius)
        return None if found is None else found[1]

    def lethal_cells(self, xy: np.ndarray) -> np.ndarray:
        """Flat indices (sorted) of the lethal or avoided cells the footprint at ``xy`` (m) holds."""
        flags = self.safety_layer()
        cells = footprint_cells(self.maps.geometry, np.asarray(xy, dtype=np.float64).reshape(2), self.footprint_radius)
        cells = cells[(flags[cells[:, 0], cells[:, 1]] & (LETHAL | AVOIDED)) > 0]
        return np.unique(np.ravel_multi_index((cells[:, 0], cells[:, 1]), flags.shape))

    def lethal_under(self, points: np.ndarray) -> np.ndarray:
        """Per (N, 2) footprint centre ``points`` (m): whether the footprint there holds a
        lethal cell or a cell of an avoided region (bool, N)."""
        flags = self.safety_layer()
        geo = self.maps.geometry
        out = np.zeros(len(points), dtype=bool)
        for k, xy in enumerate(np.asarray(points, dtype=np.float64).reshape(-1, 2)):
            cells = footprint_cells(geo, xy, self.footprint_radius)
            out[k] = bool(np.any(flags[cells[:, 0], cells[:, 1]] & (LETHAL | AVOIDED)))
        return out

    def note_unseen(self, xy: np.ndarray) -> None:
        """The footprint at ``xy`` (m) is blocked by unobserved ground. After
        ``UNSEEN_PATIENCE_TICKS`` such ticks within :data:`UNSEEN_SAME_PLACE_M` of the first,
        the unobserved cells under those footprints (widened by :data:`BLIND_MARGIN`) count as
        lethal for planning until the camera sees them (unknown is never safe, and waiting will
        not reveal them). The place is compared in metres, not cells: the point the follower
        finds blocked wanders by a few centimetres from tick to tick."""
        maps = self.maps
        maps.follow()
        xy = np.asarray(xy, dtype=np.float64).reshape(2)
        self.unseen_at = self._unseen_centre(xy)
        if self._unseen is not None and float(np.linalg.norm(xy - self._unseen[0])) <= UNSEEN_SAME_PLACE_M:
            first, ticks = self._unseen[0], self._unseen[1] + 1
        else:
            first, ticks = xy, 1
        self._unseen = (first, ticks)
        if ticks >= UNSEEN_PATIENCE_TICKS:
            observed = maps.mapper.observed
            for at in (first, xy):
                cells = footprint_cells(maps.geometry, at, self.footprint_radius + BLIND_MARGIN)
                unseen = ~(observed[cells[:, 0], cells[:, 1]] | maps.stood_on[cells[:, 0], cells[:, 1]])
                maps.blind[cells[unseen, 0], cells[unseen, 1]] = True
            self._unseen = None
            maps.revise()
            self.log.event(f"ground near ({xy[0]:.2f}, {xy[1]:.2f}) stays unseen: planning around it")

    def _unseen_centre(self, xy: np.ndarray) -> np.ndarray:
        """The centre (m) of the unobserved cells under the footprint at ``xy`` (m), or ``xy``
        when it holds none."""
        maps = self.maps
        geo = maps.geometry
        cells = footprint_cells(geo, xy, self.footprint_radius)
        seen = maps.mapper.observed[cells[:, 0], cells[:, 1]] | maps.stood_on[cells[:, 0], cells[:, 1]]
        unseen = cells[~seen]
        if len(unseen) == 0:
            return xy.copy()
        return np.asarray(geo.origin) + (unseen.mean(axis=0) + 0.5) * geo.resolution
