"""Moving the robot: follow the path, approach a probe point, pause, stop, resume."""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.behaviours.base import InputsMemo, MissionBehaviour, Status
from terraprobe.behaviours.planning import plan_leaving_lethal
from terraprobe.calls import PluginCallError
from terraprobe.errors import NoPathError
from terraprobe.navigation import points_ahead, pursuit_command, turn_rate, wrap_angle
from terraprobe.safety import Hazard, HazardKind, SafetyPolicy


def step_poses(pose, forward: float, yaw_rate: float, dt: float) -> np.ndarray:
    """(2, 2) positions (m) the base passes commanding ``forward`` (m/s) and ``yaw_rate``
    (rad/s) for ``dt`` s from ``pose``: half-way and at the end (midpoint heading)."""
    fracs = np.array([0.5, 1.0])
    heading = pose.yaw + yaw_rate * dt * fracs / 2.0
    travel = forward * dt * fracs
    return np.column_stack([pose.x + travel * np.cos(heading), pose.y + travel * np.sin(heading)])


#: m: where a step is tested: its predicted centre and 2 cm either way along x and y. The base
#: lands a centimetre or two from where the command predicts, and a centre in the next cell
#: brings into the footprint a row of cells the predicted one did not hold.
STEP_SCATTER = np.array([[0.0, 0.0], [0.02, 0.0], [-0.02, 0.0], [0.0, 0.02], [0.0, -0.02]])

#: m: the pure-pursuit lookahead tried when the path ahead is safe but the step toward the
#: usual carrot is not: where the path bends round lethal ground close by (leaving a margin it
#: stood in, round a speck), a 0.5 m carrot cuts the bend across that ground (the matrix's
#: ``hidden-pit``, ``learned``, seed 1: held 45 s, then ``stuck``). Back-up's lookahead.
CLOSE_LOOKAHEAD_M = 0.15


def scattered(points: np.ndarray) -> np.ndarray:
    """(N, 2) step positions (m) -> (5 N, 2): each with its :data:`STEP_SCATTER` neighbours."""
    return (points[:, None, :] + STEP_SCATTER[None, :, :]).reshape(-1, 2)


class FollowParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    lookahead: float = Field(0.5, gt=0, le=5)  # m, pure-pursuit lookahead
    check_distance: float = Field(0.6, ge=0, le=5)  # m of path ahead the footprint must be safe on
    trust_vision: bool = False  # True: questionable ground is entered unprobed (no probing)
    #: m: the lookahead tried where the path is safe but the step toward the usual carrot is
    #: not (:data:`CLOSE_LOOKAHEAD_M`); null: none (the robot stops before that step)
    close_lookahead: Annotated[float, Field(gt=0, le=5)] | None = CLOSE_LOOKAHEAD_M


