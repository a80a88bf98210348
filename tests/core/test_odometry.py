"""The map frame across odometry jumps (terraprobe.odometry): planar transforms, and a rig seen
through the correction map <- odom, checked against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.odometry import MapFrameRig, Planar
from terraprobe.rig import ArmPhase, ArmStatus, Footprint, GroundTruth, Rig, SpeedLimits
from terraprobe.types import CameraIntrinsics, Pose2D, RGBDFrame, RobotState


def test_planar_transforms_compose_and_invert():
    quarter = Planar(1.0, 2.0, math.pi / 2)  # rotate 90 deg, then shift (1, 2)
    assert quarter.apply(1.0, 0.0) == pytest.approx((1.0, 3.0))
    assert quarter.inverse().apply(1.0, 3.0) == pytest.approx((1.0, 0.0))
    back = Planar(-1.0, 0.0, 0.0)
    assert quarter.then(back).apply(1.0, 0.0) == pytest.approx((0.0, 3.0))
    m = quarter.matrix()
    assert m @ np.array([1.0, 0.0, 0.5, 1.0]) == pytest.approx([1.0, 3.0, 0.5, 1.0])


class OdometryRig(Rig):
    """A rig whose odometry says ``odom`` and whose camera delivers the frames queued."""

    press_like_extra = "passed through"  # a rig extra (as press_force_limit is)

    def __init__(self):
        self.odom = Pose2D(2.0, 1.0, 0.3)
        self.frames: list[RGBDFrame] = []
        self.aimed: tuple[float, float] | None = None
        self.asked: tuple[float, float] | None = None
        self.t = 0.0

    time = property(lambda self: self.t)
    footprint = Footprint(0.3, 0.65, 0.32)
    speed_limits = SpeedLimits(1.0, 0.8)

    def step(self, duration): self.t += duration
    def state(self): return RobotState(self.odom, 0.4, 0.0, 0.0, 0.0, self.t)
    def frame(self): return self.frames[0] if len(self.frames) == 1 else self.frames.pop(0)
    def set_velocity(self, forward, yaw_rate, deadline=None): pass
    def stop(self): pass
    peak_foot_load = property(lambda self: 120.0)
    def arm_probe(self, target): self.aimed = target
    def arm_retract(self): pass
    def arm_status(self): return ArmStatus(ArmPhase.STOWED, (2.5, 1.0, 0.1))
    def arm_reach(self): return (0.4, 0.7)
    def tip_samples(self, since): return []
    def fall(self): return None

    def ground_truth(self, x, y):
        self.asked = (x, y)
        return GroundTruth(None, "none", "hard")


def _frame(stamp: float) -> RGBDFrame:
    pose = np.eye(4)
    pose[:3, 3] = [2.2, 1.0, 0.6]
    return RGBDFrame(np.zeros((2, 2, 3), np.uint8), np.ones((2, 2), np.float32),
                     CameraIntrinsics(1.0, 1.0, 1.0, 1.0, 2, 2), pose, stamp)


def test_until_a_jump_everything_passes_through_unchanged():
    inner = OdometryRig()
    inner.frames = [_frame(0.1)]
    rig = MapFrameRig(inner)
    assert rig.state() == inner.state() and rig.frame() is inner.frames[0]
    rig.arm_probe((3.0, 1.0))
    assert inner.aimed == (3.0, 1.0) and rig.press_like_extra == "passed through"


def test_a_jump_is_absorbed_and_frames_up_to_it_are_withheld():
    inner = OdometryRig()
    rig = MapFrameRig(inner)
    inner.frames = [_frame(1.0)]
    before = rig.frame()
    inner.odom = Pose2D(2.5, 0.8, 0.3)  # odometry jumps by (+0.5, -0.2) m at t = 1.2 s
    move = rig.absorb((2.05, 1.0), now=1.2)  # where the robot would be: 5 cm on from (2, 1)
    assert move == pytest.approx((-0.45, 0.2))
    s = rig.state()
    assert (s.pose.x, s.pose.y, s.pose.yaw) == pytest.approx((2.05, 1.0, 0.3))  # heading as odometry says
    # the tip, the target the arm is sent to and the ground asked about move with the correction
    assert rig.arm_status().tip == pytest.approx((2.05, 1.2, 0.1))
    rig.arm_probe((3.0, 1.0))
    assert inner.aimed == pytest.approx((3.45, 0.8))
    rig.ground_truth(2.05, 1.0)
    assert inner.asked == pytest.approx((2.5, 0.8))
    # a frame captured at or before the jump is withheld: the last one again, no new stamp
    inner.frames = [_frame(1.1), _frame(1.2), _frame(1.4)]
    assert rig.frame() is before and rig.frame() is before
    after = rig.frame()
    assert after.stamp == 1.4
    assert after.camera_pose[:3, 3] == pytest.approx([2.2 - 0.45, 1.0 + 0.2, 0.6])


def test_a_second_jump_adds_to_the_first():
    inner = OdometryRig()
    rig = MapFrameRig(inner)
    inner.odom = Pose2D(2.5, 1.0, 0.0)
    rig.absorb((2.0, 1.0), now=1.0)
    inner.odom = Pose2D(3.5, 1.0, 0.0)  # walked 0.2 m, then jumped 0.8 m
    rig.absorb((2.2, 1.0), now=2.0)
    assert rig.state().pose.xy == pytest.approx([2.2, 1.0])
    assert rig.correction.x == pytest.approx(-1.3)
