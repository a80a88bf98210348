"""Typed errors. Planners raise them; one place (the behaviours) turns them into outcomes."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from terraprobe.diagnostics import Problem


class TerraprobeError(Exception):
    """Base of every error terraprobe raises on purpose."""


class MissionError(TerraprobeError):
    """A mission file or override is invalid. ``problems`` holds every problem found."""

    def __init__(self, problems: list["Problem"]):
        self.problems = problems
        super().__init__("\n".join(str(p) for p in problems))


class PluginError(TerraprobeError):
    """A plugin failed: to import, in a hook, or in a call. The message names the plugin."""

    def __init__(self, plugin: str, call: str, message: str):
        self.plugin = plugin
        self.call = call
        super().__init__(f"plugin {plugin!r} failed in {call}: {message}")


class PlanningError(TerraprobeError):
    """Base of planner errors."""


class NoPathError(PlanningError):
    """No path exists from start to goal through non-lethal cells."""


class StartBlockedError(NoPathError):
    """The start cell itself is lethal or outside the map."""


class GoalBlockedError(NoPathError):
    """The goal cell is lethal or outside the map."""


class NoProbePointError(PlanningError):
    """No reachable probe point exists for a region from any standable pose."""
