"""Decorators that measure time on the mission clock (py_trees' own Timeout uses wall time)."""

from __future__ import annotations

from collections.abc import Callable

import py_trees

Status = py_trees.common.Status


class MissionTimeout(py_trees.decorators.Decorator):
    """FAILURE when the child is still RUNNING ``duration`` s of mission time after it started."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration: float, clock: Callable[[], float]):
        super().__init__(name=name, child=child)
        self.duration = float(duration)
        self.clock = clock
        self.finish_time = 0.0

    def initialise(self) -> None:
        self.finish_time = self.clock() + self.duration
        self.feedback_message = ""

    def update(self) -> Status:
        now = self.clock()
        if self.decorated.status == Status.RUNNING and now >= self.finish_time:
            self.feedback_message = f"timed out after {self.duration:.1f} s (mission clock)"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        if self.decorated.status == Status.RUNNING:
            self.feedback_message = f"{self.finish_time - now:.1f} s left"
        return self.decorated.status