class PathDriver:
    """One control step along a path per call: command the rig, or stop when the way ahead is
    unsafe. A step at the same map version, robot state and path repeats the last command
    without recomputing it (nothing it reads has changed, and the robot has learned nothing new
    about unseen ground ahead)."""

    def __init__(self, behaviour: MissionBehaviour, params: FollowParams) -> None:
        self.behaviour = behaviour
        self.params = params
        self._memo = InputsMemo()  # ((forward, yaw rate), status, message, hazard)
        #: What stopped the last step (None: it went on).
        self.hazard: Hazard | None = None
        #: Following a bend with :data:`CLOSE_LOOKAHEAD_M` (set when the usual carrot's step
        #: was unsafe on a safe path; kept until that step is safe again, so the two carrots
        #: cannot turn the robot back and forth).
        self._close = False

    def step(self, points: np.ndarray) -> tuple[Status, str]:
        """RUNNING while moving or turning, FAILURE (with the reason) when it had to stop."""
        services = self.behaviour.services
        state = services.rig.state()
        if not self._memo.holds(services, state, points):
            self._memo.remember(services, state, points, self._compute(points, state))
        command, status, message, self.hazard = self._memo.value
        services.rig.set_velocity(*command)
        return status, message

    def _compute(self, points: np.ndarray, state) -> tuple[tuple[float, float], Status, str, Hazard | None]:
        services = self.behaviour.services
        params = self.params
        limits = services.rig.speed_limits
        speed = min(services.mission.robot.speed, limits.forward)
        dt = services.mission.limits.period
        safety = services.safety

        def pursue(lookahead: float) -> tuple[float, float, np.ndarray]:
            forward, yaw_rate = pursuit_command(state.pose, points, speed, lookahead, max_yaw_rate=limits.yaw_rate)
            # the step itself, not only the path: where this command takes the base in one tick
            # (half and whole); a robot beside its path steps off the checked line
            return forward, yaw_rate, scattered(step_poses(state.pose, forward, yaw_rate, dt))

        forward, yaw_rate, stepped = pursue(params.lookahead)
        if self._close:  # following a bend closely: until the usual carrot's step is safe again
            if forward > 0 and safety.path_problem(stepped) is None:
                self._close = False
            else:
                forward, yaw_rate, stepped = pursue(params.close_lookahead)
        if forward > 0:
            ahead = points_ahead(points, state.pose.xy, params.check_distance,
                                 services.mapper.map.geometry.resolution * 2)
            found = safety.path_problem(np.vstack([stepped, ahead]))
            if (found is not None and found[0] < len(stepped) and not self._close
                    and params.close_lookahead is not None and safety.path_problem(ahead) is None):
                # the path is safe, the step cutting its bend is not: follow the path closely
                self._close = True
                forward, yaw_rate, stepped = pursue(params.close_lookahead)
                found = safety.path_problem(np.vstack([stepped, ahead])) if forward > 0 else None
            ahead = np.vstack([stepped, ahead])
            if found is not None:
                k, problem = found
                point = ahead[k]
                if problem.kind is HazardKind.UNSEEN:
                    safety.note_unseen(point)
                # rotating on the spot keeps the feet where they are: look before stepping,
                # unless the turn would swing the body into relief
                message = f"stopped: {problem} ahead at ({point[0]:.2f}, {point[1]:.2f})"
                body = safety.body_problem(state.pose, 0.0, yaw_rate, dt)
                if body is not None:
                    return (0.0, 0.0), Status.FAILURE, f"{message}; not turning: {body}", problem
                return (0.0, yaw_rate), Status.FAILURE, message, problem
        guarded_forward, guarded_yaw, body = safety.guard(state.pose, forward, yaw_rate, dt)
        if body is not None:
            if guarded_forward == 0.0:
                return (0.0, 0.0), Status.FAILURE, f"stopped: {body}", body
            # only the turn sweeps the body into relief: the straight step, tested for the feet
            found = safety.path_problem(scattered(step_poses(state.pose, guarded_forward, 0.0, dt)))
            if found is not None:
                return (0.0, 0.0), Status.FAILURE, f"stopped: {found[1]} ahead (turning: {body})", found[1]
            return ((guarded_forward, 0.0), Status.RUNNING,
                    f"v={guarded_forward:.2f} m/s, not turning yet: {body}", None)
        return (forward, yaw_rate), Status.RUNNING, f"v={forward:.2f} m/s w={yaw_rate:.2f} rad/s", None


class FollowPath(MissionBehaviour):
    """Follow ``path`` toward the goal (RUNNING); FAILURE when the ground ahead is not safe."""

    Params = FollowParams
    reads = ("path",)

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        self._driver = PathDriver(self, self.params)

    def safety_policy(self) -> SafetyPolicy:
        """``trust_vision`` lets the footprint onto questionable ground no press spoke for."""
        return SafetyPolicy(allow_questionable=self.params.trust_vision)

    def update(self) -> Status:
        path = self.get("path")
        if path is None:
            self.services.rig.stop()
            return self.fail("no path")
        status, self.feedback_message = self._driver.step(path.points)
        return status

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.services.rig.stop()


class ApproachParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    facing: float = Field(0.35, gt=0, le=3.2)  # rad, bearing to the probe point to call it faced
    lookahead: float = Field(0.4, gt=0, le=5)
    check_distance: float = Field(0.5, ge=0, le=5)
    close_lookahead: Annotated[float, Field(gt=0, le=5)] | None = CLOSE_LOOKAHEAD_M  # as follow-path's


AT_STAND = 0.02  # m: this close to the end of its path the robot has arrived (probe planners keep 0.03 m margins)
#: m kept clear beyond the footprint where the robot stops in reach and turns to face a probe
#: point short of its stand: a trot turning on the spot shifts the base by a few centimetres, and
#: a robot stopped with its disk's edge on the region's rim puts its front feet on the patch
#: (the ``nearest`` planner's stands keep the same 0.05 m, ``stand_clearance``).
TURN_CLEARANCE = 0.05


