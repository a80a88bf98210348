"""``PybulletRig``: the reference :class:`terraprobe.rig.Rig` (AlienGo + probing arm + D435).

Physics runs in pybullet DIRECT mode at ``physics_hz`` (240 Hz by default); the gait and the arm
are updated every ``control_decimation`` physics steps, contacts (probe tip, feet, crust, falls)
are read every physics step.

What is physical and what is assisted:

* Vertical support comes only from the feet: the 12 leg joints are position-controlled
  (pybullet POSITION_CONTROL with the AlienGo's 44.4 N m torque limits) along a trot gait
  (:mod:`terraprobe.sim.gait`), so a foot over a pit or a breaking crust sinks and the robot falls.
* Planar guidance is assisted, as a stand-in for the robot's locomotion framework: each physics
  step a horizontal force on the trunk drives its planar velocity towards the command
  (``F = m * ASSIST_GAIN * (v_cmd - v)``, horizontal only) and a yaw torque tracks a heading
  reference integrated from the commanded yaw rate. Neither has a vertical component or a roll /
  pitch torque; both are switched off once the robot has fallen.
* The probing arm's reaction goes through the robot's own joints into the feet; the press is
  limited below the force that would lift the feet farthest from the tip
  (:func:`terraprobe.sim.arm.tipping_limit`).

The camera streams (:mod:`terraprobe.sim.camera_stream`): it captures every ``1 / camera_hz`` s
of the mission clock, renders in forked copies of the world while the physics steps on, and
``frame()`` delivers the newest capture at least ``camera_latency`` s old.

``state().pose`` and ``z`` are the trunk's centre of mass (8 mm from the URDF trunk origin).
``peak_foot_load`` is measured: the running maximum, while trotting, of each foot's normal load
low-pass filtered with the crust's time constant (0.05 s); before the robot has walked it is the
estimate ``m g / 2`` (two feet carry a trot).
"""

from __future__ import annotations

import math
import shutil
from collections import deque

import numpy as np

from terraprobe.rig import ArmPhase, ArmStatus, Footprint, GroundTruth, Rig, SpeedLimits
from terraprobe.sim import camera as cam
from terraprobe.sim.camera_stream import CameraStream
from terraprobe.sim.arm import LEAN, STOW, ProbeArmFSM, tipping_limit
from terraprobe.sim.crust import TAU as LOAD_TAU
from terraprobe.sim.gait import GaitParams, TrotGait
from terraprobe.sim.materials import resolve_materials
from terraprobe.sim.mission_schema import sim_sections
from terraprobe.sim.params import PybulletRigParams
from terraprobe.sim.robot import (ARM_BASE_LEN, ARM_MOUNT, FOOT_RADIUS, LEGS,
                                  ArmGeometry, write_urdf)
from terraprobe.sim.world import build_world
from terraprobe.types import Fall, ForceSample, Pose2D, RGBDFrame, RobotState

