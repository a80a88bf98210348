"""Same mission and seed: the same trajectory."""

from __future__ import annotations

import math

import pytest

from tests.sim.helpers import make_rig, mission, probe, trajectory_hash

pytestmark = pytest.mark.sim


def _run(seed):
    m = mission(patches=[{"name": "c", "area": {"box": [2.0, -1.0, 3.0, 1.0]}, "ground": "collapsible"}],
                relief=[{"area": {"circle": [1.0, 0.5, 0.4]}, "kind": "rocks", "height": 0.06}])
    rig = make_rig(m, seed=seed, force_noise_std=1.5)
    poses = []
    f, _ = probe(rig, (0.6, 0.1))
    rig.set_velocity(0.4, 0.1, deadline=math.inf)
    for _ in range(30):
        rig.step(0.1)
        s = rig.state()
        poses.append((s.pose.x, s.pose.y, s.pose.yaw, s.z))
    depth = rig.frame().depth.copy()
    rig.close()
    return trajectory_hash(poses), f, depth


def test_same_seed_same_trajectory():
    a, fa, da = _run(7)
    b, fb, db = _run(7)
    assert a == b and fa == fb
    assert (da == db).all()
