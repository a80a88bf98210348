"""The probing arm's motion as a state machine (paper 5.3), advanced by the rig's control ticks.

``AIMING``: the robot leans its trunk towards the target over its planted feet, the yaw joint
turns to the target's bearing and the prismatic stage sets the link length so that the tip will
touch the ground at the target's distance; the pitch hovers just above contact.
``PRESSING``: the pre-defined motion: the pitch joint turns down at a fixed tip speed until first
contact (tip force > ``CONTACT_N``), then on to ``PRESS_TRAVEL`` (m) past the contact, under a
torque limit that makes the tip push at most ``press_factor * f_hard`` (N) (less when that would
lift the robot's far feet, see :func:`tipping_limit`). On rigid ground the motor stalls at that
limit; on soft ground it reaches the travel at ``F = k * travel``; on a crust the tile breaks;
over a pit the tip finds nothing down to ``OVERTRAVEL`` below the ground the feet stand on.
``HOLDING``: the joint makes up what the tip lacks of ``PRESS_TRAVEL`` below its height at contact
in the world frame (the rig's ``travel``, from the tip's pose) and holds it there, where the press
reached its travel (ground that yields; a stalled motor, rigid ground at the force cap, holds its
pose: following there only moves the cap's balance and the held force drifts): a stance on soft
ground gives way as the press unloads the feet nearest the tip and the trunk rises, so the joint's
travel alone leaves the tip short of the depth and reads the ground softer than it is (the same
soft ground must read alike from any stance: ``tests/sim/test_probe.py``). Made up in the hold,
where the motion is slow, not while pressing, where the ground's damping (400 N s/m at the tip's
0.3 m/s: 120 N) lifts the trunk for a moment and chasing it overshoots the depth. ``hold_done`` turns true after ``hold_time`` (s). The caller
reads the force and calls ``retract``: ``RETRACTING`` -> ``STOWED``.
A target outside the reach band (or that the stage cannot reach) gives ``FAULT``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from terraprobe.rig import ArmPhase

PRESS_TRAVEL = 0.03  # m past first contact (the pre-defined motion's depth)
OVERTRAVEL = 0.10  # m below the feet's ground the tip may go when it finds nothing
CONTACT_N = 4.0  # N, first-contact threshold
TIP_SPEED = 0.3  # m/s, tip speed while pressing
HOVER = 0.10  # rad above the predicted contact angle where pressing starts
STOW = (0.0, -0.25, 0.0)  # yaw, pitch, extension (rad, rad, m)
LEAN = 0.20  # m, trunk shift towards the target while probing
SETTLE = 0.3  # s after contact before a stalled press counts as done
TIPPING_MARGIN = 0.95  # fraction of the tipping force the press may use


def tipping_limit(mass: float, com_xy: np.ndarray, feet_xy: np.ndarray, tip_xy: np.ndarray) -> float:
    """The vertical tip force (N) at ``tip_xy`` that would lift the feet away from it: the
    robot pivots about its two feet farthest from the tip (map frame, m; mass kg)."""
    u = tip_xy - com_xy
    n = float(np.linalg.norm(u))
    if n < 1e-6:
        return math.inf
    u /= n
    proj = np.sort((feet_xy - com_xy) @ u)
    back = 0.5 * (proj[0] + proj[1])  # pivot line through the two feet farthest back
    lever_w = -back
    lever_f = n - back
    if lever_w <= 0:
        return 0.0
    return mass * 9.81 * lever_w / lever_f


@dataclass
class ArmCommand:
    """Joint targets (rad, rad, m), the pitch's speed limit (rad/s) and torque limit (N m)."""

    yaw: float
    pitch: float
    ext: float
    pitch_speed: float
    pitch_torque: float


