"""The camera on its own clock: frames captured at ``camera_hz`` and delivered ``latency`` later.

A real RGB-D camera streams: it exposes at its own rate and its frame reaches the software some
tens of milliseconds later, while the robot keeps walking. :class:`CameraStream` does the same
in simulation. At every capture instant (multiples of ``1 / camera_hz`` s on the mission clock)
the rig hands it a :class:`Snapshot` of what the picture depends on (robot base pose and joint
angles, the crust tiles removed so far, the camera pose). :meth:`CameraStream.frame` returns the
newest capture at least ``latency`` s old, stamped with its capture time and camera pose, so the
mapper places it where it was taken.

Rendering runs beside the physics: processes forked from the rig (``processes``, taking the
captures in turn) each hold a copy of the world, pose the robot from a snapshot and render it
(:class:`terraprobe.sim.camera.FrameRenderer`) while the rig steps on (another CPU core does the
camera, as a camera's own hardware would). They also add the depth noise, drawn from a
generator keyed by the capture number (:func:`noise_rng`), and the truth classes, so the
frames depend neither on timing nor on which process rendered them: the forked renderers and
the in-process one (``processes`` 0, or where ``fork`` is unavailable) give identical frames
(tests/sim/test_camera_stream.py).

The in-process renderer has to render every capture at its instant (the state it shows passes).
The forked ones render a capture at once only while someone is asking for frames (when
:meth:`~CameraStream.frame` was called since the previous capture), and any other capture when
a later :meth:`~CameraStream.frame` asks for it, posing a copy of the world from the snapshot;
a rig stepped for a long time without frames costs no renders.
"""

from __future__ import annotations

import math
import mmap
import multiprocessing as mp
import traceback
from collections import deque
from dataclasses import dataclass

import numpy as np

from terraprobe.sim import camera as cam
from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, RGBDFrame

SLOTS = 4  # renders in flight per process at most


@dataclass
class Snapshot:
    """What a frame captured at ``stamp`` (s) depends on."""

    stamp: float
    pose: np.ndarray  # map <- optical (4x4)
    base: tuple  # (position, orientation quaternion) of the robot's base
    joints: tuple  # positions (rad, m) of the robot's movable joints
    removed: int  # crust tiles removed so far
    index: int  # capture number (0 at t = 0): the key of its depth noise
    sent: bool = False
    frame: RGBDFrame | None = None


class CameraStream:
    """Captures on the camera clock, renders beside the physics, delivers after the latency."""

    def __init__(self, p, cid: int, body: int, renderer: cam.FrameRenderer, noise: np.random.SeedSequence | None,
                 removed: list[int], latency: float, rate_hz: float, processes: int) -> None:
        """``body``: the robot, posed from each snapshot; ``noise``: the seed of the depth
        noise (None: noise-free); ``latency`` (s) and ``rate_hz``: the delivery delay and the
        capture rate; ``processes``: forked renderers taking the captures in turn (0: render
        in this process)."""
        self._p, self._cid, self._body = p, cid, body
        self._renderer, self._k, self._noise = renderer, renderer.intrinsics, noise
        self._removed = removed  # the crust's list of removed tile ids (grows)
        self.latency = float(latency)
        self._joints = [j for j in range(p.getNumJoints(body, physicsClientId=cid))
                        if p.getJointInfo(body, j, physicsClientId=cid)[2] != p.JOINT_FIXED]
        self._processes = int(processes) if "fork" in mp.get_all_start_methods() else 0
        self._renderers: list[_ForkedRenderer] = []
        self._turn = 0
        # every capture younger than the latency, the one to deliver, and one spare
        self._snaps: deque[Snapshot] = deque(maxlen=int(math.ceil(latency * rate_hz)) + 3)
        self._inflight: deque[tuple[Snapshot, _ForkedRenderer]] = deque()
        self._asked = False  # frame() called since the previous capture
        self._captures = 0

    def capture(self, stamp: float, pose: np.ndarray) -> None:
        """A capture instant: snapshot the live state; render it if frames are being asked for."""
        p, c, b = self._p, self._cid, self._body
        base = p.getBasePositionAndOrientation(b, physicsClientId=c)
        joints = tuple(s[0] for s in p.getJointStates(b, self._joints, physicsClientId=c))
        snap = Snapshot(float(stamp), pose, base, joints, len(self._removed), self._captures)
        self._captures += 1
        self._snaps.append(snap)
        if self._asked or not self._processes:
            self._asked = False
            self._send(snap)

    def frame(self, now: float) -> RGBDFrame:
        """The newest frame captured at least ``latency`` s before ``now`` (s); the oldest
        snapshot when none is that old yet (the mission's first frame)."""
        self._asked = True
        due = [s for s in self._snaps if s.stamp <= now - self.latency + 1e-9]
        target = due[-1] if due else self._snaps[0]
        if not target.sent:  # forked only: a copy of the world is posed from the snapshot
            for s in self._snaps:
                if not s.sent and s.stamp >= target.stamp:
                    self._send(s)
        while target.frame is None:
            self._collect()
        return target.frame

    def close(self) -> None:
        for renderer in self._renderers:
            renderer.close()
        self._renderers = []

    # ---------------------------------------------------------------------------------------
    def _send(self, snap: Snapshot) -> None:
        snap.sent = True
        if not self._processes:
            snap.frame = self._renderer.frame(snap.pose, snap.stamp, noise_rng(self._noise, snap.index))
            return
        if not self._renderers:  # forked at the first render, with the world as it is by then
            self._renderers = [_ForkedRenderer(self._p, self._cid, self._body, self._joints, self._renderer,
                                               self._noise, len(self._removed))
                               for _ in range(self._processes)]
        renderer = self._renderers[self._turn]
        self._turn = (self._turn + 1) % len(self._renderers)
        while sum(r is renderer for _, r in self._inflight) >= SLOTS:
            self._collect()
        renderer.submit(snap, self._removed)
        self._inflight.append((snap, renderer))

    def _collect(self) -> None:
        """Wait for the oldest render in flight."""
        snap, renderer = self._inflight.popleft()
        rgb, depth, truth = renderer.result()
        snap.frame = RGBDFrame(rgb=rgb, depth=depth, intrinsics=self._k, camera_pose=snap.pose, stamp=snap.stamp,
                               truth=truth, classes=SEMANTIC_CLASSES)


