"""Behaviours of the benchmark's baseline policies (docs/benchmark.md).

``periodic-probe-point``: the prior work the paper contrasts with (probing at fixed intervals,
whatever the camera sees): every ``every`` m walked it sets a probe target on the path ahead.
``reveal-truth``: the ``oracle`` policy's knowledge: every questionable region gets its true
collapsibility as soon as the map holds it (simulated rigs only, from ``rig.ground_truth``).
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.behaviours.base import MissionBehaviour, Status
from terraprobe.navigation import points_ahead
from terraprobe.plugins_api import ProbeTarget

#: Collapsibility the oracle assigns to each ground material: hard reads F_hard (C = 0), soft
#: the middle of its documented band (0.2-0.6), collapsible ground and pits give way (C = 1).
TRUE_COLLAPSIBILITY: dict[str, float] = {"hard": 0.0, "soft": 0.4, "collapsible": 1.0, "pit": 1.0}
#: Cells of a region the oracle looks up (evenly spread); the worst material among them wins.
REVEAL_SAMPLES = 400
#: Growth (fraction of its cells) after which a revealed region is looked at again.
REGROW_FRACTION = 0.2
#: C from which ground gives way under a foot (DESIGN: collapsible ground reads C >= 0.8).
GIVES_WAY = 0.8


class PeriodicProbeParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    every: float = Field(2.0, gt=0, le=100)  # m walked between two probes
    ahead: float = Field(0.55, gt=0, le=3)  # m along the path ahead to the probe point


class PeriodicProbePoint(MissionBehaviour):
    """SUCCESS with ``target`` (a point ``ahead`` m along the path, pressed from where the robot
    stands) and ``region`` (the region under it, or None) once ``every`` m have been walked since
    the last probe; FAILURE (nothing due) otherwise. The first probe is due after ``every`` m."""

    Params = PeriodicProbeParams
    reads = ("path",)
    writes = ("target", "region")

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        self._walked = 0.0  # m since the last probe
        self._last_xy: np.ndarray | None = None

    def update(self) -> Status:
        services = self.services
        xy = np.asarray(services.rig.state().pose.xy, dtype=float)
        if self._last_xy is not None:
            self._walked += float(np.linalg.norm(xy - self._last_xy))
        self._last_xy = xy
        if self._walked < self.params.every:
            return self.fail(f"next probe in {self.params.every - self._walked:.1f} m")
        path = self.get("path")
        if path is None:
            return self.fail("no path")
        ahead = points_ahead(path.points, xy, self.params.ahead, services.mapper.map.geometry.resolution)
        if len(ahead) < 2 or float(np.linalg.norm(ahead[-1] - xy)) < services.mission.probing.reach[0]:
            return self.fail("the path ahead is too short to probe")
        point = (float(ahead[-1][0]), float(ahead[-1][1]))
        self._walked = 0.0
        self.bb.target = ProbeTarget(point=point, stand=(float(xy[0]), float(xy[1])), distance=0.0)
        rid = int(services.mapper.regions.at(np.asarray(point)))
        self.bb.region = rid or None
        services.log.event(f"periodic probe at {point[0]:.2f}, {point[1]:.2f}" + (f" (region {rid})" if rid else ""))
        self.feedback_message = f"probe ({point[0]:.2f}, {point[1]:.2f})"
        return Status.SUCCESS


class RevealTruth(MissionBehaviour):
    """Give every questionable region of unknown collapsibility its true one (SUCCESS): the worst
    of :data:`TRUE_COLLAPSIBILITY` over up to :data:`REVEAL_SAMPLES` of its cells. A region that
    has since grown by :data:`REGROW_FRACTION` is looked at again, and avoided when its new cells
    give way (a region first seen at a patch's fringe, on the hard ground beside it, must not
    hand C = 0 to the patch it grows into). FAILURE, and the mission aborted, on a rig without
    ground truth (the oracle is for simulated rigs)."""

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        self._seen: dict[int, int] = {}  # region id -> its cell count when last looked at

    def update(self) -> Status:
        services = self.services
        regions = services.mapper.regions
        for rid in regions.ids():
            known = regions.region(rid).collapsibility
            if known is not None and (rid not in self._seen or rid in services.maps.avoid_regions):
                continue
            size = regions.info(rid).size
            if known is not None and size < (1 + REGROW_FRACTION) * self._seen[rid]:
                continue
            cells = regions.cells(rid)  # only for regions that are looked at
            worst = self._worst(cells)
            if worst is None:
                services.abort("reveal-truth needs a rig with ground truth (a simulated rig)")
                return self.fail("no ground truth on this rig")
            self._seen[rid] = len(cells)
            if known is None:
                services.maps.apply_probe(rid, worst)
                services.log.event(f"oracle: region {rid} has C {worst:.1f}")
            elif worst >= GIVES_WAY > known:
                services.maps.avoid_region(rid, "its true ground gives way")
                services.log.event(f"oracle: region {rid} grew onto ground that gives way: avoided")
        return Status.SUCCESS

    def _worst(self, cells: np.ndarray) -> float | None:
        """The highest true C over up to :data:`REVEAL_SAMPLES` of ``cells`` (m), evenly spread;
        None when the rig has no ground truth."""
        take = cells[np.linspace(0, len(cells) - 1, min(len(cells), REVEAL_SAMPLES)).astype(int)]
        worst = 0.0
        for x, y in take:
            truth = self.services.rig.ground_truth(float(x), float(y))
            if truth is None:
                return None
            worst = max(worst, TRUE_COLLAPSIBILITY[truth.ground])
            if worst >= 1.0:
                break
        return worst
