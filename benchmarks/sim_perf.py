"""Pybullet rig performance: real-time factor walking with the camera on, and probe duration.

``sim_rtf``: simulated seconds per wall second while trotting at 0.4 m/s and taking the
camera's 320 x 240 RGB-D frame every 0.2 s (5 Hz, the paper's rate; the rig's defaults: the
camera renders in its own process, frames arrive 0.1 s after capture) over a scene with plants,
water, rocks and a block ahead (median of ``repeats`` (5) runs of 4 simulated seconds).
``probe_sim_s``: simulated seconds one full probe takes (aim, press, hold, retract) on hard
ground at 0.6 m (median). Also reported: ``physics_rtf`` (no camera) and ``frame_ms`` (one
render of the present view in the rig's own process, ``camera_latency: 0``: the median of five,
after a first one that builds the per-pixel rays).
Run: ``python -m terraprobe.benchmarks.sim_perf`` (or ``python benchmarks/sim_perf.py``).
"""

from __future__ import annotations

import json
import math
import statistics
import time


def _mission():
    from terraprobe.sim.mission_schema import sim_mission

    return sim_mission({
        "terraprobe": 1, "name": "sim-perf",
        "world": {"bounds": [-1.0, -3.0, 10.0, 3.0], "ground": "hard",
                  "patches": [{"name": "bush", "area": {"box": [3.0, 0.5, 5.0, 2.5]}, "cover": "plants",
                               "ground": "soft"},
                              {"name": "pond", "area": {"circle": [4.0, -1.5, 0.8]}, "cover": "water",
                               "ground": "pit"}],
                  "relief": [{"area": {"circle": [2.5, 0.0, 0.5]}, "kind": "rocks", "height": 0.06},
                             {"area": {"box": [6.0, -0.5, 6.5, 0.5]}, "kind": "block", "height": 0.3}]},
        "goal": {"position": [9.0, 0.0]},
    })


def _rig(**params):
    from terraprobe.plugins_api import PluginContext
    from terraprobe.sim.plugin import PybulletRigFactory

    return PybulletRigFactory(PybulletRigFactory.Params(**params), PluginContext(mission=_mission(), seed=0))


def _walk(rig, sim_s: float, camera: bool) -> float:
    rig.set_velocity(0.4, 0.0, deadline=math.inf)
    if camera:
        rig.frame()  # the camera starts (its renderers fork) outside the timed walk
    t0 = time.perf_counter()
    for _ in range(int(round(sim_s / 0.2))):
        rig.step(0.2)
        if camera:
            rig.frame()
    return sim_s / (time.perf_counter() - t0)


def run(repeats: int = 5) -> dict[str, float]:
    from terraprobe.rig import ArmPhase

    rtf, phys, frame_ms, probe_s = [], [], [], []
    for _ in range(repeats):
        rig = _rig()
        try:
            rtf.append(_walk(rig, 4.0, camera=True))
            phys.append(_walk(rig, 2.0, camera=False))
        finally:
            rig.close()
        rig = _rig(camera_latency=0.0)
        try:
            rig.set_velocity(0.4, 0.0, deadline=math.inf)
            rig.step(2.0)
            rig.frame()  # the first frame builds the per-pixel rays and shading tables
            times = []
            for _ in range(5):
                t0 = time.perf_counter()
                rig.frame()
                times.append(time.perf_counter() - t0)
            frame_ms.append(statistics.median(times) * 1000)
        finally:
            rig.close()
        rig = _rig()
        try:
            x, y = rig.state().pose.x, rig.state().pose.y
            start = rig.time
            rig.arm_probe((x + 0.6, y))
            while rig.time - start < 10:
                rig.step(0.05)
                st = rig.arm_status()
                if st.phase is ArmPhase.HOLDING and st.detail == "hold complete":
                    rig.arm_retract()
                if st.phase is ArmPhase.STOWED and rig.time - start > 0.1:
                    break
            probe_s.append(rig.time - start)
        finally:
            rig.close()
    return {
        "sim_rtf": statistics.median(rtf),
        "probe_sim_s": statistics.median(probe_s),
        "physics_rtf": statistics.median(phys),
        "frame_ms": statistics.median(frame_ms),
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=1))
