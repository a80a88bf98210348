"""The authoring kit: what a test of a behaviour, a tree or a plugin needs, and nothing more.

* :class:`FakeRig`: a :class:`terraprobe.rig.Rig` with every capability, kinematic and
  deterministic. A unicycle base that carries out each velocity command until its deadline,
  clipped to its speed limits, and stands still while the arm is out; a camera that renders a
  flat ground plane by ray casting (:class:`FlatGroundCamera`), or frames the test scripts; an
  arm that aims, presses and holds, and reads the force a function of the target point gives;
  ground truth from the scene's :class:`ScriptedPatch` list. Every time is on its own mission
  clock, which moves only with :meth:`FakeRig.step` (or :meth:`FakeRig.set_time`).
* :func:`make_mission`, :func:`make_costmap`, :func:`make_services`: a minimal valid mission,
  a hand-made costmap, and :class:`terraprobe.services.MissionServices` whose costmap is the
  test's own when it gives one.
* :func:`make_context`, :func:`build_behaviour`, :func:`build_tree`, :func:`write`,
  :func:`read`: a :class:`terraprobe.plugins_api.PluginContext` that carries the services (a
  :class:`MissionBehaviour` needs them to set up), a behaviour or tree built and set up from a
  registered name, a class or an inline tree, and blackboard access in the context's namespace
  (each context has its own, so tests never see each other's keys).
* :func:`ticks`: tick a behaviour or tree a number of times, stepping the fake rig's clock by
  one tick period after each, and compare the statuses (and feedback) with an expected table;
  a mismatch fails with the whole table, expected beside what happened.
* :func:`run_mission`: a whole mission through :class:`terraprobe.runner.MissionRunner`.

The kit is part of the core: it imports neither the simulator nor a built-in plugin (it reaches
them, like the runner, through the plugin registry).

Frames and units as everywhere in terraprobe (REP 103/105, SI): positions in m, angles in rad,
speeds in m/s and rad/s, forces in N, times in s of mission clock.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import py_trees

from terraprobe.mapping import mapper_for
from terraprobe.plugin_manager import Registry, load_registry
from terraprobe.plugins_api import PluginContext
from terraprobe.rig import ArmPhase, ArmStatus, Footprint, GroundTruth, Rig, SpeedLimits
from terraprobe.schema import Mission, RigSections
from terraprobe.services import MissionServices
from terraprobe.terrain.costmap import Costmap
from terraprobe.terrain.grid import GridGeometry
from terraprobe.terrain.projection import depth_sigma, optical_pose
from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, Fall, ForceSample, Pose2D, RGBDFrame, RobotState

__all__ = [
    "FAR_RGB",
    "GROUND_RGB",
    "HARD_GROUND_N",
    "TRUE_LABELS",
    "ArmTiming",
    "FakeRig",
    "FlatGroundCamera",
    "ScriptedPatch",
    "TickRow",
    "build_behaviour",
    "build_tree",
    "default_registry",
    "make_context",
    "make_costmap",
    "make_mission",
    "make_services",
    "read",
    "run_mission",
    "ticks",
    "write",
]

#: RGB of plain ground in the fake camera: a grey brown (hue 30 deg, saturation 0.25) that the
#: built-in ``hsv`` segmenter and the example's ``threshold`` segmenter both leave unlabelled.
GROUND_RGB: tuple[int, int, int] = (128, 112, 96)
#: RGB of a pixel whose ray meets no ground (above the horizon): neutral grey, no class's colour.
FAR_RGB: tuple[int, int, int] = (200, 200, 200)
#: The override that hands a mission the true labels (``oracle``) instead of the segmenter it
#: names. The bundled missions run a real one (``learned`` or ``hsv``); a test of mechanics that
#: perception does not touch (a plugin fault, the tree's lifecycle, the runner's files) pins
#: this, so that what it checks neither waits on the network nor moves with its mistakes.
TRUE_LABELS = "plugins.segmenter.use=oracle"
#: N: what a press reads on plain hard ground by default, about what the pybullet arm pushes
#: (1.1 x the default f_hard of 100 N): C = 0.
HARD_GROUND_N = 110.0
#: m of slack beyond each end of the reach band the fake arm accepts (as the pybullet arm does).
REACH_SLACK_M = 0.02
#: s: the longest stretch the base is integrated over in one piece (one tick at 5 Hz).
MOTION_STEP_S = 0.2
#: s: how near a phase boundary of the fake arm the clock counts as on it.
TIME_EPS_S = 1e-9
#: s of tip samples the fake arm keeps.
SAMPLE_MEMORY_S = 30.0


# --------------------------------------------------------------------------------------------
# the scene
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ScriptedPatch:
    """A box of ground that looks and presses differently: what the fake camera paints there
    (``rgb``, 0-255), what a press on it reads (``force_n``, N), and its ground truth
    (``cover``: none | plants | water, ``ground``: hard | soft | collapsible | pit). A base whose
    centre enters ``collapsible`` or ``pit`` ground falls. ``box`` is (xmin, ymin, xmax, ymax) in
    m, map frame; boundaries count as inside."""

    name: str
    box: tuple[float, float, float, float]
    rgb: tuple[int, int, int] = (40, 160, 50)
    force_n: float = HARD_GROUND_N
    cover: str = "plants"
    ground: str = "hard"

    def contains(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Vectorised: whether (x, y) (m) lies inside the box."""
        x0, y0, x1, y1 = self.box
        x, y = np.asarray(x), np.asarray(y)
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)


