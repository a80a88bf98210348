"""The mission runner: the tick loop, safety checks, outcomes, and the outputs that are always written.

One tick: tick the tree once (at ``limits.rate`` Hz, 5 Hz by default as in the paper), then step
the rig by one tick period on the mission clock, then check: fall, abort, goal, no path, timeout.
Tests drive it one tick at a time with :meth:`MissionRunner.tick` and inspect ``blackboard``,
``mapper`` and ``rig`` in between.
"""

from __future__ import annotations

import itertools
import math
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import py_trees

from terraprobe.calls import PLUGIN_CALL_TIMEOUT_S, CallThread, culprit
from terraprobe.components import create
from terraprobe.errors import PluginError
from terraprobe.loader import PLUGIN_KINDS, LoadedMission
from terraprobe.mapping import mapper_for
from terraprobe.odometry import MapFrameRig
from terraprobe.plugin_manager import Registry
from terraprobe.plugins_api import PluginContext
from terraprobe.report import Outcome, Report, write_report
from terraprobe.rig import ArmPhase
from terraprobe.safety import SafetyPolicy
from terraprobe.schema import Mission
from terraprobe.services import MissionServices
from terraprobe.trees import build_tree

#: Consecutive ticks without a path, robot standing, before the mission ends ``no_path``.
NO_PATH_TICKS = 3
#: A tick's move beyond this many times the commanded speed's, plus the slack (m), is an
#: odometry jump, not walking (the trot sways; a shove does not move a robot 0.5 m in 0.2 s).
ODOMETRY_JUMP_FACTOR = 3.0
ODOMETRY_JUMP_SLACK_M = 0.05
#: Cells per layer of the maps logged when the mission ends (the live ones use the recorder's
#: smaller budget): a 50 m x 50 m map at 0.05 m, in full.
FINAL_MAP_MAX_CELLS = 1_000_000
#: Cells along the longer side of the all-unknown map.png a run without a mapper writes.
NO_MAP_MAX_SIDE_CELLS = 1000
#: m round the start and the goal in the picture of a run with no map and no map bounds.
NO_MAP_MARGIN_M = 2.0
#: Numbers the runners of this process: each takes its own blackboard namespace from it.
_RUNNER_IDS = itertools.count(1)
#: A tick (the tree's and the rig's step) that takes longer than this is hung (s, wall clock);
#: longer than a plugin call's budget, so a plugin hanging inside a tick is named first.
TICK_TIMEOUT_S = 2 * PLUGIN_CALL_TIMEOUT_S
#: s the behaviours' one-off setup checks may take together (main thread only, see setup()).
SETUP_TIMEOUT_S = 15.0


@dataclass
class TickInfo:
    """What one tick did (for progress lines and tests)."""

    tick: int
    sim_time: float
    running: str
    status: str
    goal_distance: float
    probes: int


def tree_safety_policy(root: py_trees.behaviour.Behaviour) -> SafetyPolicy:
    """The mission's safety policy, set once from the tree: every behaviour with a
    ``safety_policy()`` method states what it needs, and they must agree (a tree that trusts
    vision in one follower and not in another has no one answer to what the footprint may enter).
    None of them: :class:`SafetyPolicy`'s defaults (unknown, lethal and unprobed ground refused)."""
    stated: list[tuple[str, SafetyPolicy]] = []  # by node, not name: two nodes may share one
    for node in root.iterate():
        policy = node.safety_policy() if callable(getattr(node, "safety_policy", None)) else None
        if policy is not None:
            stated.append((node.name, policy))
    if any(policy != stated[0][1] for _, policy in stated[1:]):
        said = ", ".join(f"{name!r}: {policy}" for name, policy in stated)
        raise PluginError(f"tree {root.name}", "safety_policy",
                          f"its behaviours ask for different safety policies ({said}); a mission has one")
    return stated[0][1] if stated else SafetyPolicy()


def _checked_update(behaviour: py_trees.behaviour.Behaviour) -> Callable[[], py_trees.common.Status]:
    """``behaviour.update`` that raises TypeError on anything but a py_trees Status (py_trees
    itself logs and reads it as INVALID: a broken behaviour would pass unnoticed)."""
    original = behaviour.update

    def update() -> py_trees.common.Status:
        self = behaviour  # the runner names the culprit from this frame's `self`
        status = original()
        if not isinstance(status, py_trees.common.Status):
            raise TypeError(f"{self.name}: update() returned {status!r}, not a py_trees Status")
        return status

    return update