class Approach(MissionBehaviour):
    """Walk to the stand point of ``target`` and face the probe point (RUNNING until then)."""

    Params = ApproachParams
    reads = ("target",)

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        follow = FollowParams(lookahead=self.params.lookahead, check_distance=self.params.check_distance,
                              close_lookahead=self.params.close_lookahead)
        self._driver = PathDriver(self, follow)

    def initialise(self) -> None:
        self._path = None

    def update(self) -> Status:
        services = self.services
        target = self.get("target")
        if target is None:
            return self.fail("no probe target")
        state = services.rig.state()
        xy = state.pose.xy
        point = np.asarray(target.point)
        distance = float(np.linalg.norm(point - xy))
        rmin, rmax = services.mission.probing.reach
        # inside the band itself: the arm accepts 2 cm beyond it, which is for the sway and
        # drift while the robot stops, pauses and leans (stopping on the slack's edge leaves none);
        # short of the stand only with room to turn, else on to the stand the planner chose
        safety = services.safety
        in_band, cramped = rmin <= distance <= rmax, None
        if in_band:
            stand = np.asarray(self._path[-1] if self._path is not None else target.stand, dtype=float)
            if float(np.linalg.norm(stand - xy)) >= AT_STAND:
                cramped = safety.footprint_problem(xy, safety.footprint_radius + TURN_CLEARANCE)
        if in_band and cramped is None:
            bearing = wrap_angle(math.atan2(point[1] - xy[1], point[0] - xy[0]) - state.pose.yaw)
            if abs(bearing) <= self.params.facing:
                services.rig.stop()
                self.feedback_message = f"in reach: {distance:.2f} m"
                return Status.SUCCESS
            rate = turn_rate(bearing, services.rig.speed_limits.yaw_rate)
            body = safety.body_problem(state.pose, 0.0, rate, services.mission.limits.period)
            if body is not None:
                services.rig.stop()
                return self.fail(f"cannot turn to face the probe point: {body}")
            services.rig.set_velocity(0.0, rate)
            self.feedback_message = f"turning to face the probe point ({bearing:.2f} rad)"
            return Status.RUNNING
        if self._path is None or len(self._path) < 2:
            try:
                plan = plan_leaving_lethal(services, services.maps.costmap(), tuple(xy), tuple(target.stand))
            except NoPathError as exc:
                return self.fail(f"stand point unreachable: {exc}")
            except PluginCallError as exc:
                return self.plugin_failed(exc)
            self._path = plan.points
        end = np.asarray(self._path[-1], dtype=float)
        if float(np.linalg.norm(end - xy)) < AT_STAND:
            if in_band:  # sent here to turn, and the ground round it changed since
                return self.fail(f"in reach at ({end[0]:.2f}, {end[1]:.2f}) but no room to turn: {cramped} "
                                 f"within {TURN_CLEARANCE} m of the footprint")
            # where it was sent, yet out of reach: turning on the spot would not bring it closer
            return self.fail(f"at the stand ({end[0]:.2f}, {end[1]:.2f}) but {distance:.2f} m from the probe point "
                             f"(reach {rmin}-{rmax} m)")
        status, self.feedback_message = self._driver.step(self._path)
        if status == Status.FAILURE:
            self._path = None  # replan from here next tick
            # unseen ground ahead is looked at on the next tick; anything else ends the approach
            return Status.RUNNING if self._driver.hazard.kind is HazardKind.UNSEEN else Status.FAILURE
        return status

    def terminate(self, new_status: Status) -> None:
        self.services.rig.stop()


class PauseParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    duration: float = Field(0.6, ge=0, le=30)  # s of mission time standing still
    still_speed: float = Field(0.05, gt=0, le=1)  # m/s below which the base counts as still


class Pause(MissionBehaviour):
    """Stop walking and stand still for ``duration`` s (mission clock) before probing."""

    Params = PauseParams

    def initialise(self) -> None:
        self.services.rig.stop()
        self._since = self.services.now()

    def update(self) -> Status:
        services = self.services
        services.rig.stop()
        if services.rig.state().speed > self.params.still_speed:
            self._since = services.now()
        waited = services.now() - self._since
        if waited >= self.params.duration:
            return Status.SUCCESS
        self.feedback_message = f"standing {waited:.1f}/{self.params.duration:.1f} s"
        return Status.RUNNING


class Stop(MissionBehaviour):
    """Command zero velocity; the legs keep carrying the robot (SUCCESS)."""

    def update(self) -> Status:
        self.services.rig.stop()
        return Status.SUCCESS


class Resume(MissionBehaviour):
    """Clear the probe target after probing so path following takes over again (SUCCESS)."""

    writes = ("target", "region")

    def update(self) -> Status:
        self.bb.target = None
        self.bb.region = None
        return Status.SUCCESS