@dataclass(frozen=True)
class FlatGroundCamera:
    """A pinhole RGB-D camera over the flat ground plane z = 0, rendered by ray casting.

    ``mount`` is the optical centre in the base frame (x forward, y left, z up from the ground;
    m), ``pitch`` the tilt below the horizon (rad). The intrinsics follow the field of view:
    ``fx = width / 2 / tan(hfov / 2)``, ``fy = height / 2 / tan(vfov / 2)``, and the principal
    point ``(cx, cy) = (width / 2, height / 2)`` in pixel-index coordinates, so the pixel
    ``(height // 2, width // 2)`` of an even-sized image looks along the optical axis. A pixel's
    depth (m along the optical axis) is where its ray meets the ground: for the centre pixel of
    a camera ``h`` m up, pitched ``theta`` down, ``h / sin(theta)``. Rays that meet no ground
    within ``[min_range, max_range]`` read 0 (no return) and are painted ``far_rgb``.

    ``depth_noise`` adds the D435 depth error of :func:`terraprobe.terrain.projection.depth_sigma`
    (times ``noise_scale``), drawn from a generator keyed by ``seed`` and the frame's stamp: the
    same stamp gives the same frame, and no two frames repeat bit for bit (a frozen stream is
    what the ``perceive`` behaviour refuses)."""

    width: int = 64
    height: int = 48
    hfov_deg: float = 69.0
    vfov_deg: float = 42.0
    mount: tuple[float, float, float] = (0.33, 0.0, 0.45)
    pitch: float = math.radians(30.0)
    min_range: float = 0.2
    max_range: float = 6.0
    depth_noise: bool = True
    noise_scale: float = 1.0
    seed: int = 0
    far_rgb: tuple[int, int, int] = FAR_RGB

    @property
    def intrinsics(self) -> CameraIntrinsics:
        fx = self.width / 2.0 / math.tan(math.radians(self.hfov_deg) / 2.0)
        fy = self.height / 2.0 / math.tan(math.radians(self.vfov_deg) / 2.0)
        return CameraIntrinsics(fx, fy, self.width / 2.0, self.height / 2.0, self.width, self.height,
                                self.min_range, self.max_range)

    def pose(self, base: Pose2D) -> np.ndarray:
        """The 4x4 map <- optical pose of the camera on a base at ``base``."""
        mx, my, mz = self.mount
        c, s = math.cos(base.yaw), math.sin(base.yaw)
        position = np.array([base.x + c * mx - s * my, base.y + s * mx + c * my, mz])
        return optical_pose(position, base.yaw, self.pitch)

    def render(self, base: Pose2D, stamp: float,
               paint: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]) -> RGBDFrame:
        """The frame seen from ``base`` at ``stamp`` (s). ``paint(x, y)`` gives the (N, 3) uint8
        colour and (N,) uint8 class index of ground points (m)."""
        intr = self.intrinsics
        pose = self.pose(base)
        u = (np.arange(intr.width) - intr.cx) / intr.fx
        v = (np.arange(intr.height) - intr.cy) / intr.fy
        rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((1, 1))), axis=-1)  # (H, W, 3)
        world = rays @ pose[:3, :3].T  # map-frame direction per unit of depth
        height = float(pose[2, 3])
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = np.where(world[..., 2] < 0, -height / world[..., 2], np.inf)
        if self.depth_noise:
            rng = np.random.default_rng((int(self.seed), int(round(stamp * 1000.0))))
            finite = np.isfinite(depth)
            depth[finite] += rng.normal(0.0, 1.0, int(finite.sum())) * depth_sigma(depth[finite]) * self.noise_scale
        hit = np.isfinite(depth) & (depth >= self.min_range) & (depth <= self.max_range)
        rgb = np.empty((intr.height, intr.width, 3), dtype=np.uint8)
        rgb[...] = self.far_rgb
        truth = np.zeros((intr.height, intr.width), dtype=np.uint8)
        if hit.any():
            t = depth[hit]
            x = pose[0, 3] + t * world[..., 0][hit]
            y = pose[1, 3] + t * world[..., 1][hit]
            rgb[hit], truth[hit] = paint(x, y)
        depth = np.where(hit, depth, 0.0).astype(np.float32)
        return RGBDFrame(rgb, depth, intr, pose, float(stamp), truth)