class MissionRunner:
    """Runs one mission; ``setup()`` then ``tick()`` until ``outcome`` is set, or ``run()``."""

    def __init__(
        self,
        loaded: LoadedMission,
        registry: Registry,
        *,
        out_dir: str | Path | None = None,
        record: bool = False,
        bag: bool = False,
        progress: Callable[[TickInfo], None] | None = None,
    ):
        self.loaded = loaded
        self.mission = loaded.mission
        self.registry = registry
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.record = record
        self.bag = bag
        self.progress = progress
        self.outcome: Outcome | None = None
        self.reason = ""
        self.ticks = 0
        self.distance = 0.0
        self.trajectory: list[tuple[float, float]] = []
        self.regions_entered: list[str] = []
        self.warnings: list[str] = []
        self.safety_violations: list[dict] = []
        self.perception_stops: list[dict] = []  # {"t": s, "until": s or None, "cause": why}
        self._odometry_jump_at: float | None = None
        self._odometry_jump = ""
        self._last_move = (0.0, 0.0)  # the base's move in the last tick, map frame (m)
        self.falls: list[dict] = []
        self.services: MissionServices | None = None
        self.tree: py_trees.trees.BehaviourTree | None = None
        self.rig = None
        self.mapper = None
        self.recorder = None
        self._no_path_ticks = 0
        self._wall_start = time.perf_counter()
        self._closed = False
        #: This mission's blackboard namespace: its own, so missions share a process safely.
        self.namespace = f"/mission/{next(_RUNNER_IDS)}"
        self._final_blackboard: dict[str, Any] | None = None
        #: Wall-clock budget of one tick (s); see TICK_TIMEOUT_S.
        self.tick_timeout_s = TICK_TIMEOUT_S
        self._ticker = CallThread("terraprobe-tick")
        self._generation = 0  # moves on when a hung tick is abandoned

    # ------------------------------------------------------------------ setup
    def setup(self) -> None:
        """Build the rig, the mapper, every plugin and the tree."""
        mission = self.mission
        self._forget_keys()
        rng = np.random.default_rng(mission.seed)
        from terraprobe.loader import mission_dir

        context = PluginContext(mission=mission, seed=mission.seed, rng=rng, base_dir=mission_dir(self.loaded.source),
                                blackboard=self.namespace, registry=self.registry)
        ref = mission.plugins.rig
        self.rig = MapFrameRig(create(self.registry, "rig", ref.use, ref.with_, context))
        context.rig = self.rig
        context.clock = lambda: self.rig.time
        self.mapper = mapper_for(mission)
        made = {}
        for kind in (k for k in PLUGIN_KINDS if k != "rig"):  # the rig is built first, above
            ref = mission.plugin(kind)
            made[kind] = create(self.registry, kind, ref.use, ref.with_, context)
        self.recorder = self._make_recorder()
        self.services = MissionServices(
            mission=mission,
            rig=self.rig,
            mapper=self.mapper,
            recorder=self.recorder,
            **made,
        )
        context.services = self.services
        # the tree the loader parsed and checked, or (a mission loaded without a registry) its syntax
        root = build_tree(self.loaded.tree if self.loaded.tree is not None else mission.tree, self.registry, context)
        self.services.safety.policy = tree_safety_policy(root)
        for node in root.iterate():
            if not isinstance(node, (py_trees.composites.Composite, py_trees.decorators.Decorator)):
                node.update = _checked_update(node)
        self.tree = py_trees.trees.BehaviourTree(root)
        # py_trees bounds setup with a signal, which only the main thread may set: a mission run
        # in a worker thread (a Dask worker's) sets its behaviours up without that bound
        main = threading.current_thread() is threading.main_thread()
        self.tree.setup(timeout=SETUP_TIMEOUT_S if main else py_trees.common.Duration.INFINITE)
        peak = float(self.rig.peak_foot_load)
        if mission.probing.f_hard < peak:
            self.warnings.append(
                f"probing.f_hard = {mission.probing.f_hard:.0f} N is below the robot's peak foot load "
                f"{peak:.0f} N: ground that carries the probe may still give way under a foot"
            )
        state = self.rig.state()
        self.trajectory.append((float(state.pose.x), float(state.pose.y)))
        self.services.safety.trail.append(self.trajectory[-1])
        if self.recorder is not None:
            self.recorder.set_time(self.rig.time, self.ticks)
            self._log_robot()

    def _make_recorder(self):
        """The rerun recording (``record``) and the ROS 2 bag (``bag``), heard as one."""
        if not (self.record or self.bag) or self.out_dir is None:
            return None
        from terraprobe.viz.recorder import Recorders

        self.out_dir.mkdir(parents=True, exist_ok=True)
        recorders = []
        if self.record:
            from terraprobe.viz.recorder import RerunRecorder

            recorders.append(RerunRecorder(str(self.out_dir / "mission.rrd"), recording_name=self.mission.name))
        if self.bag:
            import yaml

            from terraprobe.ros.bag import BagRecorder

            bag = self.out_dir / "mission.mcap"
            bag.unlink(missing_ok=True)  # a new run's bag replaces the last one, like report.json
            recorders.append(BagRecorder(bag, mission_yaml=yaml.safe_dump(self.loaded.data, sort_keys=False)))
        return Recorders(recorders)

    def _log_robot(self) -> None:
        state = self.rig.state()
        # the list itself: a recorder converts it only when it logs it (throttled)
        self.recorder.log_robot((state.pose.x, state.pose.y, state.z, state.pose.yaw), self.trajectory,
                                roll_pitch=(state.roll, state.pitch))
        self.recorder.log_tip(self.rig.arm_status().tip)

    @property
    def blackboard(self) -> dict[str, Any]:
        """The mission's blackboard keys and values (a copy; after :meth:`close`, the last ones)."""
        if self._final_blackboard is not None:
            return dict(self._final_blackboard)
        prefix = self.namespace + "/"
        storage = py_trees.blackboard.Blackboard.storage
        return {k.removeprefix(prefix): v for k, v in storage.items() if k.startswith(prefix)}

    def _forget_keys(self) -> None:
        """Remove this mission's keys (values and metadata) from py_trees' process-wide blackboard."""
        prefix = self.namespace + "/"
        board = py_trees.blackboard.Blackboard
        for table in (board.storage, board.metadata):
            for key in [k for k in table if k.startswith(prefix)]:
                del table[key]

    # ------------------------------------------------------------------ ticking
    def tick(self) -> TickInfo:
        """Tick the tree once, step the rig one period, check the outcome."""
        if self.outcome is not None:
            raise RuntimeError(f"the mission has ended ({self.outcome})")
        assert self.tree is not None and self.services is not None, "call setup() first"
        mission = self.mission
        period = mission.limits.period
        if self.recorder is not None:
            self.recorder.set_time(self.rig.time, self.ticks)
        try:
            self._ticker.run(self._advance, (period, self._generation), self.tick_timeout_s)
        except TimeoutError as exc:
            self._hung(exc)
        root = self.tree.root
        self._decide(root.status)
        tip = self.tree.tip()
        info = TickInfo(
            tick=self.ticks,
            sim_time=self.rig.time,
            running=tip.name if tip is not None else "",
            status=root.status.value,
            goal_distance=self._goal_distance(),
            probes=len(self.services.log.probes),
        )
        if self.recorder is not None:
            self._log_tick(info)
        if self.progress is not None:
            self.progress(info)
        return info

    def _advance(self, period: float, generation: int) -> None:
        """The tick's work, on the tick thread: tick the tree, then (unless it has ended or the
        mission is aborting) check perception and step the rig one period. A tick abandoned as
        hung does no further stage when it wakes (``generation`` has moved on)."""
        try:
            self.tree.tick()
        except Exception as exc:  # a behaviour (or the rig under it) raised: name it, stop safely
            if generation == self._generation:
                self._abort_for(exc, "tick")
        if generation != self._generation:
            return
        self.ticks += 1
        arrived = self.tree.root.status == py_trees.common.Status.SUCCESS and self._goal_distance() <= self.mission.goal.tolerance
        # a tree that succeeds away from the goal (a give-up that marked ground avoided) is not
        # an ending: the mission clock moves on, so limits.sim_time bounds every mission
        if self.services.log.abort_reason is None and not arrived:
            try:
                self._check_perception()
                self.rig.step(period)
                if generation == self._generation:
                    self._after_step()
            except Exception as exc:
                if generation == self._generation:
                    self._abort_for(exc, "step")

    def _hung(self, exc: TimeoutError) -> None:
        """The tick gave no answer within ``tick_timeout_s``: name the behaviour or rig it is
        stuck in (from the abandoned thread's stack), stop the robot, end ``aborted``."""
        self._generation += 1
        self.ticks += 1
        where = culprit(self._ticker.stack(), self.mission.plugins.rig.use) or "the tick"
        self.services.abort(f"{where} hung: {exc}")

    def _abort_for(self, exc: Exception, call: str) -> None:
        """End the mission ``aborted`` for an exception no plugin call caught, naming the
        innermost behaviour or rig whose code raised it (``call``: what the runner was doing)."""
        where = culprit(exc.__traceback__, self.mission.plugins.rig.use) or f"the tree's {call}"
        traceback.print_exception(exc, file=sys.stderr)
        self.services.abort(f"{where} raised {type(exc).__name__}: {exc}")

    def _check_perception(self) -> None:
        """The safety monitor's perception bound, checked every tick before the rig steps: the
        base stands still while the newest frame in the maps is older than
        ``limits.max_frame_age`` or predates an odometry jump (the maps no longer match where
        the robot thinks it is); each stop, with its cause, goes to ``perception_stops``."""
        services = self.services
        now = self.rig.time
        last = services.maps.last_frame_stamp
        cause = None
        if self._odometry_jump_at is not None and (last is None or last <= self._odometry_jump_at):
            cause = self._odometry_jump
        elif last is None or now - last > self.mission.limits.max_frame_age:
            age = "no frame yet" if last is None else f"the newest frame in the maps is {now - last:.1f} s old"
            cause = age + (f" ({services.maps.perception_problem})" if services.maps.perception_problem else "")
        else:
            self._odometry_jump_at = None
            services.safety.odometry_suspect = False
        open_stop = self.perception_stops[-1] if self.perception_stops and self.perception_stops[-1]["until"] is None else None
        if cause is not None:
            self.rig.stop()
            if open_stop is None:
                self.perception_stops.append({"t": round(now, 2), "until": None, "cause": cause})
                services.log.event(f"stopped: {cause}")
        elif open_stop is not None:
            open_stop["until"] = round(now, 2)
            services.log.event(f"perception back after {now - open_stop['t']:.1f} s: going on")

    def _after_step(self) -> None:
        state = self.rig.state()
        x, y = float(state.pose.x), float(state.pose.y)
        px, py = self.trajectory[-1]
        jump = math.hypot(x - px, y - py)
        limit = ODOMETRY_JUMP_FACTOR * self.mission.robot.speed * self.mission.limits.period + ODOMETRY_JUMP_SLACK_M
        jumped = jump > limit
        if jumped:  # no footprint test, no ground stood on; the distance walked is the predicted move
            # where the robot would be had odometry not jumped: on at its last tick's velocity
            vx, vy = self._last_move
            dx, dy = self.rig.absorb((px + vx, py + vy), self.rig.time)
            self._odometry_jump_at = self.rig.time
            self._odometry_jump = (f"odometry jumped {jump:.2f} m in one tick (at most {limit:.2f} m at "
                                   f"{self.mission.robot.speed:g} m/s)")
            self.services.log.event(f"{self._odometry_jump}: the map frame absorbs it (map <- odom moved by "
                                f"{dx:+.2f} m, {dy:+.2f} m)")
            state = self.rig.state()
            x, y = float(state.pose.x), float(state.pose.y)
            jump = math.hypot(x - px, y - py)
        self.distance += jump
        self._last_move = (x - px, y - py)
        self.trajectory.append((x, y))
        truth = self.rig.ground_truth(x, y)
        if truth is not None and truth.patch is not None and truth.patch not in self.regions_entered:
            self.regions_entered.append(truth.patch)
        # a step is the base moving with the arm stowed: a region growing under a standing robot,
        # or the trunk leaning over planted feet to probe, is no step
        stowed = self.rig.arm_status().phase == ArmPhase.STOWED
        if stowed and not jumped and self._odometry_jump_at is None:
            self.services.safety.trail.append((x, y))
        moved = not jumped and jump > 0.02 and stowed
        problem = self.services.safety.footprint_problem(state.pose.xy) if moved else None
        if problem is not None:  # the policy (trusting vision or not) is applied by footprint_problem
            self.safety_violations.append({"t": round(self.rig.time, 2), "at": [round(x, 2), round(y, 2)], "problem": problem})
        # ground is stood on where odometry can be trusted: not while a jump is unresolved
        self.services.safety.odometry_suspect = self._odometry_jump_at is not None
        if not self.services.safety.odometry_suspect:
            self.services.safety.mark_stood_on()

    def _goal_distance(self) -> float:
        try:
            return float(np.linalg.norm(self.rig.state().pose.xy - np.asarray(self.mission.goal.position)))
        except Exception:  # a failing rig: the mission is ending aborted
            return math.nan

    def _decide(self, status: py_trees.common.Status) -> None:
        try:
            fall = self.rig.fall()
        except Exception as exc:
            self._abort_for(exc, "fall check")
            fall = None
        if fall is not None:
            self.falls.append({"t": round(fall.stamp, 2), "reason": fall.reason, "at": [round(v, 2) for v in fall.position]})
            return self.end(Outcome.FELL, fall.reason)
        if self.services.log.abort_reason is not None:
            return self.end(Outcome.ABORTED, self.services.log.abort_reason)
        if status == py_trees.common.Status.SUCCESS and self._goal_distance() <= self.mission.goal.tolerance:
            return self.end(Outcome.REACHED, "goal reached")
        if self.services.log.stuck_reason is not None:
            return self.end(Outcome.STUCK, self.services.log.stuck_reason)
        if self.services.log.no_path_reason is not None:
            self._no_path_ticks += 1
            if self._no_path_ticks >= NO_PATH_TICKS:
                return self.end(Outcome.NO_PATH, f"no path to the goal: {self.services.log.no_path_reason}")
        else:
            self._no_path_ticks = 0
        if self.rig.time >= self.mission.limits.sim_time:
            return self.end(Outcome.TIMEOUT, f"sim time limit {self.mission.limits.sim_time:.0f} s reached")

    def end(self, outcome: Outcome | str, reason: str) -> None:
        """End the mission now with ``outcome``: stop the robot, retract the arm, halt the tree."""
        self.outcome = Outcome(outcome)
        self.reason = reason
        if self.rig is not None:
            for label, call in (("rig stop", self.rig.stop), ("arm retract", self.rig.arm_retract)):
                try:  # bounded through the plugin-call thread: the rig may be what hung
                    if self.services is not None:
                        self.services.calls.call(label, call)
                    else:
                        call()
                except Exception as exc:
                    self.warnings.append(f"ending the mission: {exc}")
        if self.tree is not None and self.tree.root.status == py_trees.common.Status.RUNNING:
            # stop every behaviour still running; py_trees skips those already INVALID, so each
            # running behaviour is terminated exactly once (and the probe retracts its arm)
            self.tree.root.stop(py_trees.common.Status.INVALID)

    def _log_tick(self, info: TickInfo) -> None:
        rec = self.recorder
        rec.set_time(self.rig.time, self.ticks)  # the tick has stepped the rig: log at its new time
        self._log_robot()
        rec.log_tree(py_trees.display.unicode_tree(self.tree.root, show_status=True), info.status)
        if self.ticks % max(1, int(round(self.mission.limits.rate))) == 1:
            rec.log_maps(self.mapper.map, self.mission.terrain.lethal_below)

    def run(self) -> dict[str, Any]:
        """Tick until the mission ends; return the report (outputs are written by :meth:`finish`)."""
        while self.outcome is None:
            self.tick()
        return self.report()

    # ------------------------------------------------------------------ outputs
    def report(self) -> dict[str, Any]:
        """report.json's content (DESIGN section 5), as a mapping."""
        return self.typed_report().to_dict()

    def typed_report(self) -> Report:
        """The :class:`terraprobe.report.Report` of the mission so far."""
        final = None
        if self.rig is not None:
            try:
                s = self.rig.state()
                final = [round(float(s.pose.x), 3), round(float(s.pose.y), 3), round(float(s.pose.yaw), 3)]
            except Exception:
                final = None
        services = self.services
        return Report(
            mission=self.mission.name,
            outcome=Outcome(self.outcome or Outcome.ABORTED),
            reason=self.reason or ("the run was stopped before it ended" if self.outcome is None else ""),
            sim_time_s=round(float(self.rig.time), 3) if self.rig is not None else 0.0,
            wall_time_s=round(time.perf_counter() - self._wall_start, 3),
            ticks=self.ticks,
            distance_m=round(self.distance, 3),
            probes=[dict(p) for p in (services.log.probes if services else [])],
            falls=self.falls,
            regions_entered=self.regions_entered,
            final_pose=final,
            seed=self.mission.seed,
            tree=self.mission.tree if isinstance(self.mission.tree, str) else "inline",
            warnings=self.warnings,
            safety_violations=self.safety_violations,
            events=[[round(t, 2), e] for t, e in (services.log.events if services else [])],
            trajectory_hash=self.trajectory_hash(),
            perception_stops=self.perception_stops,
        )

    def trajectory_hash(self) -> str:
        """SHA-256 (hex, 16 digits) of the trajectory's positions (float64, m) and the tick
        count: a run that repeats exactly, tick for tick and bit for bit, repeats the hash."""
        import hashlib

        digest = hashlib.sha256(np.asarray(self.trajectory, dtype="<f8").tobytes())
        digest.update(str(self.ticks).encode())
        return digest.hexdigest()[:16]

    def finish(self) -> dict[str, Any]:
        """Write report.json and map.png (and close the recording); return the report."""
        report = self.report()
        if self.out_dir is not None:
            write_outputs(self.out_dir, report, self)
        self.close()
        return report

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.recorder is not None:
            try:
                if self.mapper is not None:  # the last maps at full resolution (live ones are strided)
                    self.recorder.log_maps(self.mapper.map, self.mission.terrain.lethal_below, force=True,
                                           max_cells=FINAL_MAP_MAX_CELLS)
            except Exception as exc:
                print(f"warning: logging the final maps failed: {exc}", file=sys.stderr)
            try:
                self.recorder.close()
            except Exception as exc:
                print(f"warning: closing the recording failed: {exc}", file=sys.stderr)
        if self.tree is not None:
            try:
                self.tree.shutdown()
            except Exception as exc:
                print(f"warning: shutting the tree down failed: {exc}", file=sys.stderr)
            self._final_blackboard = self.blackboard
            for node in self.tree.root.iterate():  # py_trees keeps every client process-wide
                for client in getattr(node, "blackboards", ()):
                    py_trees.blackboard.Blackboard.clients.pop(client.id(), None)
        self._forget_keys()
        if self.rig is not None:
            self.rig.close()