ASSIST_GAIN = 8.0  # 1/s, planar velocity assist
HEADING_KP, HEADING_KD = 20.0, 8.0  # N m / rad, N m s / rad
#: Camera on the trunk front (COM frame, m), pitched down.
CAMERA_MOUNT = (0.33, 0.0, 0.04)
FALL_TILT = 0.6  # rad
FALL_HEIGHT = 0.22  # m, trunk COM above the nominal ground
SAMPLE_BUFFER_S = 30.0  # s of tip samples kept
#: The AlienGo's toes (m from the base centre, the toe sphere included) trotting at forward speed
#: v (m/s) reach ``TOE_REACH_M + TOE_REACH_S * v``: they stand 0.31 m out (under the hips and
#: the thigh offsets, splayed a little) and the stride carries them further the faster the trot
#: (measured in tests/sim/test_footprint.py: at 0.4 m/s 0.348 m straight and 0.354 m turning at
#: 0.8 rad/s; at 1 m/s 0.411 m).
TOE_REACH_M = 0.31
TOE_REACH_S = 0.11  # s
#: The AlienGo's body on the ground (m). The 0.3 m disk is short of the toes by 1 to 3 cm
#: standing, turning and backing (:data:`TOE_REACH_M`), and by 5 cm trotting at 0.4 m/s; along a
#: path the planner's 0.1 m margin (``terraprobe.map_view.PLANNING_MARGIN``) holds them. The
#: box holds every collision shape of the trunk, legs and stowed arm while the robot stands,
#: trots, backs and turns on the spot: the rear thighs slope back from the hips, so their knees
#: reach 0.46 m behind the base centre, further than the trunk's 0.32 (measured in
#: tests/sim/test_footprint.py: x from -0.463 to 0.448 m, y within 0.185 m; the box keeps 1 cm
#: beyond that).
FOOTPRINT = Footprint(radius=0.3, length=0.93, width=0.39, offset=-0.01)
#: The trot gait walks up to 1 m/s; the heading controller turns at up to 0.8 rad/s.
SPEED_LIMITS = SpeedLimits(forward=1.0, yaw_rate=0.8)