@dataclass(frozen=True)
class ArmTiming:
    """How long the fake arm takes (s): yawing to the target (``aim``), pressing down (``press``;
    the force rises linearly from 0 to the target's), retracting (``retract``); and how long it
    holds before its detail reads ``"hold complete"`` (``hold_complete``). ``sample_hz`` is the
    rate of its raw tip samples (Hz)."""

    aim: float = 0.5
    press: float = 0.5
    retract: float = 0.5
    hold_complete: float = 1.0
    sample_hz: float = 100.0


@dataclass
class _Press:
    """One press of the fake arm: where, from when (s), what it reads (N), and when it was
    told to retract (s) or why it faulted."""

    target: tuple[float, float]
    start: float
    force_n: float
    retract_at: float | None = None
    fault: str | None = None


# --------------------------------------------------------------------------------------------
# the fake rig
# --------------------------------------------------------------------------------------------
class FakeRig(Rig):
    """A kinematic robot with every capability of :class:`terraprobe.rig.Rig`, deterministic
    and on its own mission clock (starts at 0 s).

    Base: a unicycle. ``set_velocity(forward, yaw_rate, deadline)`` clips to ``speed_limits``
    and holds until ``deadline`` (default now + :data:`terraprobe.rig.COMMAND_TIMEOUT_S`); past it
    the base stands still. While the arm is out of ``stowed`` commands are refused (the base
    never walks with the arm out) and :meth:`arm_probe` stops it. :meth:`step` integrates each
    stretch of constant command in pieces of at most :data:`MOTION_STEP_S` with the midpoint
    heading (exact for straight lines and turns on the spot; the rule the path follower predicts
    its steps with): 0.4 m/s for 1 s moves the base 0.4 m.

    Camera: ``frames`` when given (a sequence returned in turn, its last frame repeated, or a
    callable ``frames(rig) -> RGBDFrame``), else ``camera`` (a :class:`FlatGroundCamera`) over
    the ``patches``. Asked twice at one time, it returns the same frame.

    Arm: within ``reach`` (m from the base centre, 0.02 m of slack either way) it goes
    ``aiming`` -> ``pressing`` -> ``holding`` on the ``timing`` (:class:`ArmTiming`), then
    ``retracting`` -> ``stowed`` after :meth:`arm_retract`; out of reach, ``fault``. Raw tip
    samples read 0 N while aiming and retracting and the target's force while holding:
    ``force_at(x, y)`` (N) when given, else the force of the last patch holding the target, else
    ``ground_force_n``. ``ArmStatus.travel`` is None (the fake arm cannot tell).

    Ground truth: the patch under a point (``GroundTruth(None, "none", "hard")`` elsewhere); with
    ``truth=False`` None everywhere, as on a real robot. A fall (latched) comes from
    ``falls_at(x, y) -> reason or None`` when given, else from a base centre in a
    ``collapsible`` or ``pit`` patch.

    Test helpers beyond the Rig: :attr:`command` (the command in force), :meth:`place`,
    :meth:`set_time`, :attr:`pose`.
    """

    def __init__(
        self,
        start: Sequence[float] = (0.0, 0.0, 0.0),
        *,
        footprint: Footprint = Footprint(0.3, 0.65, 0.32),
        speed_limits: SpeedLimits = SpeedLimits(1.0, 0.8),
        reach: Sequence[float] = (0.4, 0.7),
        peak_foot_load: float = 120.0,
        trunk_height: float = 0.45,
        camera: FlatGroundCamera | None = None,
        frames: Sequence[RGBDFrame] | Callable[["FakeRig"], RGBDFrame] | None = None,
        patches: Sequence[ScriptedPatch] = (),
        ground_rgb: Sequence[int] = GROUND_RGB,
        ground_force_n: float = HARD_GROUND_N,
        force_at: Callable[[float, float], float] | None = None,
        timing: ArmTiming = ArmTiming(),
        truth: bool = True,
        falls_at: Callable[[float, float], str | None] | None = None,
    ) -> None:
        x, y, yaw = (float(v) for v in (tuple(start) + (0.0,) * 3)[:3])
        self._pose = Pose2D(x, y, yaw)
        self._time = 0.0
        self._footprint = footprint
        self._limits = speed_limits
        self.reach = (float(reach[0]), float(reach[1]))
        self._peak = float(peak_foot_load)
        self.trunk_height = float(trunk_height)
        self.camera = camera if camera is not None else FlatGroundCamera()
        self._frames = frames if callable(frames) or frames is None else list(frames)
        self.patches = tuple(patches)
        self.ground_rgb = tuple(int(c) for c in ground_rgb)
        self.ground_force_n = float(ground_force_n)
        self._force_at = force_at
        self.timing = timing
        self.truth = truth
        self._falls_at = falls_at
        #: The command in force, (forward m/s, yaw rate rad/s) after clipping; None before any.
        self.command: tuple[float, float] | None = None
        self._deadline = -math.inf  # mission time (s) the command holds until
        self._speed = 0.0  # m/s, planar speed over the last step
        self._fall: Fall | None = None
        self._presses: list[_Press] = []
        self._frame: RGBDFrame | None = None
        self._frame_time = -math.inf  # mission time (s) the last frame was asked at
        self._frame_index = 0
        self.closed = False

    # --- clock ----------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time

    def set_time(self, t: float) -> None:
        """Move the clock to ``t`` s without moving the base (a test that places the robot by
        hand between ticks); the arm's phase follows the clock."""
        self._time = float(t)

    def step(self, duration: float) -> None:
        """Advance ``duration`` s: carry out the command in force until its deadline, then stand."""
        remaining = float(duration)
        moved = 0.0
        while remaining > 0.0:
            active = self.command is not None and self._time < self._deadline - 1e-12
            if not active:  # standing: the rest of the step at once
                self._time += remaining
                break
            dt = min(remaining, MOTION_STEP_S, self._deadline - self._time)
            forward, yaw_rate = self.command
            heading = self._pose.yaw + yaw_rate * dt / 2.0
            self._pose = Pose2D(self._pose.x + forward * dt * math.cos(heading),
                                self._pose.y + forward * dt * math.sin(heading),
                                self._pose.yaw + yaw_rate * dt)
            moved += abs(forward) * dt
            self._time += dt
            remaining -= dt
        self._speed = moved / duration if duration > 0 else 0.0
        if self._fall is None:
            reason = self._falls(self._pose.x, self._pose.y)
            if reason is not None:
                self._fall = Fall(self._time, reason, (self._pose.x, self._pose.y))

    # --- base -----------------------------------------------------------------------------
    @property
    def footprint(self) -> Footprint:
        return self._footprint

    @property
    def speed_limits(self) -> SpeedLimits:
        return self._limits

    @property
    def peak_foot_load(self) -> float:
        return self._peak

    @property
    def pose(self) -> Pose2D:
        """The base's pose in the map frame."""
        return self._pose

    def place(self, x: float, y: float, yaw: float | None = None) -> None:
        """Put the base at (``x``, ``y``) m, heading ``yaw`` rad (None: keep it)."""
        self._pose = Pose2D(float(x), float(y), self._pose.yaw if yaw is None else float(yaw))

    def state(self) -> RobotState:
        return RobotState(self._pose, self.trunk_height, 0.0, 0.0, self._speed, self._time)

    def set_velocity(self, forward: float, yaw_rate: float, deadline: float | None = None) -> None:
        if self.arm_status().phase is not ArmPhase.STOWED:
            return  # never walk with the arm out
        self.command = self._limits.clip(float(forward), float(yaw_rate))
        self._deadline = self.command_deadline(deadline)

    def stop(self) -> None:
        self.command = (0.0, 0.0)
        self._deadline = math.inf

    def fall(self) -> Fall | None:
        return self._fall

    def _falls(self, x: float, y: float) -> str | None:
        if self._falls_at is not None:
            return self._falls_at(x, y)
        patch = self._patch_at(x, y)
        if patch is not None and patch.ground in ("collapsible", "pit"):
            return f"stepped into {patch.name} ({patch.ground})"
        return None

    # --- camera ---------------------------------------------------------------------------
    def frame(self) -> RGBDFrame:
        if self._frame is not None and self._frame_time == self._time:
            return self._frame  # asked again at the same time
        if callable(self._frames):
            frame = self._frames(self)
        elif self._frames is not None:
            if not self._frames:
                raise RuntimeError("FakeRig: the scripted frame list is empty")
            frame = self._frames[min(self._frame_index, len(self._frames) - 1)]
        else:
            frame = self.camera.render(self._pose, self._time, self.paint)
        self._frame_index += 1
        self._frame, self._frame_time = frame, self._time
        return frame

    def paint(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) uint8 colour and (N,) uint8 class index of the ground at points (x, y) (m):
        ``ground_rgb`` and class 0, overpainted by each patch in turn."""
        rgb = np.empty((len(x), 3), dtype=np.uint8)
        rgb[:] = self.ground_rgb
        cls = np.zeros(len(x), dtype=np.uint8)
        for patch in self.patches:
            inside = patch.contains(x, y)
            rgb[inside] = patch.rgb
            cls[inside] = SEMANTIC_CLASSES.index(patch.cover) if patch.cover in SEMANTIC_CLASSES else 0
        return rgb, cls

    # --- arm ------------------------------------------------------------------------------
    def arm_reach(self) -> tuple[float, float]:
        return self.reach

    def force_on(self, x: float, y: float) -> float:
        """What a press at (x, y) (m) reads once held (N)."""
        if self._force_at is not None:
            return float(self._force_at(x, y))
        patch = self._patch_at(x, y)
        return self.ground_force_n if patch is None else float(patch.force_n)

    def arm_probe(self, target: tuple[float, float]) -> None:
        tx, ty = float(target[0]), float(target[1])
        self.stop()
        if self._presses and self._presses[-1].retract_at is None:
            self._presses[-1].retract_at = self._time  # a new press ends the last one
        distance = math.hypot(tx - self._pose.x, ty - self._pose.y)
        lo, hi = self.reach
        fault = None
        if not lo - REACH_SLACK_M <= distance <= hi + REACH_SLACK_M:
            fault = f"target {distance:.2f} m from the base, outside the reach band {lo:.2f}-{hi:.2f} m"
        self._presses.append(_Press((tx, ty), self._time, self.force_on(tx, ty), fault=fault))
        self._presses = [p for p in self._presses
                         if p.retract_at is None or p.retract_at + self.timing.retract > self._time - SAMPLE_MEMORY_S]

    def arm_retract(self) -> None:
        press = self._presses[-1] if self._presses else None
        if press is not None and press.retract_at is None:
            press.retract_at = self._time

    def _phase(self, press: _Press | None, t: float) -> ArmPhase:
        """The phase at mission time ``t`` (s); a phase ends at its boundary to within
        :data:`TIME_EPS_S` (clocks summed from steps of 0.1 s miss whole seconds by 1e-16)."""
        t = t + TIME_EPS_S
        if press is None or t < press.start:
            return ArmPhase.STOWED
        if press.fault is not None:
            return ArmPhase.FAULT if press.retract_at is None or t < press.retract_at else ArmPhase.STOWED
        if press.retract_at is not None and t >= press.retract_at:
            return ArmPhase.RETRACTING if t < press.retract_at + self.timing.retract else ArmPhase.STOWED
        elapsed = t - press.start
        if elapsed < self.timing.aim:
            return ArmPhase.AIMING
        if elapsed < self.timing.aim + self.timing.press:
            return ArmPhase.PRESSING
        return ArmPhase.HOLDING

    def arm_status(self) -> ArmStatus:
        press = self._presses[-1] if self._presses else None
        phase = self._phase(press, self._time)
        if phase is ArmPhase.STOWED:
            c, s = math.cos(self._pose.yaw), math.sin(self._pose.yaw)
            return ArmStatus(phase, (self._pose.x + 0.3 * c, self._pose.y + 0.3 * s, 0.3))
        x, y = press.target
        if phase is ArmPhase.FAULT:
            return ArmStatus(phase, (self._pose.x, self._pose.y, 0.3), press.fault or "")
        if phase is ArmPhase.PRESSING:
            frac = min(max((self._time - press.start - self.timing.aim) / self.timing.press, 0.0), 1.0)
            return ArmStatus(phase, (x, y, 0.1 * (1.0 - frac)))
        if phase is ArmPhase.HOLDING:
            held = self._time - press.start - self.timing.aim - self.timing.press
            done = held + TIME_EPS_S >= self.timing.hold_complete
            return ArmStatus(phase, (x, y, 0.0), "hold complete" if done else "")
        return ArmStatus(phase, (x, y, 0.1))

    def _force_at_stamp(self, press: _Press, t: float) -> float:
        phase = self._phase(press, t)
        if phase is ArmPhase.PRESSING:
            return press.force_n * min(max((t - press.start - self.timing.aim) / self.timing.press, 0.0), 1.0)
        return press.force_n if phase is ArmPhase.HOLDING else 0.0

    def tip_samples(self, since: float) -> list[ForceSample]:
        out: list[ForceSample] = []
        period = 1.0 / self.timing.sample_hz
        for press in self._presses:
            if press.fault is not None:
                continue
            end = self._time if press.retract_at is None else min(self._time, press.retract_at + self.timing.retract)
            first = max(1, int(math.floor((since - press.start) / period + 1e-9)) + 1)
            last = int(math.floor((end - press.start) / period + 1e-9))
            for k in range(first, last + 1):
                t = press.start + k * period
                if t > since:
                    out.append(ForceSample(t, self._force_at_stamp(press, t), True))
        return out

    # --- ground truth ---------------------------------------------------------------------
    def _patch_at(self, x: float, y: float) -> ScriptedPatch | None:
        for patch in reversed(self.patches):  # later patches lie over earlier ones
            if bool(patch.contains(x, y)):
                return patch
        return None

    def ground_truth(self, x: float, y: float) -> GroundTruth | None:
        if not self.truth:
            return None
        patch = self._patch_at(x, y)
        return GroundTruth(None, "none", "hard") if patch is None else GroundTruth(patch.name, patch.cover, patch.ground)

    def close(self) -> None:
        self.closed = True


# --------------------------------------------------------------------------------------------
# missions, costmaps, services
# --------------------------------------------------------------------------------------------
def make_mission(bounds: Sequence[float] = (-1.0, -2.0, 9.0, 2.0), goal: Sequence[float] | None = None,
                 start: Sequence[float] = (0.0, 0.0, 0.0), **keys: Any) -> Mission:
    """A minimal valid mission named ``kit``: the map's extent ``bounds`` (xmin, ymin, xmax,
    ymax; m; what a simulated rig's world states, here :class:`KitExtent`), the robot at ``start`` (x, y m, yaw rad), the goal at ``goal`` (m; default
    0.5 m inside the far x edge, half-way across), every other key its default. ``keys`` are
    more top-level mission keys (``probing={"reach": [0.4, 0.8]}``, ``plugins=...``), validated
    as in a mission file."""
    x0, y0, x1, y1 = (float(v) for v in bounds)
    if goal is None:
        goal = (x1 - 0.5, 0.5 * (y0 + y1))
    data: dict[str, Any] = {
        "terraprobe": 1, "name": "kit",
        "robot": {"start": [float(v) for v in start]}, "goal": {"position": [float(goal[0]), float(goal[1])]},
    }
    for key, value in keys.items():
        if isinstance(value, Mapping) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return Mission.model_validate(data).attach_rig_sections(KitExtent(extent=(x0, y0, x1, y1)))


class KitExtent(RigSections):
    """The rig keys of a kit mission: only the map's extent (xmin, ymin, xmax, ymax; m)."""

    extent: tuple[float, float, float, float]

    def map_bounds(self) -> tuple[float, float, float, float]:
        return self.extent


