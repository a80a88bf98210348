"""What happened in a mission: its events, its presses, and why it must end early.

The behaviours write here; the runner reads it to decide the outcome (``aborted``, ``no_path``,
``stuck``) and writes it into the report (``events``, ``probes``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


class MissionLog:
    """Events (mission time s, text), presses, and the reasons that end a mission.

    ``clock`` returns mission time (s); ``recorder``, when given, receives every event too."""

    def __init__(self, clock: Callable[[], float], recorder: Any = None) -> None:
        self.clock = clock
        self.recorder = recorder
        self.events: list[tuple[float, str]] = []
        #: One dict per press, in the report's ``probes`` form.
        self.probes: list[dict] = []
        #: Why the mission is aborted (a plugin failed); the first reason wins.
        self.abort_reason: str | None = None
        #: Why no path leads to the goal; the runner ends ``no_path`` once the robot stands.
        self.no_path_reason: str | None = None
        #: Why the mission is stuck (no progress, recoveries exhausted): the runner ends ``stuck``.
        self.stuck_reason: str | None = None

    def event(self, text: str) -> None:
        """Log ``text`` at the current mission time."""
        self.events.append((self.clock(), text))
        if self.recorder is not None:
            self.recorder.log_event(text)

    def aborted(self, reason: str) -> bool:
        """Record ``reason`` as why the mission aborts; False when an earlier reason stands."""
        if self.abort_reason is not None:
            return False
        self.abort_reason = reason
        self.event(f"abort: {reason}")
        return True
