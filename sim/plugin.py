"""Registers the pybullet rig as ``pybullet`` (plugin API 1). Imports no pybullet at import time."""

from __future__ import annotations

from terraprobe.hookspecs import hookimpl
from terraprobe.plugins_api import as_params
from terraprobe.sim.mission_schema import SimSections
from terraprobe.sim.params import PybulletRigParams


class PybulletRigFactory:
    """``factory(params, context)`` -> :class:`terraprobe.sim.rig.PybulletRig`; the mission's
    ``world``, ``materials`` and ``robot.model`` are this rig's (``mission_sections``)."""

    Params = PybulletRigParams
    mission_sections = SimSections

    def __new__(cls, params=None, context=None):
        from terraprobe.sim.rig import PybulletRig

        params = as_params(cls.Params, params)
        mission = context.mission
        seed = getattr(context, "seed", None)
        if seed is None:
            seed = mission.seed
        return PybulletRig(mission, params, int(seed))


@hookimpl
def terraprobe_rigs():
    return {"pybullet": PybulletRigFactory}