def make_costmap(cost: np.ndarray | float = 1.0, *, bounds: Sequence[float] | None = None, resolution: float = 0.05,
                 origin: Sequence[float] = (0.0, 0.0)) -> Costmap:
    """A hand-made costmap: per-metre ``cost`` per cell (an (nx, ny) array, or one value over the
    grid of ``bounds``), ``inf`` lethal; nothing unknown or questionable. The grid has its corner
    at ``origin`` (m) or at the corner of ``bounds``, and ``resolution`` m cells."""
    if np.ndim(cost) == 0:
        if bounds is None:
            raise ValueError("make_costmap: give a cost array, or bounds for a uniform cost")
        geo = GridGeometry.from_bounds(tuple(float(v) for v in bounds), resolution)
        grid = np.full(geo.shape, float(cost), dtype=np.float32)
    else:
        grid = np.asarray(cost, dtype=np.float32).copy()
        corner = (float(bounds[0]), float(bounds[1])) if bounds is not None else (float(origin[0]), float(origin[1]))
        geo = GridGeometry(corner, float(resolution), grid.shape)
    none = np.zeros(geo.shape, dtype=bool)
    return Costmap(geo, grid, ~np.isfinite(grid), none, none.copy())


def make_services(costmap: Costmap | None = None, *, rig: Rig | None = None, mission: Mission | None = None,
                  seen: bool = False, segmenter: Any = None, path_planner: Any = None, probe_planner: Any = None,
                  force_sensor: Any = None) -> MissionServices:
    """Mission services for a behaviour unit test.

    ``costmap``: the planners' view, the test's own (``services.maps.costmap()`` returns it);
    without one the services derive it from the map as in a run. ``mission``: default a
    :func:`make_mission` over the costmap's bounds and resolution (or its own default bounds).
    ``rig``: default a :class:`FakeRig` at the mission's start. ``seen``: every map cell
    observed, flat (elevation 0) and traversable, and none counted as stood on, so a test's
    own changes are all the safety layer holds; else a fresh map with the ground about the
    start counted as stood on, as at the start of a run. The plugins default to None."""
    if mission is None:
        if costmap is not None:
            geo = costmap.geometry
            mission = make_mission(geo.bounds, terrain={"resolution": geo.resolution})
        else:
            mission = make_mission()
    if rig is None:
        rig = FakeRig(mission.robot.start)
    mapper = mapper_for(mission)
    if seen:
        mapper.observed[...] = True
        mapper.map["elevation"][...] = 0.0
        mapper.map["traversability"][...] = 1.0
    services = MissionServices(mission=mission, rig=rig, mapper=mapper, segmenter=segmenter, path_planner=path_planner,
                               probe_planner=probe_planner, force_sensor=force_sensor)
    if costmap is not None:  # the planners read this one; the safety layer is still the map's
        services.maps.costmap = lambda: costmap  # type: ignore[method-assign]
    if seen:
        services.maps.stood_on[...] = False
        services.maps.invalidate()
    return services