class PybulletRig(Rig):
    """The AlienGo rig in its own pybullet client. See the module docstring for the physics."""

    def __init__(self, mission, params=None, seed: int = 0) -> None:
        import pybullet as p

        sections = sim_sections(mission)  # before any pybullet client exists: a mission without a world fails here
        self.params = params if params is not None else PybulletRigParams()
        self.mission = mission
        self._p = p
        prm = self.params
        self._cid = p.connect(p.GUI if prm.gui else p.DIRECT)
        c = self._cid
        ss = np.random.SeedSequence(int(seed))
        world_ss, depth_ss, force_ss = ss.spawn(3)
        self._depth_rng = np.random.default_rng(depth_ss) if prm.depth_noise else None
        stream_noise = depth_ss.spawn(1)[0] if prm.depth_noise else None  # keyed by capture number
        self._force_rng = np.random.default_rng(force_ss)
        self._dt = 1.0 / prm.physics_hz
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(self._dt, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=prm.solver_iterations,
                                    deterministicOverlappingPairs=1, physicsClientId=c)
        self.materials = resolve_materials(sections.materials)
        self.world = build_world(p, c, mission, self.materials, np.random.default_rng(world_ss), floor_mesh=prm.gui)
        self._lut = self.world.class_lut()

        # --- robot --------------------------------------------------------------------------
        reach = tuple(mission.probing.reach)
        self._geom = ArmGeometry(base_len=ARM_BASE_LEN, max_extension=max(0.3, reach[1] + 0.45 - ARM_BASE_LEN))
        urdf = write_urdf(self._geom)
        try:
            sx, sy, syaw = mission.robot.start
            z0 = self.world.surface_height(sx, sy) + 0.43
            self._rid = p.loadURDF(urdf, [sx, sy, z0], p.getQuaternionFromEuler([0, 0, syaw]),
                                   flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        finally:
            shutil.rmtree(urdf.rsplit("/", 1)[0], ignore_errors=True)
        rid = self._rid
        names = {p.getJointInfo(rid, j, physicsClientId=c)[1].decode(): j
                 for j in range(p.getNumJoints(rid, physicsClientId=c))}
        self._leg_joints = [names[f"{leg}_{j}"] for leg in LEGS for j in ("hip_joint", "upper_joint", "lower_joint")]
        self._toes = [names[f"{leg}_toe_fixed"] for leg in LEGS]
        self._arm_joints = [names["arm_yaw"], names["arm_pitch"], names["arm_reach"]]
        self._tip = names["arm_reach"]
        self._fall_links = {-1, names["imu_joint"], names["payload_joint"], names["arm_mast_joint"]}
        self._fall_links |= {names[f"{leg}_{j}"] for leg in LEGS for j in ("hip_joint", "upper_joint")}
        self.mass = sum(p.getDynamicsInfo(rid, j, physicsClientId=c)[0] for j in range(-1, len(names)))
        for j in range(-1, len(names)):
            p.changeDynamics(rid, j, lateralFriction=1.0 if j in self._toes else 0.6, physicsClientId=c)
        p.changeDynamics(rid, self._tip, lateralFriction=0.0, physicsClientId=c)
        for j, q in zip(self._arm_joints, STOW):
            p.resetJointState(rid, j, q, physicsClientId=c)
        self._gait = TrotGait(GaitParams())
        q0 = self._gait.update(0.0, 0.0, 0.0, 0.0, 0.0)
        for j, q in zip(self._leg_joints, q0):
            p.resetJointState(rid, j, q, physicsClientId=c)
        self._contact_z: float | None = None  # m, the tip's height at the press's first contact
        self._arm = ProbeArmFSM(ARM_BASE_LEN, self._geom.max_extension, reach, mission.probing.f_hard,
                                prm.press_factor, prm.hold_time)
        self._apply_arm()
        self._culler = None if prm.gui else cam.LinkCuller(p, c, rid)
        self._renderer = cam.FrameRenderer(p, c, self.intrinsics, self._lut, self._culler, self.world.floors,
                                           tuple(self.world.floor_bodies))
        self._leg_forces = [44.4] * 12
        self._kp = [prm.leg_kp] * 12
        self._kd = [1.0] * 12

        # --- state ---------------------------------------------------------------------------
        self._t = 0.0
        self._steps = 0
        self._cmd = (0.0, 0.0)
        self._cmd_deadline = 0.0  # mission time (s) the current command holds until
        self._heading = syaw
        self._shift = np.zeros(2)  # trunk lean over the feet (base frame, m)
        self._shift_goal = np.zeros(2)
        self._samples: deque[ForceSample] = deque(maxlen=int(SAMPLE_BUFFER_S * prm.physics_hz))
        self._tip_force = 0.0
        self._foot_lp = [0.0, 0.0, 0.0, 0.0]  # N, per foot (plain floats: this runs every step)
        self._peak_foot = 0.0
        self._fall: Fall | None = None
        self._closed = False
        self._pending = 0.0
        self._pose = p.getBasePositionAndOrientation(rid, physicsClientId=c)
        # settle onto the feet before the mission clock starts
        for _ in range(int(0.5 / self._dt)):
            self._physics_step(control=self._steps % prm.control_decimation == 0, record=False)
        self._steps_offset = self._steps
        self._t = 0.0
        self._fall = None
        self._samples.clear()
        self._stream: CameraStream | None = None
        if prm.camera_latency > 0:
            removed = self.world.crust.removed if self.world.crust is not None else []
            self._stream = CameraStream(p, c, rid, self._renderer, stream_noise, removed,
                                        prm.camera_latency, prm.camera_hz, 0 if prm.gui else prm.camera_processes)
            self._stream.capture(0.0, self.camera_pose())
        self._capture_period = 1.0 / prm.camera_hz
        self._next_capture = self._capture_period

    # ------------------------------------------------------------------------------- clock
    @property
    def time(self) -> float:
        return self._t

    def step(self, duration: float) -> None:
        """Advance ``duration`` s in physics steps of ``1 / physics_hz``; a remainder shorter
        than a step is carried over to the next call, so the clock never drifts."""
        self._pending += max(0.0, float(duration))
        n = int(self._pending / self._dt + 1e-6)
        self._pending = max(0.0, self._pending - n * self._dt)
        dec = self.params.control_decimation
        stream = self._stream
        for _ in range(n):
            if self._t >= self._cmd_deadline - 1e-9:
                self._cmd = (0.0, 0.0)  # no fresh command in time: stand
            self._physics_step(control=self._steps % dec == 0)
            if stream is not None and self._t >= self._next_capture - 1e-9:
                stream.capture(self._t, self.camera_pose())
                self._next_capture += self._capture_period

    def _physics_step(self, control: bool, record: bool = True) -> None:
        p, c, rid = self._p, self._cid, self._rid
        pos, orn = self._pose
        if control:
            self._control(pos, orn)
        lin, ang = p.getBaseVelocity(rid, physicsClientId=c)
        if self._fall is None:
            yaw = p.getEulerFromQuaternion(orn)[2]
            cy, sy = math.cos(yaw), math.sin(yaw)
            fwd, yaw_rate = self._cmd
            vx = fwd + self._shift_rate[0]
            vy = self._shift_rate[1]
            wx, wy = cy * vx - sy * vy, sy * vx + cy * vy
            k = self.mass * ASSIST_GAIN
            p.applyExternalForce(rid, -1, [k * (wx - lin[0]), k * (wy - lin[1]), 0.0], pos, p.WORLD_FRAME,
                                 physicsClientId=c)
            self._heading += yaw_rate * self._dt
            e = (self._heading - yaw + math.pi) % (2 * math.pi) - math.pi
            p.applyExternalTorque(rid, -1, [0.0, 0.0, HEADING_KP * e + HEADING_KD * (yaw_rate - ang[2])],
                                  p.WORLD_FRAME, physicsClientId=c)
        p.stepSimulation(physicsClientId=c)
        self._steps += 1
        self._t = (self._steps - self._steps_offset) * self._dt
        self._pose = p.getBasePositionAndOrientation(rid, physicsClientId=c)
        self._read_contacts()
        if record and self._arm.phase is not ArmPhase.STOWED:
            f = self._tip_force
            if self.params.force_noise_std > 0:
                f += float(self._force_rng.normal(0.0, self.params.force_noise_std))
            self._samples.append(ForceSample(self._t, f, True))
        if record and self._fall is None:
            self._check_fall()

    _shift_rate = np.zeros(2)
    _stream = None
    _steps_offset = 0
    _state_cache: tuple[int, RobotState] | None = None

    def _read_contacts(self) -> None:
        p, c = self._p, self._cid
        tip = 0.0
        feet = [0.0, 0.0, 0.0, 0.0]
        tiles: dict[int, float] = {}
        on_crust: dict[int, list] = {}
        crust = self.world.crust
        alive = crust.alive if crust is not None else ()
        toes = self._toes
        self._trunk_contact = False
        for ct in p.getContactPoints(bodyA=self._rid, physicsClientId=c):
            link, other, fn = ct[3], ct[2], ct[9]
            if other == self._rid:
                continue
            if link == self._tip:
                tip += fn * ct[7][2]
            elif link in toes:
                feet[toes.index(link)] += fn
            elif link in self._fall_links and other in self.world.terrain_bodies:
                self._trunk_contact = True
            if other in alive:
                load, touched = on_crust.setdefault(link, [0.0, set()])
                on_crust[link][0] = load + fn
                touched.add(other)
        self._tip_force = tip
        if on_crust:
            # a link's whole load bears on every tile it touches: a foot or the tip on a tile
            # corner breaks the crust as surely as in a tile's middle
            for load, touched in on_crust.values():
                for b in touched:
                    tiles[b] = tiles.get(b, 0.0) + load
        if crust is not None and (tiles or crust.loads):
            crust.update(tiles, self._dt)
        a = min(1.0, self._dt / LOAD_TAU)
        lp = self._foot_lp = [v + a * (f - v) for v, f in zip(self._foot_lp, feet)]
        if self._gait.blend > 0.99 and self._fall is None:
            self._peak_foot = max(self._peak_foot, *lp)

    def _check_fall(self) -> None:
        p = self._p
        pos, orn = self._pose
        up_z = p.getMatrixFromQuaternion(orn)[8]  # R[2, 2]: the trunk's z axis, upwards
        tilt = math.acos(max(-1.0, min(1.0, up_z)))
        height = pos[2] - self.world.surface_height(pos[0], pos[1])
        reason = None
        if self._trunk_contact:
            reason = "trunk or thigh contact with the ground"
        elif tilt > FALL_TILT:
            reason = f"trunk tilted {tilt:.2f} rad"
        elif height < FALL_HEIGHT:
            reason = f"trunk dropped to {height:.2f} m above the ground"
        if reason is not None:
            self._fall = Fall(self._t, reason, (float(pos[0]), float(pos[1])))

    # ------------------------------------------------------------------------------- control
    def _control(self, pos, orn) -> None:
        p, c = self._p, self._cid
        dt = self._dt * self.params.control_decimation
        roll, pitch, yaw = p.getEulerFromQuaternion(orn)
        # lean towards the probe target while the arm is out
        step = 0.4 * dt  # m per tick at 0.4 m/s
        d = self._shift_goal - self._shift
        n = float(np.linalg.norm(d))
        move = d if n <= step else d * (step / n)
        self._shift = self._shift + move
        self._shift_rate = move / dt
        fwd, yaw_rate = self._cmd
        q = self._gait.update(dt, fwd, yaw_rate, roll, pitch, self._shift)
        p.setJointMotorControlArray(self._rid, self._leg_joints, p.POSITION_CONTROL, targetPositions=q,
                                    forces=self._leg_forces, positionGains=self._kp, velocityGains=self._kd,
                                    physicsClientId=c)
        if self._arm.phase is not ArmPhase.STOWED:
            self._arm_tick(pos, orn, yaw)

    def _arm_tick(self, pos, orn, yaw) -> None:
        p, c, rid = self._p, self._cid, self._rid
        states = p.getJointStates(rid, self._arm_joints, physicsClientId=c)
        q = tuple(s[0] for s in states)
        qd_pitch = states[1][1]
        geometry = None
        tipping = math.inf
        arm = self._arm
        lin, _ = p.getBaseVelocity(rid, physicsClientId=c)
        lean_done = bool(np.linalg.norm(self._shift_goal - self._shift) < 1e-6) and math.hypot(lin[0], lin[1]) < 0.02
        if arm.phase is ArmPhase.AIMING:
            R = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
            shoulder = np.asarray(pos) + R @ np.asarray(ARM_MOUNT)
            tx, ty = arm.target
            toes = [s[4] for s in p.getLinkStates(rid, self._toes, physicsClientId=c)]
            ground = float(np.mean([t[2] for t in toes])) - FOOT_RADIUS
            rel = np.array([tx - shoulder[0], ty - shoulder[1]])
            cy, sy = math.cos(yaw), math.sin(yaw)
            bx, by = cy * rel[0] + sy * rel[1], -sy * rel[0] + cy * rel[1]
            bearing = math.atan2(by, bx)
            # the trunk's tilt along the arm's direction (positive: that direction points down)
            tilt = -math.asin(max(-1.0, min(1.0, R[2, 0] * math.cos(bearing) + R[2, 1] * math.sin(bearing))))
            geometry = (bearing, math.hypot(bx, by), shoulder[2] - ground, tilt)
            if lean_done:
                com = self._com()
                tipping = tipping_limit(self.mass, com, np.array([t[:2] for t in toes]), np.array([tx, ty]))
        # the hold follows the tip's depth (ProbeArmFSM); no other phase reads it
        travel = (self._tip_travel(float(self._tip_position()[2]))
                  if arm.phase is ArmPhase.HOLDING and self._contact_z is not None else None)
        arm.tick(self._t, q, qd_pitch, self._tip_force, geometry, lean_done, tipping, travel)
        if arm.phase is ArmPhase.AIMING or not arm.contact:
            self._contact_z = None
        elif self._contact_z is None:  # this control tick met the ground
            self._contact_z = float(self._tip_position()[2])
        if arm.phase is ArmPhase.RETRACTING or arm.phase is ArmPhase.STOWED:
            self._shift_goal = np.zeros(2)
        self._apply_arm()

    def _com(self) -> np.ndarray:
        p, c, rid = self._p, self._cid, self._rid
        tot = np.zeros(3)
        pos, _ = self._pose
        tot += np.asarray(pos) * p.getDynamicsInfo(rid, -1, physicsClientId=c)[0]
        m = p.getDynamicsInfo(rid, -1, physicsClientId=c)[0]
        for j in range(p.getNumJoints(rid, physicsClientId=c)):
            mj = p.getDynamicsInfo(rid, j, physicsClientId=c)[0]
            tot += np.asarray(p.getLinkState(rid, j, physicsClientId=c)[0]) * mj
            m += mj
        return (tot / m)[:2]

    def _apply_arm(self) -> None:
        p, c, rid = self._p, self._cid, self._rid
        cmd = self._arm.cmd
        yaw_j, pitch_j, ext_j = self._arm_joints
        p.setJointMotorControl2(rid, yaw_j, p.POSITION_CONTROL, targetPosition=cmd.yaw, force=40.0,
                                maxVelocity=4.0, physicsClientId=c)
        p.setJointMotorControl2(rid, pitch_j, p.POSITION_CONTROL, targetPosition=cmd.pitch,
                                force=cmd.pitch_torque, maxVelocity=cmd.pitch_speed, physicsClientId=c)
        p.setJointMotorControl2(rid, ext_j, p.POSITION_CONTROL, targetPosition=cmd.ext, force=2000.0,
                                maxVelocity=1.5, physicsClientId=c)

    # ------------------------------------------------------------------------------- commands
    @property
    def footprint(self) -> Footprint:
        return FOOTPRINT

    @property
    def speed_limits(self) -> SpeedLimits:
        return SPEED_LIMITS

    def set_velocity(self, forward: float, yaw_rate: float, deadline: float | None = None) -> None:
        """Command forward speed (m/s) and yaw rate (rad/s), clipped to :data:`SPEED_LIMITS`,
        until mission time ``deadline`` (s). Ignored while the arm is out of its stowed pose:
        the robot stands still while probing."""
        if self._arm.phase is not ArmPhase.STOWED:
            return  # stand still while probing
        self._cmd = SPEED_LIMITS.clip(float(forward), float(yaw_rate))
        self._cmd_deadline = self.command_deadline(deadline)

    def stop(self) -> None:
        self._cmd = (0.0, 0.0)

    def state(self) -> RobotState:
        """The trunk's state after the last physics step (cached until the next one: the
        behaviours ask for it many times per tick)."""
        cached = self._state_cache
        if cached is not None and cached[0] == self._steps:
            return cached[1]
        p, c = self._p, self._cid
        pos, orn = self._pose
        roll, pitch, yaw = p.getEulerFromQuaternion(orn)
        lin, _ = p.getBaseVelocity(self._rid, physicsClientId=c)
        state = RobotState(Pose2D(float(pos[0]), float(pos[1]), float(yaw)), float(pos[2]), float(roll),
                           float(pitch), float(math.hypot(lin[0], lin[1])), self._t)
        self._state_cache = (self._steps, state)
        return state

    @property
    def peak_foot_load(self) -> float:
        return max(self._peak_foot, 0.5 * self.mass * 9.81)

    # ------------------------------------------------------------------------------- camera
    def camera_pose(self) -> np.ndarray:
        """map <- optical frame of the trunk camera (4x4)."""
        p = self._p
        pos, orn = self._pose
        T = np.eye(4)
        T[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        T[:3, 3] = pos
        a = math.radians(self.params.camera_pitch_deg)
        Ry = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
        M = np.eye(4)
        M[:3, :3] = Ry @ cam.BASE_R_OPTICAL
        M[:3, 3] = CAMERA_MOUNT
        return T @ M

    @property
    def intrinsics(self):
        return cam.intrinsics(self.params.camera_width, self.params.camera_height)

    def frame(self) -> RGBDFrame:
        """With ``camera_latency`` > 0 the newest frame the camera captured (every
        ``1 / camera_hz`` s) at least that long ago, stamped with its capture time and pose
        (:mod:`terraprobe.sim.camera_stream`); with 0, a frame rendered now."""
        if self._stream is not None:
            return self._stream.frame(self._t)
        return self._renderer.frame(self.camera_pose(), self._t, self._depth_rng)

    def render_view(self, eye_xyz, target_xyz, light_direction=None) -> RGBDFrame:
        """A frame from a camera at ``eye_xyz`` looking at ``target_xyz`` (map, m), same
        intrinsics, noise and truth as :meth:`frame` (for dataset generation)."""
        return self._renderer.frame(cam.look_at(eye_xyz, target_xyz), self._t, self._depth_rng, light_direction)

    # ------------------------------------------------------------------------------- arm
    def arm_probe(self, target: tuple[float, float]) -> None:
        self.stop()
        pos, orn = self._pose
        yaw = self._p.getEulerFromQuaternion(orn)[2]
        dx, dy = target[0] - pos[0], target[1] - pos[1]
        self._arm.request(target, self._t, math.hypot(dx, dy))
        if self._arm.phase is ArmPhase.AIMING:
            bx = math.cos(yaw) * dx + math.sin(yaw) * dy
            by = -math.sin(yaw) * dx + math.cos(yaw) * dy
            n = math.hypot(bx, by)
            lean = np.array([bx, by]) / max(n, 1e-6) * LEAN
            lean[1] = float(np.clip(lean[1], -0.05, 0.05))
            self._shift_goal = lean
        self._apply_arm()

    def arm_retract(self) -> None:
        self._arm.retract(self._t)
        self._shift_goal = np.zeros(2)
        self._apply_arm()

    def _tip_position(self) -> np.ndarray:
        """The tip's centre in the world frame (m): the arm's kinematics from the base's pose."""
        ls = self._p.getLinkState(self._rid, self._tip, computeForwardKinematics=1, physicsClientId=self._cid)
        R = np.asarray(self._p.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
        return np.asarray(ls[4]) + R[:, 0] * ARM_BASE_LEN

    def arm_status(self) -> ArmStatus:
        tip = self._tip_position()
        return ArmStatus(self._arm.phase, (float(tip[0]), float(tip[1]), float(tip[2])), self._arm.detail,
                         self._tip_travel(float(tip[2])))

    def _tip_travel(self, tip_z: float) -> float | None:
        """ArmStatus.travel: the tip's world height at first contact less its height now (m);
        inf after a press that found no ground; None outside a press. From the tip's pose, not
        the joint angles alone: a hard press tilts the trunk, which turns the joint on."""
        arm = self._arm
        if arm.phase not in (ArmPhase.PRESSING, ArmPhase.HOLDING):
            return None
        if self._contact_z is None:
            return math.inf if arm.phase is ArmPhase.HOLDING else None
        return max(0.0, self._contact_z - tip_z)

    def arm_reach(self) -> tuple[float, float]:
        return self._arm.reach

    @property
    def press_force_limit(self) -> float:
        """The tip force (N) the current press is limited to (f_hard x press_factor, or the
        tipping limit when lower)."""
        return self._arm.press_force_limit

    def tip_samples(self, since: float) -> list[ForceSample]:
        return [s for s in self._samples if s.stamp > since]

    # ------------------------------------------------------------------------------- safety
    def fall(self) -> Fall | None:
        return self._fall

    def ground_truth(self, x: float, y: float) -> GroundTruth:
        return self.world.ground_truth(x, y)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            if self._stream is not None:
                self._stream.close()
            try:
                self._p.disconnect(physicsClientId=self._cid)
            except Exception:  # already gone
                pass

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

