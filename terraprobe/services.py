"""The live components of one mission run, shared by the behaviours.

Behaviours stay thin: they read and write the blackboard and call these services, each small
and of one concern:

* :attr:`MissionServices.calls`, a :class:`terraprobe.calls.PluginCaller`: the one sandbox every
  plugin and rig call goes through, where a plugin that raises, returns NaN or hangs is named and
  turned into an ``aborted`` mission;
* :attr:`MissionServices.maps`, a :class:`terraprobe.map_view.MapView`: the terrain maps with the
  mission's overlays (ground stood on, found blind, given up on) and the costmap;
* :attr:`MissionServices.safety`, a :class:`terraprobe.safety.SafetyMonitor`: what the footprint
  may touch, under the policy the runner sets once from the tree;
* :attr:`MissionServices.log`, a :class:`terraprobe.mission_log.MissionLog`: events, presses and
  the reasons a mission ends early.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from terraprobe.calls import PLUGIN_CALL_TIMEOUT_S, PluginCaller, PluginCallError, finite_or_raise
from terraprobe.map_view import MapView
from terraprobe.mission_log import MissionLog
from terraprobe.plugins_api import ForceSensor, PathPlanner, ProbePlanner, Segmenter
from terraprobe.rig import Rig
from terraprobe.safety import SafetyMonitor
from terraprobe.schema import Mission

if TYPE_CHECKING:
    from terraprobe.terrain import TerrainMapper

__all__ = ["MissionServices", "PLUGIN_CALL_TIMEOUT_S", "PluginCallError", "finite_or_raise"]


@dataclass
class MissionServices:
    """Everything the behaviours call during a run: the mission, the rig, the plugins, and the
    four services built from them (``calls``, ``maps``, ``safety``, ``log``).

    ``footprint_radius`` (m) defaults to the rig's ``footprint.radius``, its one owner."""

    mission: Mission
    rig: Rig
    mapper: "TerrainMapper"
    segmenter: Segmenter | None
    path_planner: PathPlanner | None
    probe_planner: ProbePlanner | None
    force_sensor: ForceSensor | None
    recorder: Any = None
    footprint_radius: float | None = None
    calls: PluginCaller = field(default_factory=PluginCaller)
    log: MissionLog = field(init=False)
    maps: MapView = field(init=False)
    safety: SafetyMonitor = field(init=False)

    def __post_init__(self) -> None:
        if self.footprint_radius is None:
            self.footprint_radius = float(self.rig.footprint.radius)
        self.log = MissionLog(self.now, self.recorder)
        self.maps = MapView(self.mapper, self.footprint_radius, self.mission.probing.coverage, self.calls.timed,
                            turn_room=self.rig.footprint.swept_radius)
        self.safety = SafetyMonitor(self.maps, self.rig, self.log, self.mission.terrain.lethal_below)

    def now(self) -> float:
        """Mission clock (s)."""
        return self.rig.time

    def abort(self, reason: str) -> None:
        """Stop the robot and end the mission as ``aborted`` (the first reason wins)."""
        self.log.aborted(reason)
        try:  # bounded: the rig may be what hung; the runner stops it again at the end
            self.calls.call("rig stop", self.rig.stop)
        except PluginCallError as exc:
            self.log.event(f"{exc}")