# --------------------------------------------------------------------------------------------
# contexts, behaviours, trees, the blackboard
# --------------------------------------------------------------------------------------------
_NAMESPACES = itertools.count(1)


@functools.lru_cache(maxsize=2)
def default_registry(autoload: bool = False) -> Registry:
    """The registry the kit builds by name from (cached): the built-ins, and with ``autoload``
    the installed plugins too. Pass your own (``load_registry(plugins=[my_module])``) to build
    your plugin's components before it is installed."""
    return load_registry(autoload=autoload)


def make_context(services: MissionServices | None = None, *, mission: Mission | None = None, rig: Rig | None = None,
                 registry: Registry | None = None, seed: int = 0, blackboard: str | None = None,
                 extras: Mapping[str, Any] | None = None) -> PluginContext:
    """A :class:`PluginContext` for a unit test: ``services`` (their mission and rig unless
    given), ``clock`` reading the rig's time, a ``rng`` seeded with ``seed``, and a blackboard
    namespace of its own (``/kit/<n>``, so tests never see each other's keys). Without services a
    :class:`MissionBehaviour` cannot set up; a component that needs only the mission or the rig
    gets them without."""
    if services is not None:
        mission = mission if mission is not None else services.mission
        rig = rig if rig is not None else services.rig
    clock = (lambda: rig.time) if rig is not None else (lambda: 0.0)
    return PluginContext(mission=mission, seed=seed, rig=rig, rng=np.random.default_rng(seed), clock=clock,
                         services=services, blackboard=blackboard or f"/kit/{next(_NAMESPACES)}",
                         registry=registry, extras=dict(extras or {}))


