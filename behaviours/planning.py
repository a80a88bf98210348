"""Plan (and replan) the path to the goal; choose where to probe a region (paper 5.3)."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.behaviours.base import InputsMemo, MissionBehaviour, Status
from terraprobe.calls import PluginCallError, finite_or_raise
from terraprobe.errors import NoPathError, NoProbePointError, StartBlockedError
from terraprobe.navigation import nearest_index
from terraprobe.plugins_api import ProbeTarget
from terraprobe.types import Path


def plan_leaving_lethal(services, costmap, start: tuple[float, float], goal: tuple[float, float]) -> Path:
    """The path planner's path from ``start`` to ``goal`` (m) over ``costmap``. A robot standing
    on a lethal cell (an inflated margin, a region that just turned lethal) leaves by the nearest
    free cell within the footprint radius plus :data:`ESCAPE_SEARCH_M`, as Nav2 clears the
    robot's footprint; the path then starts where it stands. Raises the planner's NoPathError
    (StartBlockedError when no free cell is that near), and PluginCallError when the planner
    raises, hangs or returns anything but a non-empty, finite Path."""
    label = f"path planner {services.mission.plugins.path_planner.use!r}"

    def plan(origin: tuple[float, float]) -> Path:
        path = services.calls.call(label, services.path_planner.plan, costmap, origin, goal)
        if not isinstance(path, Path) or len(path.points) == 0:
            raise PluginCallError(f"{label} returned {type(path).__name__}, expected a non-empty Path")
        if not np.all(np.isfinite(path.points)):
            raise PluginCallError(f"{label} returned a path with non-finite points")
        return path

    try:
        return plan(start)
    except StartBlockedError:
        escape = nearest_free(costmap, start, services.footprint_radius + ESCAPE_SEARCH_M)
        if escape is None:
            raise
        path = plan(escape)
        return Path(np.vstack([np.asarray(start)[None], path.points]), path.cost, dict(path.meta, escape=escape))


def nearest_free(costmap, xy: tuple[float, float], radius: float) -> tuple[float, float] | None:
    """The centre of the non-lethal cell nearest ``xy`` within ``radius`` m, or None."""
    geo = costmap.geometry
    centre = geo.world_to_cell(np.atleast_2d(xy))[0]
    n = int(np.ceil(radius / geo.resolution))
    di, dj = np.mgrid[-n : n + 1, -n : n + 1]
    cells = np.stack([di.ravel(), dj.ravel()], axis=1) + centre
    cells = cells[geo.inside(cells)]
    free = np.isfinite(costmap.cost[cells[:, 0], cells[:, 1]])
    if not free.any():
        return None
    world = geo.cell_to_world(cells[free])
    d = np.linalg.norm(world - np.asarray(xy), axis=1)
    if d.min() > radius:
        return None
    best = world[int(np.argmin(d))]
    return (float(best[0]), float(best[1]))


def goal_on_map(geometry, goal: tuple[float, float], inset_m: float) -> tuple[float, float]:
    """``goal`` (m) when it lies on the map's grid ``geometry``, else the point of the map nearest
    it, ``inset_m`` (m) inside the map's edge: a growing map holds only what was seen near the
    robot, so a far goal is planned toward through the unknown ground between (costed, never
    stepped on unseen: the safety check keeps the footprint out of unknown cells), and the
    nearer point moves out with the map as the robot walks."""
    cell = geometry.world_to_cell(np.atleast_2d(goal))
    if geometry.inside(cell)[0]:
        return (float(goal[0]), float(goal[1]))
    x0, y0, x1, y1 = geometry.bounds
    half = 0.5 * geometry.resolution  # to the centre of the edge cell at least
    dx = min(max(inset_m, half), 0.5 * (x1 - x0))
    dy = min(max(inset_m, half), 0.5 * (y1 - y0))
    return (float(np.clip(goal[0], x0 + dx, x1 - dx)), float(np.clip(goal[1], y0 + dy, y1 - dy)))


class PlanPathParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    #: keep the current path unless a new one is cheaper by this fraction: with two near-equal
    #: ways round an obstacle, replanning every tick would otherwise flip between them
    hysteresis: float = Field(0.1, ge=0, lt=1)
    #: s of mission time between two plans while the current path stays valid (Nav2 replans at
    #: 1 Hz); a path that turns lethal or dearer, the robot leaving it, or a probe result, an
    #: avoided region or ground found blind (``services.maps.revision``) replan at once; 0 replans
    #: every tick
    replan_period: float = Field(1.0, ge=0, le=60)


#: m the robot may stray from its path before it replans from where it stands.
OFF_PATH_M = 0.3
#: m beyond the footprint radius searched for a free cell when the robot stands on a lethal one.
ESCAPE_SEARCH_M = 0.3


class PlanPath(MissionBehaviour):
    """Plan from the robot to the goal on the current costmap; writes ``path``.

    Replans when the path is missing, blocked (a lethal cell on the rest of it), dearer by more
    than ``hysteresis`` than when it was planned, left behind (the robot more than 0.3 m off
    it), when the map's revision changed (probe results, avoided regions, blind ground), and
    every ``replan_period`` s for the routes new frames opened. FAILURE on a typed "no path"
    (the runner turns it into outcome ``no_path``). A goal beyond a growing map's edge is planned
    toward through its nearest point on the map (:func:`goal_on_map`).
    """

    Params = PlanPathParams
    reads = ("path",)
    writes = ("path",)

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        # kept across ticks (py_trees calls initialise() on every tick of a behaviour that ends)
        self._planned: Path | None = None  # the path this behaviour last wrote
        self._planned_cum: np.ndarray | None = None  # its cumulative cost per point then
        self._planned_at = -np.inf
        self._revision = -1
        self._checked = InputsMemo()  # the inputs at which the path was last found valid

    def update(self) -> Status:
        services = self.services
        state = services.rig.state()
        path = self.get("path")
        if path is self._planned and self._checked.holds(services, state, path):
            return Status.SUCCESS  # nothing the check reads has changed
        start = tuple(state.pose.xy)
        costmap = services.maps.costmap()
        why = self._replan_reason(costmap, start)
        if why is None:
            self._checked.remember(services, state, path, True)
            return Status.SUCCESS
        self._checked.forget()
        goal = goal_on_map(costmap.geometry, tuple(services.mission.goal.position),
                           services.footprint_radius + costmap.geometry.resolution)
        try:
            path = plan_leaving_lethal(services, costmap, start, goal)
        except NoPathError as exc:
            services.log.no_path_reason = str(exc) or type(exc).__name__
            self.bb.path = None
            self._planned = None
            services.rig.stop()
            return self.fail(f"no path: {services.log.no_path_reason}")
        except PluginCallError as exc:
            return self.plugin_failed(exc)
        services.log.no_path_reason = None
        path = self._keep_previous(path, costmap, start)
        self.bb.path = path
        self._planned = path
        self._planned_cum = costmap.cumulative_cost(path.points)
        self._planned_at = services.now()
        self._revision = services.maps.revision
        if services.recorder is not None:
            services.recorder.log_path(path.points)
        self.feedback_message = f"{path.length:.1f} m ({why})"
        return Status.SUCCESS

    def _replan_reason(self, costmap, start: tuple[float, float]) -> str | None:
        """Why the path must be planned again now, or None to keep it."""
        services = self.services
        old = self.get("path")
        if old is None or old is not self._planned or self._planned_cum is None or len(old.points) < 2:
            return "no path"
        if services.maps.revision != self._revision:
            return "map revised"
        if services.now() - self._planned_at >= self.params.replan_period:
            return "periodic"
        ahead = _ahead_of(old, start)
        if ahead is None:
            return "off the path"
        k, rest = ahead
        now = costmap.path_cost(np.vstack([np.asarray(start)[None], rest]))
        if not np.isfinite(now):
            return "path blocked"
        with np.errstate(invalid="ignore"):  # NaN: planned from a lethal cell (inf - inf)
            then = self._planned_cum[-1] - self._planned_cum[k]
        if not np.isfinite(then) or now > (1.0 + self.params.hysteresis) * then + costmap.geometry.resolution:
            return "path dearer"
        return None

    def _keep_previous(self, new: Path, costmap, start: tuple[float, float]) -> Path:
        """The previous path from the robot on, if still free and not much dearer than ``new``."""
        old = self.get("path")
        if old is None or len(old.points) < 2 or self.params.hysteresis == 0:
            return new
        ahead = _ahead_of(old, start)
        if ahead is None:
            return new
        rest = ahead[1]
        if np.abs(rest[-1] - new.points[-1]).max() > costmap.geometry.resolution:
            return new  # the goal end moved
        old_cost = costmap.path_cost(np.vstack([np.asarray(start)[None], rest]))
        new_cost = costmap.path_cost(new.points)
        if np.isfinite(old_cost) and new_cost >= (1.0 - self.params.hysteresis) * old_cost:
            return Path(rest, old_cost, dict(old.meta, kept=True))
        return new


def _ahead_of(path: Path, start: tuple[float, float]) -> tuple[int, np.ndarray] | None:
    """(index, points) of ``path`` from its point nearest ``start`` on, or None when fewer
    than two are left or the robot is more than ``OFF_PATH_M`` from that point."""
    k = nearest_index(path.points, np.asarray(start))
    rest = path.points[k:]
    if len(rest) < 2 or np.hypot(*(rest[0] - np.asarray(start))) > OFF_PATH_M:
        return None
    return k, rest


class SelectProbePoint(MissionBehaviour):
    """The probe planner's point for ``region`` among the cells worth pressing next (writes
    ``target``): those no press speaks for yet, ``probing.inset`` deep inside the region, or
    ``probing.confirm_depth`` deep while a reading in doubt awaits confirmation
    (:meth:`terraprobe.terrain.TerrainMapper.probe_candidates`), and not avoided already;
    FAILURE when none fits."""

    reads = ("region",)
    writes = ("target",)

    def update(self) -> Status:
        services = self.services
        rid = self.current_region()
        if rid is None:
            return self.fail("no region to probe")
        ij = services.mapper.probe_candidates(rid)
        if len(ij):  # ground given up on stays given up on: a point there was tried already
            ij = ij[~services.maps.avoided_mask()[ij[:, 0], ij[:, 1]]]
        if len(ij) == 0:
            if len(services.mapper.unprobed_cells(rid)) == 0:
                return self.fail(f"region {rid}: every cell already probed")
            return self.fail(f"region {rid}: no cell left to press (deep enough inside the region, "
                             "not given up on)")
        cells = services.mapper.map.geometry.cell_to_world(ij)
        reach = tuple(services.mission.probing.reach)
        label = f"probe planner {services.mission.plugins.probe_planner.use!r}"
        try:
            target = services.calls.call(label, services.probe_planner.plan, cells, tuple(services.rig.state().pose.xy), reach, services.maps.costmap())
        except NoProbePointError as exc:
            return self.fail(f"region {rid}: no probe point ({exc})")
        except PluginCallError as exc:
            return self.plugin_failed(exc)
        if not isinstance(target, ProbeTarget):
            return self.plugin_failed(PluginCallError(f"{label} returned {type(target).__name__}, expected a ProbeTarget"))
        try:
            for value in (*target.point, *target.stand):
                finite_or_raise(label, value)
        except PluginCallError as exc:
            return self.plugin_failed(exc)
        self.bb.target = target
        services.log.event(f"probe target for region {rid}: point {target.point[0]:.2f}, {target.point[1]:.2f}")
        self.feedback_message = f"point ({target.point[0]:.2f}, {target.point[1]:.2f})"
        return Status.SUCCESS
