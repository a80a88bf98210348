"""``report.json`` (DESIGN section 5, a contract): the :class:`Outcome` of a mission and the typed
:class:`Report` the runner, the CLI and the benchmarks share. One builder serves every path, so a
report written for an invalid mission carries the same keys as one of a run."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any


class Outcome(str, Enum):
    """How a mission ended. A ``str`` enum: ``Outcome.REACHED == "reached"``, and it writes as
    its value."""

    REACHED = "reached"  # the goal is within its tolerance
    FELL = "fell"  # trunk drop, tilt or trunk contact
    NO_PATH = "no_path"  # no safe way to the goal on the map
    STUCK = "stuck"  # no progress, recoveries exhausted
    TIMEOUT = "timeout"  # limits.sim_time reached
    ABORTED = "aborted"  # a plugin failed or the run was interrupted; the robot was stopped
    ERROR = "error"  # the mission file or the program failed

    def __str__(self) -> str:
        return self.value


@dataclass
class Report:
    """What a mission did. Times in s, distances in m, poses ``[x, y, yaw]`` (m, m, rad);
    ``probes``, ``falls``, ``safety_violations`` and ``events`` as the runner records them."""

    mission: str
    outcome: Outcome
    reason: str = ""
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    ticks: int = 0
    distance_m: float = 0.0
    probes: list[dict[str, Any]] = field(default_factory=list)
    falls: list[dict[str, Any]] = field(default_factory=list)
    regions_entered: list[str] = field(default_factory=list)
    final_pose: list[float] | None = None
    seed: int | None = None
    tree: str | None = None
    warnings: list[str] = field(default_factory=list)
    safety_violations: list[dict[str, Any]] = field(default_factory=list)
    events: list[list[Any]] = field(default_factory=list)  # [t (s), text]
    trajectory_hash: str | None = None  # same mission and seed, same hash (runner.trajectory_hash)
    perception_stops: list[dict[str, Any]] = field(default_factory=list)  # {"t", "until", "cause"}
    problems: list[str] | None = None  # an invalid mission's problems, FILE:LINE: key: message

    def to_dict(self) -> dict[str, Any]:
        """report.json's object (the contract's keys first, in the documented order)."""
        out = {
            "mission": self.mission, "outcome": Outcome(self.outcome).value, "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s, "ticks": self.ticks, "distance_m": self.distance_m,
            "probes": self.probes, "falls": self.falls, "regions_entered": self.regions_entered,
            "final_pose": self.final_pose, "reason": self.reason, "seed": self.seed, "tree": self.tree,
            "warnings": self.warnings, "safety_violations": self.safety_violations, "events": self.events,
            "trajectory_hash": self.trajectory_hash, "perception_stops": self.perception_stops,
        }
        if self.problems is not None:
            out["problems"] = self.problems
        return out


def write_report(out_dir: str | Path, report: Report | dict[str, Any]) -> Path:
    """Write ``OUT/report.json``; returns its path."""
    data = report.to_dict() if isinstance(report, Report) else report
    path = Path(out_dir) / "report.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path
