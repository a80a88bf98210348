"""Built-in force-sensor backends (``sim``, ``replay``, ``faulty``) and the paper's sliding-window mean.

Registered through the same hook a third-party plugin uses (DESIGN section 6).
"""

from __future__ import annotations

from terraprobe.hookspecs import hookimpl
from terraprobe.plugins.sensors.faulty import FaultyForceSensor, FaultyParams
from terraprobe.plugins.sensors.replay import ReplayForceSensor, ReplayParams, load_force_log, save_force_log
from terraprobe.plugins.sensors.sim import SimForceSensor, SimParams
from terraprobe.plugins.sensors.window import MAX_FORCE_N, sliding_window_mean, validity_flags

__all__ = [
    "FaultyForceSensor",
    "FaultyParams",
    "MAX_FORCE_N",
    "ReplayForceSensor",
    "ReplayParams",
    "SimForceSensor",
    "SimParams",
    "load_force_log",
    "save_force_log",
    "sliding_window_mean",
    "validity_flags",
]


@hookimpl
def terraprobe_force_sensors():
    return {"sim": SimForceSensor, "replay": ReplayForceSensor, "faulty": FaultyForceSensor}