def build_behaviour(behaviour: str | type[py_trees.behaviour.Behaviour], params: Any = None, *,
                    context: PluginContext | None = None, services: MissionServices | None = None,
                    name: str | None = None, registry: Registry | None = None) -> py_trees.behaviour.Behaviour:
    """A behaviour built and set up: by registered name (its ``with:`` ``params`` validated as in
    a mission; from ``registry``, default :func:`default_registry`) or by class
    (``cls(name, params, context)``). ``context`` defaults to :func:`make_context` over
    ``services`` (default :func:`make_services`). ``name`` defaults to the registered name or the
    class name."""
    from terraprobe.components import create

    if context is None:
        context = make_context(services if services is not None else make_services(), registry=registry)
    if isinstance(behaviour, str):
        node = create(registry or context.registry or default_registry(), "behaviour", behaviour, params, context,
                      name or behaviour)
    else:
        node = behaviour(name or behaviour.__name__, params, context)
    node.setup()
    return node


def build_tree(tree: str | Mapping[str, Any] | list, *, context: PluginContext | None = None,
               services: MissionServices | None = None,
               registry: Registry | None = None) -> py_trees.trees.BehaviourTree:
    """A tree built and set up from a registered tree name or an inline tree (validated as in a
    mission), with the services' safety policy set from it as the runner sets it."""
    from terraprobe.diagnostics import Locator
    from terraprobe.errors import MissionError
    from terraprobe.runner import tree_safety_policy
    from terraprobe.trees import build_tree as build, validate_tree

    registry = registry or (context.registry if context is not None else None) or default_registry()
    if context is None:
        context = make_context(services if services is not None else make_services(), registry=registry)
    problems = validate_tree(tree, registry, Locator("tree"), ("tree",))
    if problems:
        raise MissionError(problems)
    root = build(tree, registry, context)
    if context.services is not None:
        context.services.safety.policy = tree_safety_policy(root)
    built = py_trees.trees.BehaviourTree(root)
    built.setup()
    return built


