"""How high a rock field or a step the simulated AlienGo can walk: the calibration behind
``terrain.geometry.critical_step`` (docs/terrain.md).

Each trial builds a world with hard ground and one relief across the whole width (a seeded
``rocks`` field 1.5 m deep, or a ``block`` the robot must climb onto), starts the robot 1.5 m
before it and trots straight at the mission speed for 12 s (the base holds its line with a
proportional yaw-rate command), with real pybullet physics and no perception. A trial falls
when the rig reports a fall. Run it with::

    python -m terraprobe.benchmarks.step_calibration [--heights 0.04,0.06,...] [--seeds 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from terraprobe.plugins_api import PluginContext
from terraprobe.schema import Mission
from terraprobe.sim.mission_schema import sim_mission

#: How long each trial walks (s of mission time) and the command period (s).
WALK_S = 12.0
PERIOD_S = 0.2


def trial_mission(kind: str, height: float, seed: int, speed: float = 0.4) -> Mission:
    """The trial world: hard ground, ``kind`` (rocks | block) of ``height`` m across x 1.5..3 m
    (rocks) or from x 1.5 m on (block)."""
    area = [1.5, -2.5, 3.0, 2.5] if kind == "rocks" else [1.5, -2.5, 7.5, 2.5]
    return sim_mission({
        "terraprobe": 1, "name": f"step-{kind}-{round(height * 100)}cm", "seed": seed,
        "world": {"bounds": [-1.0, -2.5, 7.5, 2.5], "ground": "hard", "patches": [],
                  "relief": [{"area": {"box": area}, "kind": kind, "height": height}]},
        "robot": {"start": [0.0, 0.0, 0.0], "speed": speed},
        "goal": {"position": [7.0, 0.0]},
    })


def walk(kind: str, height: float, seed: int) -> dict:
    """One trial; ``{"kind", "height", "seed", "fell", "t", "x"}`` (fall time s, x reached m)."""
    from terraprobe.sim.plugin import PybulletRigFactory

    mission = trial_mission(kind, height, seed)
    rig = PybulletRigFactory({"camera_processes": 0}, PluginContext(mission=mission, seed=seed))
    try:
        fall = None
        while rig.time < WALK_S and fall is None:
            pose = rig.state().pose
            yaw_rate = max(-0.5, min(0.5, -1.5 * pose.yaw - 1.0 * pose.y))
            rig.set_velocity(mission.robot.speed, yaw_rate)
            rig.step(PERIOD_S)
            fall = rig.fall()
        x = float(rig.state().pose.x)
        return {"kind": kind, "height": height, "seed": seed, "fell": fall is not None,
                "t": round(fall.stamp, 2) if fall else None, "reason": fall.reason if fall else None, "x": round(x, 2)}
    finally:
        rig.close()


def calibrate(heights: Sequence[float], seeds: int, kinds: Sequence[str] = ("rocks", "block")) -> list[dict]:
    """Every (kind, height, seed) trial, in order."""
    return [walk(kind, h, s) for kind in kinds for h in heights for s in range(seeds)]


def table(trials: list[dict]) -> list[dict]:
    """Falls per (kind, height): ``{"kind", "height", "trials", "falls", "fall_rate"}``."""
    out: dict[tuple[str, float], dict] = {}
    for t in trials:
        row = out.setdefault((t["kind"], t["height"]), {"kind": t["kind"], "height": t["height"], "trials": 0, "falls": 0})
        row["trials"] += 1
        row["falls"] += int(t["fell"])
    for row in out.values():
        row["fall_rate"] = row["falls"] / row["trials"]
    return list(out.values())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m terraprobe.benchmarks.step_calibration",
                                     description="Fall rate of the simulated robot against rock and step height.")
    parser.add_argument("--heights", default="0.04,0.06,0.08,0.10,0.12,0.15", help="relief heights (m), comma-separated")
    parser.add_argument("--seeds", type=int, default=5, help="trials per kind and height (seeds 0..N-1)")
    parser.add_argument("--kinds", default="rocks,block", help="rocks, block or both")
    parser.add_argument("--json", action="store_true", help="print the trials and the table as JSON")
    args = parser.parse_args(argv)
    heights = [float(h) for h in args.heights.split(",")]
    trials = calibrate(heights, args.seeds, args.kinds.split(","))
    rows = table(trials)
    if args.json:
        print(json.dumps({"trials": trials, "table": rows}, indent=1))
    else:
        print(f"{'kind':6s} {'height m':>8s} {'falls':>9s}")
        for r in rows:
            print(f"{r['kind']:6s} {r['height']:8.2f} {r['falls']:4d} / {r['trials']:<3d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