class ProbeArmFSM:
    """Decides the arm's joint commands each control tick from the measured tip force."""

    def __init__(self, base_len: float, max_ext: float, reach: tuple[float, float], f_hard: float,
                 press_factor: float = 1.1, hold_time: float = 1.0) -> None:
        self.base_len = base_len
        self.max_ext = max_ext
        self.reach = (float(reach[0]), float(reach[1]))
        self.f_hard = f_hard
        self.press_factor = press_factor
        self.hold_time = hold_time
        self.phase = ArmPhase.STOWED
        self.detail = ""
        self.target: tuple[float, float] | None = None
        self.cmd = ArmCommand(*STOW, pitch_speed=3.0, pitch_torque=60.0)
        self._t0 = 0.0
        self._contact_t: float | None = None
        self._contact_pitch = 0.0
        self._theta_end = 0.0
        self._len = base_len
        self._dist = 0.0
        self.hold_start: float | None = None
        self._reached = False
        self.press_force_limit = 0.0  # N, what the motor limit lets the tip push

    # --- requests --------------------------------------------------------------------------
    def request(self, target, now: float, base_dist: float) -> None:
        lo, hi = self.reach
        self.target = (float(target[0]), float(target[1]))
        self._contact_t = None
        self.hold_start = None
        self._reached = False  # whether the press reached its travel (the ground yielded)
        if not (lo - 0.02 <= base_dist <= hi + 0.02):
            self.phase = ArmPhase.FAULT
            self.detail = (f"target {base_dist:.2f} m from the base is out of reach "
                           f"[{lo:.2f}, {hi:.2f}] m")
            return
        self.phase = ArmPhase.AIMING
        self.detail = "aiming"
        self._t0 = now

    def retract(self, now: float) -> None:
        if self.phase not in (ArmPhase.STOWED, ArmPhase.RETRACTING):
            self.phase = ArmPhase.RETRACTING
            self.detail = "retracting"
            self._t0 = now
            self.cmd = ArmCommand(*STOW, pitch_speed=3.0, pitch_torque=60.0)

    @property
    def active(self) -> bool:
        return self.phase not in (ArmPhase.STOWED, ArmPhase.FAULT)

    @property
    def contact(self) -> bool:
        """Whether the current press has met the ground."""
        return self._contact_t is not None

    @property
    def hold_done(self) -> bool:
        return self.phase is ArmPhase.HOLDING and self.hold_start is not None

    # --- the tick ----------------------------------------------------------------------------
    def tick(self, now: float, q: tuple[float, float, float], qd_pitch: float, force: float,
             geometry, lean_done: bool, tipping: float, travel: float | None = None) -> None:
        """``q``: measured (yaw, pitch, ext); ``geometry``: (bearing rad in the trunk frame,
        horizontal distance from the shoulder m, shoulder height above the feet's ground m,
        the trunk's downward tilt along the bearing rad); ``travel``: how far (m) the tip has
        gone down past its first contact in the world frame (None: not known, the joint's own
        travel stands for it)."""
        ph = self.phase
        if ph is ArmPhase.AIMING:
            bearing, dist, height, tilt = geometry
            h = height - 0.02  # tip centre is one tip radius above the ground at contact
            length = math.hypot(dist, h)
            ext = length - self.base_len
            if not (0.0 <= ext <= self.max_ext):
                self.phase = ArmPhase.FAULT
                self.detail = f"arm cannot reach {dist:.2f} m at {height:.2f} m below the shoulder"
                return
            theta_c = math.atan2(h, dist) - tilt  # joint angle: world angle less the trunk's tilt
            self._len, self._dist = length, dist
            self._theta_end = math.asin(min((h + OVERTRAVEL) / length, 0.999)) - tilt
            self.cmd = ArmCommand(bearing, theta_c - HOVER, ext, 4.0, 60.0)
            err = (abs(_wrap(q[0] - bearing)), abs(q[1] - (theta_c - HOVER)), abs(q[2] - ext))
            if lean_done and err[0] < 0.02 and err[1] < 0.03 and err[2] < 0.004:
                f_max = min(self.press_factor * self.f_hard, TIPPING_MARGIN * tipping)
                self.press_force_limit = f_max
                self.cmd = ArmCommand(bearing, self._theta_end, ext, TIP_SPEED / max(dist, 0.1), f_max * dist)
                self.phase = ArmPhase.PRESSING
                self.detail = "pressing"
                self._t0 = now
        elif ph is ArmPhase.PRESSING:
            if self._contact_t is None and force > CONTACT_N:
                self._contact_t = now
                self._contact_pitch = q[1]
                d = max(self._dist, 0.1)
                self.cmd.pitch = min(q[1] + PRESS_TRAVEL / d, self._theta_end)
                self.detail = "contact"
            done = False
            if self._contact_t is not None:
                reached = abs(q[1] - self.cmd.pitch) < 0.003
                stalled = now - self._contact_t > SETTLE and abs(qd_pitch) < 0.05
                done = reached or stalled or now - self._contact_t > 1.0
                self._reached = reached
            else:
                done = q[1] >= self._theta_end - 0.01 or (now - self._t0 > 0.5 and abs(qd_pitch) < 0.02)
                if done:
                    self.detail = "no contact"
            if done or now - self._t0 > 2.5:
                self.phase = ArmPhase.HOLDING
                self._t0 = now
        elif ph is ArmPhase.HOLDING:
            if self._reached:
                self._follow_depth(q[1], travel)
            if self.hold_start is None and now - self._t0 >= self.hold_time:
                self.hold_start = now
                self.detail = "hold complete"
        elif ph is ArmPhase.RETRACTING:
            err = (abs(_wrap(q[0] - STOW[0])), abs(q[1] - STOW[1]), abs(q[2] - STOW[2]))
            if lean_done and err[0] < 0.03 and err[1] < 0.03 and err[2] < 0.005:
                self.phase = ArmPhase.STOWED
                self.detail = ""

    def _follow_depth(self, pitch: float, travel: float | None) -> None:
        """Turn the pitch target on by what the tip still lacks of ``PRESS_TRAVEL`` (m) below
        its contact height (``travel``, m, world frame): the trunk rises as the stance gives way,
        and the joint must make it up. Never back: a tip past the depth (a crust that broke)
        stays where the press took it."""
        if travel is None or not math.isfinite(travel) or travel >= PRESS_TRAVEL:
            return
        want = pitch + (PRESS_TRAVEL - travel) / max(self._dist, 0.1)
        self.cmd.pitch = min(max(self.cmd.pitch, want), self._theta_end)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi
