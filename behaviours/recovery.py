"""Progress and recovery (Nav2's progress checker and back-up): a robot that stalls backs up
along its own trail and tries again; one that stalls again and again at one place ends the
mission ``stuck`` with the reason, instead of standing there until ``timeout``."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.behaviours.base import MissionBehaviour, Status
from terraprobe.behaviours.motion import scattered, step_poses
from terraprobe.navigation import ProgressChecker, pursuit_command, trail_back, turn_rate, wrap_angle
from terraprobe.rig import ArmPhase
from terraprobe.types import Pose2D


class NoProgressParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    radius: float = Field(0.5, gt=0, le=10)  # m the robot must move ...
    allowance: float = Field(15.0, gt=0, le=600)  # ... within this many s of mission time
    recoveries: int = Field(3, ge=0, le=100)  # recoveries at one place before the mission is stuck


class NoProgress(MissionBehaviour):
    """SUCCESS when the robot has not moved ``radius`` m in ``allowance`` s (a recovery is due),
    FAILURE while it makes progress.

    Time with the arm out of its stowed pose or with no fresh frame in the maps does not count,
    and a new press restarts the clock: probing and waiting for the camera are the plan, not a
    stall. Stalls within 2 ``radius`` m of the last one count toward ``recoveries``; one more
    than that ends the mission ``stuck`` (``services.log.stuck_reason``), naming the last event.
    """

    Params = NoProgressParams

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        self._checker = ProgressChecker(self.params.radius, self.params.allowance)
        self._place: np.ndarray | None = None  # where the current series of stalls began (m)
        self._count = 0
        self._probes = 0

    def update(self) -> Status:
        services = self.services
        params = self.params
        xy = services.rig.state().pose.xy
        now = services.now()
        if len(services.log.probes) != self._probes:
            self._probes = len(services.log.probes)
            self._checker.reset()
        last = services.maps.last_frame_stamp
        blind = last is None or now - last > services.mission.limits.max_frame_age
        busy = blind or services.rig.arm_status().phase != ArmPhase.STOWED
        if self._checker.check(xy, now, busy):
            return self.fail(f"making progress ({self._checker.stalled_for:.1f}/{params.allowance:g} s still)")
        self._checker.reset()
        if self._place is None or float(np.linalg.norm(xy - self._place)) > 2 * params.radius:
            self._place, self._count = np.array(xy, dtype=float), 0
        self._count += 1
        stalled = f"moved less than {params.radius:g} m in {params.allowance:g} s at ({xy[0]:.2f}, {xy[1]:.2f})"
        if self._count > params.recoveries:
            last_event = services.log.events[-1][1] if services.log.events else "none"
            services.log.stuck_reason = f"{stalled} after {params.recoveries} recoveries (last event: {last_event})"
            return self.fail(services.log.stuck_reason)
        services.log.event(f"no progress: {stalled}; recovery {self._count} of {params.recoveries}")
        self.feedback_message = f"stalled: recovery {self._count} of {params.recoveries}"
        return Status.SUCCESS


#: m of straight backing a back-up may use where the body's sweep refuses the trail's turn: a
#: body length and a half; the trail's last steps lie along the heading the robot walked in on.
STRAIGHT_BACK_M = 1.0

#: m: the unseen ground is turned to only when this near after backing up.
FACE_WITHIN_M = 3.0

#: m: a way back shorter than this (the trail lethal just behind the robot) is none: pure
#: pursuit to a point a few centimetres off turns the robot on the spot, and beside a pit the
#: turn swings its feet past the footprint's rim onto it (batch 31415, s002: a 0.07 m way back,
#: a 1.7 rad turn, a fall). The back-up fails instead, and the progress checker ends ``stuck``.
MIN_WAY_BACK_M = 0.2


class BackUpParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    distance: float = Field(0.8, gt=0, le=10)  # m of its own trail to walk back, at least ...
    view_distance: float = Field(1.0, ge=0, le=10)  # ... and on until the unseen ground is this far
    max_distance: float = Field(3.0, gt=0, le=20)  # m of trail at most
    speed: float = Field(0.15, gt=0, le=2)  # m/s, backwards
    lookahead: float = Field(0.15, gt=0, le=5)  # m, pure pursuit on the trail (short: cut no corner)
    facing: float = Field(0.2, gt=0, le=3.2)  # rad: bearing to the unseen ground to call it faced


def back_up_path(trail: np.ndarray, unseen: np.ndarray | None, distance: float, view_distance: float,
                 max_distance: float, lethal: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """The way back (newest first, m) along ``trail``: at least ``distance`` m, and on until a
    point ``view_distance`` m or more from the ``unseen`` ground (m; None: none), within
    ``max_distance`` m of trail. With ``lethal`` (points -> bool per footprint), it ends before
    the first point whose footprint the map now holds lethal, unless the robot stands on such
    ground already (then it ends before lethal ground that follows safe ground: backing out)."""
    path = trail_back(trail, max_distance)
    if len(path) < 2:
        return path
    if lethal is not None:
        bad = lethal(path)
        cut = np.flatnonzero(bad[1:] & ~bad[:-1])  # safe ground, then lethal
        if len(cut):
            path = path[: cut[0] + 1]
        if len(path) < 2:
            return path
    lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    ok = lengths >= min(distance, lengths[-1])
    if unseen is not None:
        ok &= np.linalg.norm(path - unseen, axis=1) >= view_distance
    end = int(np.argmax(ok)) if ok.any() else len(path) - 1
    return path[: end + 1]


class BackUp(MissionBehaviour):
    """Walk backwards along the robot's own trail (``services.safety.trail``), rear first: at least
    ``distance`` m, and on until the ground last found unseen before the feet
    (``services.safety.unseen_at``) is ``view_distance`` m away; then turn to face that ground so the
    camera sees it (RUNNING, then SUCCESS).

    The trail is ground the legs carried the robot over, the one ground known to bear it; so
    the way back is not refused for unseen or unprobed cells. The camera looks ahead and down,
    not at the toes (the rig's camera sees the ground from about 0.7 m before the base): ground
    just before the feet is seen from farther back, facing it. FAILURE with no trail to walk, or
    when it all takes longer than 3 x the way back / ``speed`` + 5 s.
    """

    Params = BackUpParams

    def initialise(self) -> None:
        services = self.services
        params = self.params
        unseen = services.safety.unseen_at
        self._look = None if unseen is None else np.asarray(unseen, dtype=float)
        self._path = back_up_path(np.asarray(services.safety.trail, dtype=float), self._look, params.distance,
                                  params.view_distance, params.max_distance, services.safety.lethal_under)
        length = float(np.linalg.norm(np.diff(self._path, axis=0), axis=1).sum()) if len(self._path) > 1 else 0.0
        self._length = length
        self._since = services.now()
        self._budget = 3.0 * length / params.speed + 5.0
        self._backed = False
        self._straight = 0.0  # m backed straight where a turn was refused (_straight_back)
        # standing on ground the map now holds lethal: the way out crosses such ground
        here = services.safety.trail[-1:] if len(services.safety.trail) else []
        self._backing_out = bool(len(here) and services.safety.lethal_under(np.asarray(here, dtype=float))[0])

    def update(self) -> Status:
        services = self.services
        if len(self._path) < 2:
            services.rig.stop()
            return self.fail("no trail to back up along")
        pose = services.rig.state().pose
        if not self._backed and self._length < MIN_WAY_BACK_M and not len(services.safety.lethal_cells(pose.xy)):
            services.rig.stop()
            return self.fail(f"no way back: {self._length:.2f} m of safe trail behind (at least {MIN_WAY_BACK_M} m)")
        remaining = float(np.linalg.norm(self._path[-1] - pose.xy))
        if services.now() - self._since > self._budget:
            services.rig.stop()
            return self.fail(f"backing up took over {self._budget:.0f} s ({remaining:.2f} m left)")
        if self._backed or remaining < 0.05:
            self._backed = True
            return self._face_unseen(pose)
        # pure pursuit for the robot's rear: the same yaw rate turns both ends alike
        rear = Pose2D(pose.x, pose.y, pose.yaw + np.pi)
        limits = services.rig.speed_limits
        forward, yaw_rate = pursuit_command(rear, self._path, min(self.params.speed, limits.forward),
                                            self.params.lookahead, max_yaw_rate=limits.yaw_rate)
        touching = services.safety.lethal_cells(pose.xy) if self._backing_out else ()
        if len(touching):
            return self._leave_contact(pose, touching, remaining)
        if forward > 0 and not self._backing_out:
            # the trail bears the robot; a step that strays a few centimetres off it must not
            # touch ground the map holds lethal (unseen cells at the trail's rim are not refused:
            # the feet stand well inside the footprint disk that marked the trail)
            step = step_poses(pose, -forward, yaw_rate, services.mission.limits.period)
            if services.safety.lethal_under(scattered(step)).any():
                services.rig.stop()
                return self.fail(f"backing up stopped: lethal ground behind ({remaining:.2f} m left)")
        # the rear swings as the robot turns: a turn that would sweep the body into relief is
        # left out (straight back along the heading it has), and a step that would is refused
        dt = services.mission.limits.period
        backward, yaw_rate, body = services.safety.guard(pose, -forward, yaw_rate, dt)
        if body is not None and backward == 0.0:
            backward = self._straight_back(pose, dt)
            if backward == 0.0:
                services.rig.stop()
                return self.fail(f"backing up stopped: {body} ({remaining:.2f} m left)")
            yaw_rate = 0.0
        services.rig.set_velocity(backward, yaw_rate)
        turning = "" if body is None else f" (not turning: {body})"
        self.feedback_message = f"backing up: {remaining:.2f} m to go{turning}"
        return Status.RUNNING

    def _straight_back(self, pose: Pose2D, dt: float) -> float:
        """Where the trail asks for a turn the body's sweep refuses (relief beside the robot):
        the backwards speed (m/s, negative) that steps straight back instead, away along the
        heading the robot walked in on, until the turn clears; 0 when that step is not safe
        too (the body, or footprints on ground not known safe, :meth:`SafetyMonitor.path_problem`)
        or :data:`STRAIGHT_BACK_M` of it is used up. The trail's last steps were walked in
        along this heading (batch 60606, s002: a turn toward a bend of the trail, 0.45 m from
        a block, was refused 0.11 m before the bend, and the back-up gave up)."""
        services = self.services
        speed = min(self.params.speed, services.rig.speed_limits.forward)
        if self._straight + speed * dt > STRAIGHT_BACK_M + 1e-9:
            return 0.0
        step, _, body = services.safety.guard(pose, -speed, 0.0, dt)
        if body is not None or step == 0.0:
            return 0.0
        if services.safety.path_problem(scattered(step_poses(pose, -speed, 0.0, dt))) is not None:
            return 0.0
        self._straight += speed * dt
        return -speed

    def _leave_contact(self, pose: Pose2D, touching: np.ndarray, remaining: float) -> Status:
        """The footprint's rim on lethal ground (``touching``: flat cell indices): leave it
        straight, backwards when the contact lies ahead and forwards when it lies behind. A turn
        swings the feet round inside the footprint, onto that ground, and the trail's first
        points lie where the contact began (batch 31415, s002: turning, then backing, put the
        feet onto a pit's corner). Stops when that step would touch a lethal cell the footprint
        does not touch now."""
        services = self.services
        geo = services.maps.geometry
        ij = np.column_stack(np.unravel_index(np.asarray(touching), geo.shape))
        contact = geo.cell_to_world(ij).mean(axis=0)
        ahead = math.cos(pose.yaw) * (contact[0] - pose.x) + math.sin(pose.yaw) * (contact[1] - pose.y)
        speed = min(self.params.speed, services.rig.speed_limits.forward) * (-1.0 if ahead >= 0 else 1.0)
        dt = services.mission.limits.period
        end = step_poses(pose, speed, 0.0, dt)[-1]
        if not np.isin(services.safety.lethal_cells(end), touching).all():
            services.rig.stop()
            return self.fail(f"backing out stopped: lethal ground on both sides ({remaining:.2f} m left)")
        step, _, body = services.safety.guard(pose, speed, 0.0, dt)
        if body is not None and step == 0.0:
            services.rig.stop()
            return self.fail(f"backing out stopped: {body} ({remaining:.2f} m left)")
        services.rig.set_velocity(step, 0.0)
        way = "backwards" if speed < 0 else "forwards"
        self.feedback_message = f"leaving lethal ground {way}, straight ({remaining:.2f} m to go)"
        return Status.RUNNING

    def _face_unseen(self, pose: Pose2D) -> Status:
        services = self.services
        look = self._look
        # ground found unseen long ago and far off is not what this stall is about
        if look is not None and float(np.linalg.norm(look - pose.xy)) <= FACE_WITHIN_M:
            bearing = wrap_angle(math.atan2(look[1] - pose.y, look[0] - pose.x) - pose.yaw)
            if abs(bearing) > self.params.facing:
                rate = turn_rate(bearing, services.rig.speed_limits.yaw_rate)
                body = services.safety.body_problem(pose, 0.0, rate, services.mission.limits.period)
                if body is None:
                    services.rig.set_velocity(0.0, rate)
                    self.feedback_message = f"backed up; turning to the unseen ground ({bearing:.2f} rad)"
                    return Status.RUNNING
                services.rig.stop()
                self.feedback_message = f"backed up; not turning to the unseen ground: {body}"
                return Status.SUCCESS
        services.rig.stop()
        self.feedback_message = "backed up"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        self.services.rig.stop()
