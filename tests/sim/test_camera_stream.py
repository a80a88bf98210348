"""The camera stream: capture clock, latency, and the forked renderer showing what the physics has."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.rig import ArmPhase
from tests.sim.helpers import make_rig, mission

pytestmark = pytest.mark.sim


def _same(a, b) -> None:
    assert a.stamp == b.stamp
    np.testing.assert_array_equal(a.camera_pose, b.camera_pose)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.truth, b.truth)


def test_frames_are_captured_on_the_camera_clock_and_delivered_after_the_latency():
    rig = make_rig(mission(), camera_hz=5.0, camera_latency=0.1)
    try:
        assert rig.frame().stamp == 0.0  # the first frame is the capture at t = 0
        rig.set_velocity(0.4, 0.0, deadline=math.inf)
        poses = {}
        for k in range(1, 8):
            rig.step(0.2)
            poses[round(rig.time, 6)] = rig.camera_pose()
            f = rig.frame()
            # at 0.2 k s the newest capture at least 0.1 s old is the one at 0.2 (k - 1) s
            assert f.stamp == pytest.approx(0.2 * (k - 1), abs=1e-9)
            if k > 1:
                np.testing.assert_array_equal(f.camera_pose, poses[round(f.stamp, 6)])
        assert rig.frame() is f  # asked twice at one time: the same frame
    finally:
        rig.close()


def test_a_latency_of_many_frames_is_kept():
    # 20 Hz and 0.5 s: ten captures are younger than the latency at any time
    rig = make_rig(mission(), camera_hz=20.0, camera_latency=0.5)
    try:
        rig.set_velocity(0.4, 0.0, deadline=math.inf)
        for t in (0.2, 0.6, 1.0, 1.3):
            rig.step(t - rig.time)
            assert rig.frame().stamp == pytest.approx(max(0.0, t - 0.5), abs=1e-9)
    finally:
        rig.close()


def test_latency_zero_renders_the_present():
    rig = make_rig(mission(), camera_latency=0.0)
    try:
        rig.set_velocity(0.4, 0.0, deadline=math.inf)
        rig.step(0.6)
        f = rig.frame()
        assert f.stamp == pytest.approx(0.6)
        np.testing.assert_array_equal(f.camera_pose, rig.camera_pose())
    finally:
        rig.close()


def _probe_run(**params):
    """Frames (one per 0.2 s) while walking 1 s then probing collapsible ground in view."""
    m = mission(patches=[{"name": "c", "area": {"box": [0.95, -1.0, 2.5, 1.0]}, "ground": "collapsible"}])
    rig = make_rig(m, depth_noise=False, **params)
    frames = []
    try:
        rig.set_velocity(0.4, 0.0, deadline=math.inf)
        for _ in range(5):
            rig.step(0.2)
            frames.append(rig.frame())
        rig.stop()
        rig.step(0.4)
        frames.append(rig.frame())
        x, y = rig.state().pose.x, rig.state().pose.y
        rig.arm_probe((x + 0.7, y))
        pressed = False
        for _ in range(20):
            rig.step(0.2)
            frames.append(rig.frame())
            st = rig.arm_status()
            pressed |= st.phase is ArmPhase.HOLDING
            if st.phase is ArmPhase.HOLDING and st.detail == "hold complete":
                rig.arm_retract()
        removed = len(rig.world.crust.removed)
    finally:
        rig.close()
    return frames, pressed, removed


def test_the_forked_renderer_shows_what_an_in_process_render_shows():
    forked, pressed, removed = _probe_run(camera_latency=0.1, camera_processes=2)
    local, _, removed_local = _probe_run(camera_latency=0.1, camera_processes=0)
    now, _, _ = _probe_run(camera_latency=0.0)  # rendered at the capture instants themselves
    assert pressed and removed > 0 and removed_local == removed  # the probe broke tiles in view
    assert len(forked) == len(local) == len(now)
    for a, b in zip(forked, local):
        _same(a, b)
    # the frame delivered at t was rendered at t - 0.2 s by the same physics
    by_stamp = {round(f.stamp, 6): f for f in now}
    matched = 0
    for f in forked[1:]:
        g = by_stamp.get(round(f.stamp, 6))
        if g is not None:
            _same(f, g)
            matched += 1
    assert matched >= len(forked) - 3  # all but the first frames and the pause before the probe


def test_depth_noise_is_keyed_by_capture_not_by_process():
    def run(processes, noise=True):
        rig = make_rig(mission(), seed=3, camera_processes=processes, depth_noise=noise)
        try:
            rig.set_velocity(0.4, 0.0, deadline=math.inf)
            out = []
            for _ in range(4):
                rig.step(0.2)
                out.append(rig.frame().depth.astype(np.float64))
            return out
        finally:
            rig.close()

    one, two, local, clean = run(1), run(2), run(0), run(2, noise=False)
    for a, b, c in zip(one, two, local):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    # the two renderers take the captures in turn, yet no two frames share a noise pattern
    valid = [(d > 0) & (c > 0) for d, c in zip(two, clean)]
    both = valid[1] & valid[2]
    noise = [d - c for d, c in zip(two, clean)]
    assert both.sum() > 10_000
    assert np.mean(noise[1][both] == noise[2][both]) < 0.01
