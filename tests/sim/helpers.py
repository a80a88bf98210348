"""Mission builders and tiny local formulas for the sim tests (kept independent of the rig)."""

from __future__ import annotations

import hashlib

import numpy as np

from terraprobe.plugins_api import PluginContext
from terraprobe.schema import Mission
from terraprobe.sim.mission_schema import sim_mission


def mission(patches=(), relief=(), bounds=(-1.0, -2.5, 6.0, 2.5), ground="hard", seed=0, **extra) -> Mission:
    return sim_mission(
        {
            "terraprobe": 1,
            "name": "sim-test",
            "seed": seed,
            "world": {"bounds": list(bounds), "ground": ground, "patches": list(patches), "relief": list(relief)},
            "goal": {"position": [5.0, 0.0]},
            # the probe tests press out to 0.77 m: the rig's full band, beyond the missions' default
            "probing": {"reach": [0.4, 0.8]},
            **extra,
        }
    )


def make_rig(m: Mission, seed: int = 0, **params):
    from terraprobe.sim.plugin import PybulletRigFactory

    return PybulletRigFactory(PybulletRigFactory.Params(**params), PluginContext(mission=m, seed=seed))


def collapsibility(force_n: float, f_hard: float = 100.0) -> float:
    """Paper Eq. 5."""
    return max(f_hard - force_n, 0.0) / f_hard


def probe(rig, target, window: float = 0.5, timeout: float = 6.0) -> tuple[float, float]:
    """Run one full probe; (mean tip force over the last ``window`` s of the hold (N), sim s)."""
    from terraprobe.rig import ArmPhase

    t0 = rig.time
    rig.arm_probe(target)
    while rig.time - t0 < timeout:
        rig.step(0.05)
        st = rig.arm_status()
        if st.phase is ArmPhase.HOLDING and st.detail == "hold complete":
            break
        assert st.phase is not ArmPhase.FAULT, st.detail
    forces = [s.force_n for s in rig.tip_samples(rig.time - window)]
    rig.arm_retract()
    while rig.arm_status().phase is not ArmPhase.STOWED and rig.time - t0 < timeout + 3:
        rig.step(0.05)
    return float(np.mean(forces)), rig.time - t0


def back_project(frame) -> np.ndarray:
    """(N, 3) map-frame points of every valid depth pixel, and their (v, u) indices."""
    k = frame.intrinsics
    v, u = np.nonzero(frame.depth > 0)
    z = frame.depth[v, u].astype(float)
    pts = np.stack([(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z, np.ones_like(z)])
    world = (frame.camera_pose @ pts)[:3].T
    return world, v, u


def trajectory_hash(poses) -> str:
    arr = np.round(np.asarray(poses, dtype=float), 6)
    return hashlib.sha256(arr.tobytes()).hexdigest()
