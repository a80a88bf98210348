"""The hooks a terraprobe plugin implements (plugin API version 1, see docs/plugins.md).

Every hook takes no arguments and returns a mapping from a registered name to a *factory*. A
factory is a class (or callable) called as ``factory(params, context)``, where ``params`` is the
validated ``with:`` mapping of the mission (an instance of the factory's ``Params`` pydantic model
when it declares one, else an empty dict) and ``context`` is a
:class:`terraprobe.plugins_api.PluginContext`. Behaviours are the one exception: their factory is
called as ``factory(name, params, context)`` and returns a ``py_trees`` behaviour.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import pluggy

PROJECT = "terraprobe"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)

Factory = Callable[..., Any]


@hookspec
def terraprobe_segmenters() -> Mapping[str, Factory]:
    """Segmenters: ``factory(params, context)`` returns an object whose
    ``segment(frame: RGBDFrame) -> Segmentation`` labels every pixel with a class index; the
    factory's ``classes`` (optional) are what a mission's class names are checked against; the
    object's ``rate_hz`` (optional, Hz) caps the frames a second it is given, and so mapped."""


@hookspec
def terraprobe_path_planners() -> Mapping[str, Factory]:
    """Path planners: ``plan(costmap, start_xy, goal_xy) -> Path`` over a
    :class:`terraprobe.terrain.Costmap`; raise :class:`terraprobe.errors.NoPathError` when the
    goal cannot be reached without crossing a lethal cell."""


@hookspec
def terraprobe_probe_planners() -> Mapping[str, Factory]:
    """Probe planners: ``plan(region_cells_xy, robot_xy, reach, costmap) -> ProbeTarget``; raise
    :class:`terraprobe.errors.NoProbePointError` when no point can be probed (paper 5.3)."""


@hookspec
def terraprobe_force_sensors() -> Mapping[str, Factory]:
    """Force-sensor backends: ``start(now)``, ``poll(now) -> list[ForceSample]`` (normal force N,
    stamp s, validity flag), ``stop()``; see :class:`terraprobe.plugins_api.ForceSensor`."""


@hookspec
def terraprobe_behaviours() -> Mapping[str, Factory]:
    """py_trees behaviours usable in trees by name: ``factory(name, params, context)`` returns a
    ``py_trees.behaviour.Behaviour``."""


@hookspec
def terraprobe_trees() -> Mapping[str, Factory]:
    """Named trees: ``factory(params, context)`` returns a tree node in the mission's inline
    tree syntax (DESIGN section 4), e.g. ``{"sequence": "mission", "children": [...]}``."""


@hookspec
def terraprobe_rigs() -> Mapping[str, Factory]:
    """Rigs: ``factory(params, context)`` returns a :class:`terraprobe.rig.Rig` built for
    ``context.mission`` (the pybullet AlienGo rig is built in as ``pybullet``). A rig that owns
    mission keys (the simulated rig's ``world``) names their model as the factory's
    ``mission_sections`` (:func:`terraprobe.components.rig_sections`)."""