def write(context: PluginContext, **values: Any) -> None:
    """Write blackboard keys in ``context``'s namespace (what a behaviour reads)."""
    client = py_trees.blackboard.Client(name="kit-writer", namespace=context.blackboard)
    for key, value in values.items():
        client.register_key(key=key, access=py_trees.common.Access.WRITE)
        setattr(client, key, value)


def read(context: PluginContext, key: str, default: Any = None) -> Any:
    """A blackboard key in ``context``'s namespace, or ``default`` when it was never written."""
    client = py_trees.blackboard.Client(name="kit-reader", namespace=context.blackboard)
    client.register_key(key=key, access=py_trees.common.Access.READ)
    try:
        return getattr(client, key)
    except KeyError:
        return default


# --------------------------------------------------------------------------------------------
# tick tables
# --------------------------------------------------------------------------------------------
Status = py_trees.common.Status


@dataclass(frozen=True)
class TickRow:
    """What one tick of :func:`ticks` did: its number (from 1), the mission time it ran at (s),
    the ticked node's status, the feedback (a leaf's ``feedback_message``; for a composite, the
    tip's ``name: feedback``) and the tip's name."""

    tick: int
    time: float
    status: Status
    feedback: str
    tip: str = ""


def _status(value: Any) -> Status:
    if isinstance(value, Status):
        return value
    text = str(value).strip().upper()
    for status in Status:
        if text in (status.name, status.value.upper()):
            return status
    raise ValueError(f"ticks: {value!r} is not a py_trees status (SUCCESS, FAILURE, RUNNING, INVALID)")


def _matches(row: TickRow, want: Any) -> bool:
    if want is Ellipsis:
        return True
    if isinstance(want, tuple):
        status, feedback = want
        return (status is Ellipsis or row.status == _status(status)) and str(feedback) in row.feedback
    return row.status == _status(want)