def _no_map_bounds(mission: Mission) -> tuple[float, float, float, float]:
    """The extent (m) of the picture of a run that has no map: the rig's map bounds, else (a
    real robot) the box round the start and the goal, NO_MAP_MARGIN_M wider on every side."""
    bounds = mission.map_bounds()
    if bounds is not None:
        return tuple(bounds)
    (sx, sy), (gx, gy) = mission.robot.start[:2], mission.goal.position
    m = NO_MAP_MARGIN_M
    return (min(sx, gx) - m, min(sy, gy) - m, max(sx, gx) + m, max(sy, gy) + m)


def write_outputs(out_dir: Path, report: dict[str, Any], runner: MissionRunner | None) -> None:
    """report.json and map.png, whatever state the run is in; map.yaml + map.pgm (Nav2's
    map_server) when there is a map."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_report(out_dir, report)
    try:
        from terraprobe.viz.png import save_map_png
        from terraprobe.terrain.grid import GridGeometry, GridMap

        if runner is not None and runner.mapper is not None:
            grid = runner.mapper.overview("traversability")  # a growing map's archive too
            blackboard = runner.blackboard
            path = blackboard.get("path")
            save_map_png(
                out_dir / "map.png",
                grid,
                lethal_below=runner.mission.terrain.lethal_below,
                planned_path=path.points if path is not None else None,
                trajectory=np.asarray(runner.trajectory),
                probes=[p for p in report["probes"] if p.get("at") is not None],
                start=tuple(runner.mission.robot.start[:2]),
                goal=tuple(runner.mission.goal.position),
                title=f"{report['mission']}: {report['outcome']}",
            )
        else:
            bounds = _no_map_bounds(runner.mission) if runner is not None else (0.0, 0.0, 1.0, 1.0)
            # 0.1 m cells, coarser for a world wider than 100 m: at most 1000 cells a side
            res = max(0.1, max(bounds[2] - bounds[0], bounds[3] - bounds[1]) / NO_MAP_MAX_SIDE_CELLS)
            grid = GridMap(GridGeometry.from_bounds(bounds, res))
            grid.add("traversability")
            save_map_png(out_dir / "map.png", grid, title=f"{report['mission']}: {report['outcome']} (no map)")
    except Exception as exc:  # the report is already safe on disk
        print(f"warning: writing map.png failed: {type(exc).__name__}: {exc}", file=sys.stderr)
    if runner is not None and runner.mapper is not None:
        try:  # the final traversability for Nav2's map_server (docs/ros.md)
            from terraprobe.ros.map_server import write_map_server

            write_map_server(out_dir, runner.mapper.map, runner.mission.terrain.lethal_below)
        except Exception as exc:
            print(f"warning: writing map.yaml / map.pgm failed: {type(exc).__name__}: {exc}", file=sys.stderr)


def _progress_printer(stream=sys.stdout) -> Callable[[TickInfo], None]:
    def show(info: TickInfo) -> None:
        if info.tick % 5 == 0 or info.tick == 1:
            print(
                f"tick {info.tick:5d}  t={info.sim_time:7.1f} s  {info.running[:28]:<28}  "
                f"goal {info.goal_distance:6.2f} m  probes {info.probes}",
                file=stream,
                flush=True,
            )

    return show


def run_from_cli(args) -> int:
    """``terraprobe run``: exit 0 goal reached, 1 otherwise, 2 invalid mission or command line."""
    from terraprobe.errors import MissionError
    from terraprobe.loader import load_mission
    from terraprobe.plugin_manager import load_registry

    if args.bag:
        import importlib.util

        if importlib.util.find_spec("rosbags") is None:
            print("error: --bag needs rosbags: pip install 'terraprobe[ros]'", file=sys.stderr)
            return 2
    registry = load_registry()
    for problem in registry.problems:
        print(f"warning: {problem}", file=sys.stderr)
    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    if args.tree is not None:
        overrides.append(f"tree={args.tree}")
    try:
        loaded = load_mission(args.mission, overrides, registry)
    except MissionError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        out = Path(args.out) if args.out else Path("out") / Path(str(args.mission)).stem
        seed = args.seed  # what the command asked for: the file could not say
        report = Report(mission=Path(str(args.mission)).stem, outcome=Outcome.ERROR, reason="invalid mission",
                        seed=seed, tree=args.tree, problems=[str(p) for p in exc.problems])
        write_outputs(out, report.to_dict(), None)
        return 2
    out = Path(args.out) if args.out else Path("out") / loaded.mission.name
    runner = MissionRunner(loaded, registry, out_dir=out, record=args.record, bag=args.bag, progress=None if args.quiet else _progress_printer())
    try:
        runner.setup()  # its warnings (e.g. f_hard below the foot load) go to report.json; the rig logs its own
        runner.run()
    except KeyboardInterrupt:
        runner.outcome, runner.reason = Outcome.ABORTED, "interrupted by the user"
    except MissionError as exc:
        runner.outcome, runner.reason = Outcome.ERROR, "; ".join(str(p) for p in exc.problems)
    except PluginError as exc:  # a plugin failed to build: the robot is stopped, the plugin named
        runner.outcome, runner.reason = Outcome.ABORTED, str(exc)
    except Exception as exc:  # the report names what failed; nothing is lost
        runner.outcome = Outcome.ERROR
        runner.reason = f"{type(exc).__name__}: {exc}"
        traceback.print_exc(file=sys.stderr)
    report = runner.finish()
    print(f"{report['outcome']}: {report['reason']}  (sim {report['sim_time_s']:.1f} s, {report['ticks']} ticks, "
          f"{report['distance_m']:.1f} m, {len(report['probes'])} probes) -> {out}")
    return 0 if report["outcome"] == Outcome.REACHED else 1
