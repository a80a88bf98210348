"""A trot gait in joint space: foot trajectories in the hip frames, solved by analytic leg IK.

Diagonal pairs (FR+RL, FL+RR) alternate: a stance half-cycle moves the foot backwards at the
commanded speed, a swing half-cycle brings it forward on a raised sine arc. Stance feet also
lengthen or shorten with the trunk's roll and pitch so that the legs level the trunk. All
vertical support comes from the feet: the gait only sets joint position targets, which the
pybullet motors track under the AlienGo's torque limits.

When the command is zero the stride and the lift ramp to zero and the phase stops, so the robot
stands on four feet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from terraprobe.sim.robot import HIP_XY, THIGH_OFFSET, leg_ik

#: Phase offset of each leg (FR, FL, RR, RL): diagonal pairs in anti-phase.
PHASE_OFFSET = np.array([0.0, 0.5, 0.5, 0.0])


@dataclass
class GaitParams:
    """Trot parameters: cycle period (s), stance height (m), swing lift (m), level gains."""

    period: float = 0.36
    duty: float = 0.6  # fraction of the cycle a foot is on the ground
    height: float = 0.38
    lift: float = 0.07
    level_gain: float = 0.6  # m of leg length per m of height error from roll/pitch
    ramp_time: float = 0.25  # s, to blend the gait in and out


class TrotGait:
    """Stateful trot: :meth:`update` advances the phase and returns 12 joint targets (rad)."""

    def __init__(self, params: GaitParams | None = None) -> None:
        self.p = params or GaitParams()
        self.phase = 0.0
        self.blend = 0.0  # 0 standing .. 1 trotting

    @property
    def moving(self) -> bool:
        return self.blend > 0.0

    def update(self, dt: float, forward: float, yaw_rate: float, roll: float, pitch: float,
               shift: np.ndarray | None = None) -> np.ndarray:
        """Advance by ``dt`` (s) for a command (m/s, rad/s) and trunk attitude (rad); ``shift``
        (m, base frame) moves the trunk over the feet (the feet move by ``-shift``)."""
        p = self.p
        want = abs(forward) > 1e-3 or abs(yaw_rate) > 1e-3
        step = dt / p.ramp_time
        self.blend = min(1.0, self.blend + step) if want else max(0.0, self.blend - step)
        if self.blend > 0.0:
            self.phase = (self.phase + dt / p.period) % 1.0
        beta = p.duty
        t_stance = p.period * beta
        sin_pitch, sin_roll = math.sin(pitch), math.sin(roll)
        q: list[float] = []
        for (hx, hy), offset, phase_offset in _LEGS:
            phase = (self.phase + phase_offset) % 1.0
            # planar velocity of the ground under the foot (base frame) -> stride (m)
            sx = (forward - yaw_rate * hy) * t_stance * self.blend
            sy = yaw_rate * hx * t_stance * self.blend
            if phase < beta:  # stance: +s/2 -> -s/2 linearly
                frac, lift = 0.5 - phase / beta, 0.0
            else:  # swing: -s/2 -> +s/2 on a cosine profile, raised on a sine arc
                s = (phase - beta) / (1.0 - beta)
                frac = -0.5 * math.cos(math.pi * s)
                lift = p.lift * self.blend * math.sin(math.pi * s)
            x = sx * frac
            y = offset + sy * frac
            level = p.level_gain * (hx * sin_pitch - hy * sin_roll)  # a leg under the low side gets longer
            z = -p.height + lift - level
            if shift is not None:
                x = x - shift[0]
                y = y - shift[1]
            q.extend(leg_ik(x, y, z, offset))
        return np.array(q)


#: Per leg (FR, FL, RR, RL): hip position (m), thigh offset (m), phase offset, as plain floats.
_LEGS = [((float(h[0]), float(h[1])), float(o), float(f)) for h, o, f in zip(HIP_XY, THIGH_OFFSET, PHASE_OFFSET)]