def _shown(want: Any) -> str:
    if want is Ellipsis:
        return "..."
    if isinstance(want, tuple):
        status = "..." if want[0] is Ellipsis else _status(want[0]).name
        return f"{status} ~{want[1]!r}"
    return _status(want).name


def _find_rig(node: Any) -> Rig | None:
    root = node.root if isinstance(node, py_trees.trees.BehaviourTree) else node
    for each in root.iterate():
        services = getattr(getattr(each, "context", None), "services", None)
        if services is not None:
            return services.rig
    return None


def ticks(node: py_trees.behaviour.Behaviour | py_trees.trees.BehaviourTree, steps: int | Sequence[Any] | None = None,
          expect: Sequence[Any] | None = None, *, rig: Rig | None = None, dt: float | None = None) -> list[TickRow]:
    """Tick ``node`` (a behaviour, a subtree's root or a :class:`BehaviourTree`) and step the
    rig's clock ``dt`` s after each tick; return one :class:`TickRow` per tick.

    ``steps``: the number of ticks, or one entry per tick, each None or a callable run just
    before that tick (place the robot, write a key, change the map); default ``len(expect)``.
    ``expect``: one entry per tick, a status (``Status.RUNNING`` or its name, ``"running"``),
    a pair ``(status, text)`` that the feedback must also contain, or ``...`` (anything). A
    table that differs fails with every row, expected beside what happened.

    ``rig`` defaults to the rig of the first node whose context carries services (None: the
    clock is not stepped); ``dt`` to one tick period of their mission (``1 / limits.rate``), else
    0.2 s. The tick order is the runner's: tick, then step."""
    if steps is None:
        if expect is None:
            raise ValueError("ticks: give steps, expect, or both")
        steps = len(expect)
    actions: list[Any] = [None] * steps if isinstance(steps, int) else list(steps)
    if expect is not None and len(expect) != len(actions):
        raise ValueError(f"ticks: {len(actions)} ticks but {len(expect)} expected rows")
    rig = rig if rig is not None else _find_rig(node)
    if dt is None:
        dt = 0.2
        root = node.root if isinstance(node, py_trees.trees.BehaviourTree) else node
        for each in root.iterate():
            mission = getattr(getattr(each, "context", None), "mission", None)
            if mission is not None:
                dt = mission.limits.period
                break
    rows: list[TickRow] = []
    for k, action in enumerate(actions, start=1):
        if action is not None:
            action()
        when = rig.time if rig is not None else (k - 1) * dt
        if isinstance(node, py_trees.trees.BehaviourTree):
            node.tick()
            root, tip = node.root, node.tip()
        else:
            node.tick_once()
            root, tip = node, node.tip()
        if tip is None or tip is root:
            feedback = root.feedback_message
        else:
            feedback = f"{tip.name}: {tip.feedback_message}" if tip.feedback_message else tip.name
        rows.append(TickRow(k, float(when), root.status, feedback, tip.name if tip is not None else ""))
        if rig is not None:
            rig.step(dt)
    if expect is not None:
        bad = [row.tick for row, want in zip(rows, expect) if not _matches(row, want)]
        if bad:
            raise AssertionError(_table(rows, expect, bad))
    return rows


def _table(rows: list[TickRow], expect: Sequence[Any], bad: list[int]) -> str:
    wanted = [_shown(w) for w in expect]
    width = max(8, *(len(w) for w in wanted))
    lines = [f"tick table differs at tick{'s' if len(bad) > 1 else ''} {', '.join(map(str, bad))}:",
             f"   {'tick':>4}  {'t (s)':>7}  {'expected':<{width}}  {'got':<8}  feedback"]
    for row, want in zip(rows, wanted):
        mark = ">>" if row.tick in bad else "  "
        lines.append(f"{mark} {row.tick:>4}  {row.time:>7.2f}  {want:<{width}}  {row.status.name:<8}  {row.feedback}")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# whole missions
# --------------------------------------------------------------------------------------------
def run_mission(source: str | Path, overrides: Sequence[str] = (), *, registry: Registry | None = None,
                out_dir: str | Path | None = None, max_ticks: int | None = None) -> dict[str, Any]:
    """Run a mission (a file path or a bundled mission's name) to its end and return its
    report (``report.json``'s content; written to ``out_dir`` when given). ``overrides`` are
    ``--set`` strings (``"tree=vision-only"``); ``registry`` defaults to every installed plugin;
    ``max_ticks`` stops a run that has not ended by then (the report then reads ``aborted``)."""
    from terraprobe.loader import load_mission
    from terraprobe.runner import MissionRunner

    registry = registry or load_registry()
    loaded = load_mission(source, list(overrides), registry)
    runner = MissionRunner(loaded, registry, out_dir=out_dir)
    try:
        runner.setup()
        while runner.outcome is None and (max_ticks is None or runner.ticks < max_ticks):
            runner.tick()
        if runner.outcome is None:
            runner.end("aborted", f"stopped after {runner.ticks} ticks (max_ticks)")
    finally:
        report = runner.finish()
    return report

