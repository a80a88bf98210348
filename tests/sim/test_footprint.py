"""The AlienGo's body box (``sim.rig.FOOTPRINT``) holds every collision shape of the robot, in
real pybullet physics, while it stands, trots, backs and turns on the spot; and how far its toes
reach (``sim.rig.TOE_REACH_M``, ``TOE_REACH_S``) against the feet disk and the planning margin.

Each shape's extreme points are taken from pybullet's own collision data (box corners, sphere
centres plus radius) in the base frame; the box must hold them all. The rear thighs slope back
from the hips, so their knees reach far past the trunk's 0.3235 m half length: the trunk alone
was never the body.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.sim.helpers import make_rig, mission

pytestmark = pytest.mark.sim


def _shape_points(p, shape) -> tuple[list[tuple[float, float, float]], float] | None:
    """Points (shape frame, m) whose hull, grown by the returned radius, is the shape."""
    geom, dims = shape[2], shape[3]
    if geom == p.GEOM_BOX:
        hx, hy, hz = (d / 2 for d in dims)
        return [(a * hx, b * hy, c * hz) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], 0.0
    if geom == p.GEOM_SPHERE:
        return [(0.0, 0.0, 0.0)], dims[0]
    if geom == p.GEOM_CAPSULE:
        return [(0.0, 0.0, -dims[0] / 2), (0.0, 0.0, dims[0] / 2)], dims[1]
    if geom == p.GEOM_CYLINDER:
        length, radius = dims[0], dims[1]
        return [(radius * math.cos(t), radius * math.sin(t), z) for t in np.linspace(0, 2 * math.pi, 16, endpoint=False)
                for z in (-length / 2, length / 2)], 0.0
    return None  # meshes: the hips, which lie within the trunk's box


def _pybullet(rig):
    """(pybullet module, client id, robot body id) of the pybullet rig under any wrappers."""
    inner = rig
    while hasattr(inner, "inner"):
        inner = inner.inner
    return inner._p, inner._cid, inner._rid


def body_extent(rig) -> tuple[float, float, float]:
    """(rearmost x, frontmost x, largest |y|) of the robot's collision shapes in the base frame (m)."""
    p, c, rid = _pybullet(rig)
    base_pos, base_orn = p.getBasePositionAndOrientation(rid, physicsClientId=c)
    yaw = p.getEulerFromQuaternion(base_orn)[2]
    lo_x, hi_x, wide = 0.0, 0.0, 0.0
    for link in [-1, *range(p.getNumJoints(rid, physicsClientId=c))]:
        if link == -1:
            pos, orn = base_pos, base_orn
        else:
            state = p.getLinkState(rid, link, physicsClientId=c)
            pos, orn = state[0], state[1]  # the inertial frame, which collision frames are given against
        for shape in p.getCollisionShapeData(rid, link, physicsClientId=c):
            found = _shape_points(p, shape)
            if found is None:
                continue
            points, grow = found
            frame_pos, frame_orn = p.multiplyTransforms(pos, orn, shape[5], shape[6])
            for q in points:
                w, _ = p.multiplyTransforms(frame_pos, frame_orn, q, (0, 0, 0, 1))
                dx, dy = w[0] - base_pos[0], w[1] - base_pos[1]
                along = dx * math.cos(yaw) + dy * math.sin(yaw)
                across = -dx * math.sin(yaw) + dy * math.cos(yaw)
                lo_x, hi_x = min(lo_x, along - grow), max(hi_x, along + grow)
                wide = max(wide, abs(across) + grow)
    return lo_x, hi_x, wide