def noise_rng(noise: np.random.SeedSequence | None, index: int) -> np.random.Generator | None:
    """The depth-noise generator of capture ``index``: a function of the seed and the index
    alone, so a frame's noise does not depend on which process rendered it or on what else was
    rendered before."""
    if noise is None:
        return None
    return np.random.default_rng(np.random.SeedSequence(noise.entropy, spawn_key=(*noise.spawn_key, index)))


class _ForkedRenderer:
    """A forked copy of the world that renders snapshots with their depth noise and truth
    classes; the frames' arrays come back through shared memory, in submission order."""

    def __init__(self, p, cid: int, body: int, joints: list[int], renderer: cam.FrameRenderer,
                 noise: np.random.SeedSequence | None, removed: int) -> None:
        k = self._k = renderer.intrinsics
        self._bytes = k.width * k.height * 8  # rgb u8 x 3 + depth f32 + truth u8
        self._buf = mmap.mmap(-1, SLOTS * self._bytes)
        self._slot = 0
        self._sent_removed = removed
        ctx = mp.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, name="terraprobe-camera", daemon=True,
                                 args=(child, p, cid, body, joints, renderer, noise, self._buf, self._bytes))
        self._proc.start()
        child.close()

    def submit(self, snap: Snapshot, removed: list[int]) -> None:
        gone = removed[self._sent_removed:snap.removed]
        self._sent_removed = max(self._sent_removed, snap.removed)
        self._conn.send((self._slot, snap.base, snap.joints, gone, snap.pose, snap.index))
        self._slot = (self._slot + 1) % SLOTS

    def result(self):
        try:
            status, payload = self._conn.recv()
        except EOFError:
            raise RuntimeError("the camera process ended unexpectedly") from None
        if status != "ok":
            raise RuntimeError(f"the camera process failed:\n{payload}")
        return tuple(a.copy() for a in _slot_arrays(self._buf, payload, self._k, self._bytes))

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (OSError, ValueError):
            pass
        self._proc.join(timeout=2.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=2.0)
        self._conn.close()


def _slot_arrays(buf, slot: int, k: CameraIntrinsics, nbytes: int):
    """(rgb, depth (m), truth) views of one shared-memory slot."""
    n = k.width * k.height
    base = slot * nbytes
    rgb = np.frombuffer(buf, np.uint8, 3 * n, base).reshape(k.height, k.width, 3)
    depth = np.frombuffer(buf, np.float32, n, base + 4 * n).reshape(k.height, k.width)
    truth = np.frombuffer(buf, np.uint8, n, base + 3 * n).reshape(k.height, k.width)
    return rgb, depth, truth


def _serve(conn, p, cid, body, joints, renderer, noise, buf, nbytes) -> None:  # pragma: no cover - child
    """The camera process: pose the robot from each snapshot, render, write the slot."""
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        slot, (pos, orn), qs, gone, pose, index = msg
        try:
            for b in gone:
                p.removeBody(b, physicsClientId=cid)
            p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=cid)
            for j, q in zip(joints, qs):
                p.resetJointState(body, j, q, physicsClientId=cid)
            rgb, depth, truth = _slot_arrays(buf, slot, renderer.intrinsics, nbytes)
            rgb[:], depth[:], truth[:] = renderer.arrays(pose, noise_rng(noise, index))
            conn.send(("ok", slot))
        except Exception:
            conn.send(("error", traceback.format_exc()))
