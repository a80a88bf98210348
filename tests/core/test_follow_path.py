"""follow-path's driver where the path bends round lethal ground close by.

A 3 m x 3 m map of 0.05 m cells, all seen and traversable but one lethal cell, (26, 18), centre
(1.325, 0.925). The robot stands at (1.0, 1.0) facing the 0.5 m carrot; the path leads 0.4 m
south, then east. The carrot (1.3, 0.6) lies at bearing atan2(-0.4, 0.3) = -0.927 rad, and a
step toward it (0.08 m, to (1.048, 0.936)) brings the footprint (0.3 m) over the lethal cell,
0.277 m away; the path keeps the footprint off it (its south leg passes 0.325 m from it). The kit's FakeRig moves exactly as
commanded for each 0.2 s tick.
"""

from __future__ import annotations

import math

import numpy as np
import py_trees

from terraprobe.behaviours.motion import CLOSE_LOOKAHEAD_M, FollowParams, PathDriver, scattered, step_poses
from terraprobe.testing import FakeRig, make_mission, make_services

DT = 0.2  # s
LETHAL = (26, 18)
PATH = np.vstack([np.column_stack([np.full(9, 1.0), 1.0 - 0.05 * np.arange(9)]),
                  np.column_stack([1.05 + 0.05 * np.arange(20), np.full(20, 0.6)])])


class Follower:
    """What PathDriver needs of its behaviour."""

    def __init__(self, services) -> None:
        self.services = services


def _setup():
    heading = math.atan2(-0.4, 0.3)
    services = make_services(rig=FakeRig((1.0, 1.0, heading)), mission=make_mission((0.0, 0.0, 3.0, 3.0), goal=(2.0, 0.6)),
                             seen=True)
    services.mapper.map["traversability"][LETHAL] = 0.0
    services.maps.invalidate()
    return services, heading


def test_the_premise():
    services, heading = _setup()
    safety = services.safety
    assert safety.footprint_problem((1.0, 1.0)) is None
    assert safety.path_problem(PATH) is None  # the path is safe all along
    # the 0.5 m carrot's full-speed step (0.08 m at -0.927 rad) is not
    far = step_poses(services.rig.state().pose, 0.4, 0.0, DT)
    assert safety.path_problem(scattered(far)) is not None
    assert CLOSE_LOOKAHEAD_M == 0.15


def test_a_step_that_cuts_the_bend_gives_way_to_following_the_path_closely():
    """The 0.15 m carrot, (1.0, 0.85), lies at bearing -pi/2: 0.644 rad off the heading, more
    than pure pursuit's 0.6 rad, so the robot first turns on the spot (right), then walks the
    path's south leg and round the bend, every step's footprint safe, instead of standing
    before the refused step."""
    services, heading = _setup()
    driver = PathDriver(Follower(services), FollowParams())
    rig = services.rig
    status, message = driver.step(PATH)
    assert status == py_trees.common.Status.RUNNING, message
    forward, yaw_rate = rig.command
    assert forward == 0.0 and yaw_rate < 0.0
    for _ in range(30):
        driver.step(PATH)
        rig.step(DT)
        assert services.safety.footprint_problem(rig.pose.xy) is None, rig.pose
    assert rig.pose.x > 1.3 and abs(rig.pose.y - 0.6) < 0.1  # round the bend, on the east leg