def test_the_body_box_holds_the_robot_as_it_walks_and_turns():
    from terraprobe.sim.rig import FOOTPRINT

    rig = make_rig(mission(bounds=(-4.0, -4.0, 6.0, 4.0)))
    rear, front, half_width = body_extent(rig)
    for forward, yaw_rate in ((0.0, 0.8), (0.0, -0.8), (0.4, 0.0), (-0.15, 0.0), (0.3, 0.8), (-0.1, -0.8)):
        for _ in range(15):
            rig.set_velocity(forward, yaw_rate)
            rig.step(0.2)
            r, f, w = body_extent(rig)
            rear, front, half_width = min(rear, r), max(front, f), max(half_width, w)
        assert rig.fall() is None, rig.fall()
    rig.close()
    box_rear = FOOTPRINT.offset - FOOTPRINT.length / 2
    box_front = FOOTPRINT.offset + FOOTPRINT.length / 2
    assert box_rear < rear and front < box_front and half_width < FOOTPRINT.width / 2
    # the box is the body's, not a loose bound: within 3 cm of what the robot reached
    assert rear - box_rear < 0.03 and box_front - front < 0.03 and FOOTPRINT.width / 2 - half_width < 0.03
    # the rear knees reach well past the trunk's half length (0.3235 m), and past the 0.3 m disk
    assert rear < -0.42
    assert FOOTPRINT.swept_radius == pytest.approx(math.hypot(0.475, 0.195))


def toe_reach(rig) -> float:
    """m: the farthest toe from the base centre, in the ground plane, the toe sphere included."""
    from terraprobe.sim.robot import FOOT_RADIUS

    p, c, rid = _pybullet(rig)
    base = p.getBasePositionAndOrientation(rid, physicsClientId=c)[0]
    toes = [j for j in range(p.getNumJoints(rid, physicsClientId=c))
            if b"toe" in p.getJointInfo(rid, j, physicsClientId=c)[12].lower()]
    assert len(toes) == 4
    return max(math.hypot(w[0] - base[0], w[1] - base[1])
               for w in (p.getLinkState(rid, j, physicsClientId=c)[0] for j in toes)) + FOOT_RADIUS


def _reach_over(rig, commands) -> float:
    """m: the farthest toe reach over 3 s of each (forward m/s, yaw rate rad/s) command."""
    reach = toe_reach(rig)
    for forward, yaw_rate in commands:
        for _ in range(15):
            rig.set_velocity(forward, yaw_rate, deadline=math.inf)
            rig.step(0.2)
            reach = max(reach, toe_reach(rig))
        assert rig.fall() is None, rig.fall()
    return reach


def test_the_toes_reach_further_the_faster_the_trot():
    """Standing, the toes lie under the hips and thigh offsets: hypot(0.2399, 0.051 + 0.083) =
    0.275 m plus the 0.0265 m toe sphere, 0.302 m, a little more with the legs' splay. Trotting,
    the stride carries them out by about 0.11 m per m/s: within 1 cm of ``TOE_REACH_M +
    TOE_REACH_S * v`` at 0.4 and 1 m/s (straight, and turning at the rig's 0.8 rad/s)."""
    from terraprobe.sim.rig import TOE_REACH_M, TOE_REACH_S

    rig = make_rig(mission(bounds=(-8.0, -8.0, 10.0, 8.0)))
    standing = toe_reach(rig)
    assert standing == pytest.approx(TOE_REACH_M, abs=0.01) and standing > math.hypot(0.2399, 0.134) + 0.0265
    for speed in (0.4, 1.0):
        reach = _reach_over(rig, [(speed, 0.0), (speed, 0.8), (speed, -0.8)])
        assert reach == pytest.approx(TOE_REACH_M + TOE_REACH_S * speed, abs=0.01), (speed, reach)
    rig.close()


def test_along_a_path_the_planning_margin_holds_the_trotting_toes():
    """Paths keep the footprint disk plus ``PLANNING_MARGIN`` from lethal cells. At the missions'
    0.4 m/s the toes reach past the disk, but at least 4 cm short of the disk plus margin; the
    disk alone falls short of them even standing and turning on the spot (the limitation the
    README states)."""
    from terraprobe.map_view import PLANNING_MARGIN

    rig = make_rig(mission(bounds=(-6.0, -6.0, 8.0, 6.0)))
    disk = rig.footprint.radius
    careful = _reach_over(rig, [(0.0, 0.8), (0.0, -0.8), (-0.15, 0.0)])
    trot = _reach_over(rig, [(0.4, 0.0), (0.4, 0.8), (0.4, -0.8)])
    rig.close()
    assert disk < careful < trot < disk + PLANNING_MARGIN - 0.04, (careful, trot)
