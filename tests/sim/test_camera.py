"""Depth back-projects onto the known surfaces; the truth image names plants and water."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.sim.camera import depth_sigma
from terraprobe.types import SEMANTIC_CLASSES
from tests.sim.helpers import back_project, make_rig, mission

pytestmark = pytest.mark.sim

BLOCK = [1.0, -0.3, 1.4, 0.3]


@pytest.fixture(scope="module")
def scene():
    m = mission(
        patches=[
            {"name": "bush", "area": {"box": [1.2, 0.8, 3.0, 2.5]}, "cover": "plants"},
            {"name": "pond", "area": {"circle": [2.0, -1.5, 0.8]}, "cover": "water"},
        ],
        relief=[{"area": {"box": BLOCK}, "kind": "block", "height": 0.2}],
    )
    rig = make_rig(m, seed=4)
    yield rig
    rig.close()


def test_intrinsics_match_d435_fov(scene):
    f = scene.frame()
    k = f.intrinsics
    assert (k.width, k.height) == (320, 240) and f.depth.shape == (240, 320) and f.rgb.shape == (240, 320, 3)
    assert np.degrees(2 * np.arctan(k.width / 2 / k.fx)) == pytest.approx(69.0)
    assert np.degrees(2 * np.arctan(k.height / 2 / k.fy)) == pytest.approx(42.0)


def test_depth_lies_on_ground_and_block_top(scene):
    f = scene.frame()
    pts, v, u = back_project(f)
    x, y, z = pts.T
    sig = depth_sigma(np.linalg.norm(pts - f.camera_pose[:3, 3], axis=1))
    m = 0.05
    ground = (np.abs(y) > 0.5) & (y < 0.7) & (x > 0.5) & (x < 3.0) & ~((y < -0.6) & (x > 1.1))
    top = (x > BLOCK[0] + m) & (x < BLOCK[2] - m) & (y > BLOCK[1] + m) & (y < BLOCK[3] - m) & (z > 0.1)
    assert ground.sum() > 500 and top.sum() > 100
    assert np.median(np.abs(z[ground]) / (sig[ground] + 1e-4)) < 1.5
    assert np.percentile(np.abs(z[ground]), 95) < 4 * sig[ground].max() + 0.01
    assert np.median(np.abs(z[top] - 0.2)) < 0.01


def test_noise_free_depth_is_exact():
    rig = make_rig(mission(), depth_noise=False)
    f = rig.frame()
    pts, _, _ = back_project(f)
    assert np.percentile(np.abs(pts[:, 2]), 99) < 0.005
    rig.close()


def test_truth_classes(scene):
    plants = SEMANTIC_CLASSES.index("plants")
    water = SEMANTIC_CLASSES.index("water")
    f = scene.render_view((2.0, 0.2, 5.0), (2.0, 0.21, 0.0))
    pts, v, u = back_project(f)
    x, y, z = pts.T
    cls = f.truth[v, u]
    in_bush = (x > 1.35) & (x < 2.85) & (y > 0.95) & (y < 2.35)
    in_pond = (x - 2.0) ** 2 + (y + 1.5) ** 2 < 0.65**2
    bare = (y > -0.5) & (y < 0.6) & (x > 1.6) & (x < 3.0)
    assert in_bush.sum() > 200 and in_pond.sum() > 200 and bare.sum() > 200
    assert np.mean(cls[in_bush] == plants) > 0.97
    assert np.mean(cls[in_pond] == water) > 0.97
    assert np.mean(cls[bare] == 0) > 0.97
    # plants are not one flat box: varied heights, varied colours
    assert np.percentile(z[in_bush], 90) > 0.1
    assert len({tuple(c) for c in f.rgb[v[in_bush], u[in_bush]][::7]}) >= 5
    assert z[in_bush].std() > 0.03
    # bare ground is textured
    assert f.rgb[v[bare], u[bare]].std(axis=0).mean() > 5


def test_covers_do_not_collide(scene):
    import pybullet as p

    assert scene.world.body_class
    for b in scene.world.body_class:
        assert p.getCollisionShapeData(b, -1, physicsClientId=scene._cid) == ()


def test_ground_truth(scene):
    gt = scene.ground_truth(2.0, 1.5)
    assert (gt.patch, gt.cover, gt.ground) == ("bush", "plants", "hard")
    assert scene.ground_truth(2.0, -1.5).cover == "water"
    assert scene.ground_truth(0.0, 0.0).patch is None
    # how deep inside its patch a point lies: the bush box's nearest side, the pond's rim
    assert gt.edge_m == pytest.approx(0.7)  # x 2.0 is 0.8 from 1.2 and 1.0 from 3.0; y 1.5 is 0.7 and 1.0
    assert scene.ground_truth(1.25, 2.0).edge_m == pytest.approx(0.05)
    assert scene.ground_truth(2.3, -1.1).edge_m == pytest.approx(0.8 - 0.5)  # hypot(0.3, 0.4) = 0.5 from the centre
    assert scene.ground_truth(0.0, 0.0).edge_m is None


def test_ground_and_crust_under_plants_are_not_drawn_and_the_picture_is_the_same(monkeypatch):
    # plants over collapsible and over hard ground, bare collapsible ground beside them: what lies
    # under the opaque undergrowth (crust tiles, ground at z = 0) is skipped by the renderer, the
    # bare crust is drawn, and a world that draws everything renders the same pixels, depths and
    # labels
    from terraprobe.sim import visuals

    m = mission(patches=[
        {"name": "bush", "area": {"box": [2.0, -1.0, 3.2, 1.0]}, "cover": "plants", "ground": "collapsible"},
        {"name": "bare", "area": {"box": [3.2, -1.0, 4.0, 1.0]}, "cover": "none", "ground": "collapsible"},
        {"name": "grass", "area": {"box": [0.0, -2.4, 1.6, -1.2]}, "cover": "plants", "ground": "hard"},
    ])
    views = [((1.0, 0.0, 0.8), (2.8, 0.0, 0.0)), ((2.6, -1.8, 0.6), (2.6, 0.0, 0.0)), ((-0.5, -1.6, 0.7), (1.0, -1.6, 0.0))]

    def render_all():
        rig = make_rig(m, depth_noise=False)  # two renders of one view must agree exactly
        try:
            p, c = rig._p, rig._cid
            crust = rig.world.crust.bodies
            alpha = {b: p.getVisualShapeData(b, physicsClientId=c)[0][7][3] for b in crust}
            x = {b: p.getBasePositionAndOrientation(b, physicsClientId=c)[0][0] for b in crust}
            floors = rig.world.floors
            cx, _ = floors.grid.centres()
            return [rig.render_view(eye, target) for eye, target in views], alpha, x, floors.level, cx
        finally:
            rig.close()

    skipped, alpha, x, level, cx = render_all()
    hidden = [b for b in alpha if alpha[b] == 0.0]
    # 0.2 m tiles: under the bush, those 5 cm clear of its edges (centres within [2.15, 3.05]
    # m); none on the bare patch
    assert hidden and all(2.15 <= x[b] <= 3.05 for b in hidden)
    assert all(alpha[b] == 1.0 for b in alpha if x[b] > 3.3)
    # the 0.1 m ground cells at z = 0 under the grass that, grown by 0.15 m, lie inside it (their
    # centres 0.2 m or more inside its edges) are not cast: x centres 0.25 .. 1.35 m, y centres
    # -2.15 .. -1.45 m, 12 x 8 of its 16 x 12 cells; none under the bush (its ground is a void)
    assert (level == -1).sum() == 12 * 8 and ((level == -1) <= (cx < 1.6)).all()
    monkeypatch.setattr(visuals, "covered_cells", lambda grid, *args, **kwargs: np.zeros((grid.nx, grid.ny), bool))
    drawn, alpha_all, _, level_all, _ = render_all()
    assert all(a == 1.0 for a in alpha_all.values()) and (level_all >= 0).all()  # everything drawn
    for f0, f1 in zip(skipped, drawn):
        assert np.array_equal(f0.rgb, f1.rgb)
        assert np.array_equal(f0.depth, f1.depth)
        assert np.array_equal(f0.truth, f1.truth)


def test_links_outside_the_view_are_left_out_and_the_picture_is_the_same():
    from terraprobe.rig import ArmPhase
    from terraprobe.sim import camera as cam

    rig = make_rig(mission(), depth_noise=False, camera_latency=0.0)
    culler = rig._culler
    k = rig.intrinsics
    hidden_counts, arm_seen = [], False
    try:
        def compare():
            nonlocal arm_seen
            pose = rig.camera_pose()
            hidden = culler.outside(k, pose)
            hidden_counts.append(len(hidden))
            culled = cam.raw_render(rig._p, rig._cid, k, pose, culler)
            full = cam.raw_render(rig._p, rig._cid, k, pose, None)
            for a, b in zip(culled[2:], full[2:]):
                np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
            arm_seen |= bool(np.any(np.asarray(full[4]) == rig._rid))  # the robot shows

        rig.set_velocity(0.4, 0.0, deadline=math.inf)
        for _ in range(5):
            rig.step(0.2)
            compare()
        rig.stop()
        rig.step(0.4)
        rig.arm_probe((rig.state().pose.x + 0.6, rig.state().pose.y))
        for _ in range(12):
            rig.step(0.2)
            compare()
            if rig.arm_status().phase is ArmPhase.HOLDING and rig.arm_status().detail == "hold complete":
                rig.arm_retract()
    finally:
        rig.close()
    assert min(hidden_counts) >= 10  # most of the legs are behind or below the camera
    assert arm_seen  # the pressing arm is in the picture, and it was drawn
