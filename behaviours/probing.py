"""Probe a region (paper 5.2-5.3), estimate its collapsibility (Eq. 5), update the map."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.behaviours.base import MissionBehaviour, Status
from terraprobe.probe_check import check_press
from terraprobe.rig import ArmPhase
from terraprobe.calls import PluginCallError
from terraprobe.terrain import collapsibility
from terraprobe.types import ForceSample


class ProbeParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    hold: float | None = Field(None, gt=0, le=30)  # s of holding; default: probing.window + 0.2 s


#: s of samples up to the last tick the arm was seen aiming (the tip hovering: free air).
AIR_WINDOW_S = 0.3


@dataclass(frozen=True)
class PressRecord:
    """What the arm did in one press, for :func:`terraprobe.probe_check.check_press`:
    ``air``: the samples of the last ``AIR_WINDOW_S`` up to the last tick the arm was aiming
    (the tip hovering above the ground);
    ``travel``: :attr:`ArmStatus.travel` (m) at the end of the hold."""

    air: tuple[ForceSample, ...]
    travel: float | None


class Probe(MissionBehaviour):
    """RUNNING while the arm yaws, presses and holds and the force window fills; SUCCESS with
    ``samples`` (the hold's) and ``press`` (a :class:`PressRecord`) written. The arm retracts
    and the sensor stops however the behaviour ends, preemption included."""

    Params = ProbeParams
    reads = ("target",)
    writes = ("samples", "press")

    def initialise(self) -> None:
        services = self.services
        self._samples: list[ForceSample] = []
        self._hold_since: float | None = None
        self._aimed_at: float | None = None  # the last tick the arm was seen aiming
        self._started = False
        target = self.get("target")
        if target is None:
            return
        label = f"force sensor {services.mission.plugins.force_sensor.use!r}"
        try:
            services.calls.call(label, services.force_sensor.start, services.now())
        except PluginCallError as exc:
            self.plugin_failed(exc)
            return
        services.rig.stop()
        services.rig.arm_probe(tuple(target.point))
        services.log.event(f"pressing at ({target.point[0]:.2f}, {target.point[1]:.2f})")
        self._started = True

    def update(self) -> Status:
        services = self.services
        if not self._started:
            return self.fail(self.feedback_message or "no probe target")
        label = f"force sensor {services.mission.plugins.force_sensor.use!r}"
        try:
            new = services.calls.call(label, services.force_sensor.poll, services.now())
            if not isinstance(new, (list, tuple)) or not all(isinstance(s, ForceSample) for s in new):
                raise PluginCallError(f"{label} poll returned {type(new).__name__} (expected a list of ForceSample)")
        except PluginCallError as exc:
            return self.plugin_failed(exc)
        self._samples.extend(new)
        if services.recorder is not None:
            for sample in new:
                services.recorder.log_force(sample.stamp, sample.force_n)
        status = services.rig.arm_status()
        if status.phase == ArmPhase.FAULT:
            return self.fail(f"arm fault: {status.detail}")
        if status.phase == ArmPhase.AIMING:
            self._aimed_at = services.now()  # the tip hovers: samples up to now are free air
        if status.phase == ArmPhase.HOLDING:
            if self._hold_since is None:
                self._hold_since = services.now()
            hold = self.params.hold or services.mission.probing.window + 0.2
            if services.now() - self._hold_since >= hold:
                self.bb.samples = [s for s in self._samples if s.stamp >= self._hold_since]
                aimed = self._aimed_at
                air = () if aimed is None else tuple(s for s in self._samples if aimed - AIR_WINDOW_S < s.stamp <= aimed)
                self.bb.press = PressRecord(air, status.travel)
                return Status.SUCCESS
            self.feedback_message = f"holding {services.now() - self._hold_since:.1f}/{hold:.1f} s"
        else:
            self.feedback_message = f"arm {status.phase.value}"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if getattr(self, "_started", False):
            self.services.rig.arm_retract()
            try:
                self.services.force_sensor.stop()
            except Exception as exc:  # stopping must never mask the way the probe ended
                self.services.log.event(f"force sensor stop failed: {type(exc).__name__}: {exc}")
            self._started = False


class EstimateCollapsibility(MissionBehaviour):
    """F_ext = the sliding-window mean over the hold, C = max(F_hard - F_ext, 0) / F_hard (Eq. 5),
    once :func:`terraprobe.probe_check.check_press` believes the press.

    Writes ``probe``: a dict for the report (``valid``, and ``reason`` when not). FAILURE when the
    press is not believed (a stale, sparse, erratic or drifting stream, a reading in free air, a
    force the arm's travel contradicts): the tree presses again (``probing.retries``), then
    avoids the region. Unknown is never safe."""

    reads = ("samples", "press", "region", "target")
    writes = ("probe",)

    def update(self) -> Status:
        services = self.services
        samples = self.get("samples") or []
        press = self.get("press")
        probing = services.mission.probing
        verdict = check_press(samples, press.air if press is not None else (), press.travel if press is not None else None,
                              now=services.now(), window_s=probing.window, f_hard=probing.f_hard)
        target = self.get("target")
        rid = self.current_region()
        at = [round(float(v), 3) for v in target.point] if target is not None else None
        truth = services.rig.ground_truth(*target.point) if target is not None else None
        force = verdict.force_n
        record = {
            "region": truth.patch if truth is not None else None,
            "edge_m": truth.edge_m if truth is not None else None,
            "region_id": rid,
            "at": at,
            "force_n": round(force, 2) if math.isfinite(force) else None,
            "collapsibility": None,
            "valid": verdict.valid,
            "samples": verdict.samples,
            "stamp": round(services.now(), 3),
        }
        if not verdict.valid:
            record["reason"] = verdict.reason
            record["check"] = verdict.check
            services.log.probes.append(record)
            self.bb.probe = record
            services.log.event(f"probe of region {rid} not believed: {verdict.reason}")
            return self.fail(f"region {rid}: {verdict.reason}")
        c = collapsibility(max(force, 0.0), probing.f_hard)
        record["collapsibility"] = round(float(c), 3)
        services.log.probes.append(record)
        self.bb.probe = record
        services.log.event(f"probed region {rid}: F_ext {force:.1f} N -> C {c:.2f}")
        if services.recorder is not None:
            services.recorder.log_probe(tuple(target.point), force, float(c))
        self.feedback_message = f"C = {c:.2f}"
        return Status.SUCCESS


class UpdateMap(MissionBehaviour):
    """Fuse the probe's C into the region's cells it speaks for, those within
    ``probing.coverage`` m of the press point (now and as the region grows) (SUCCESS)."""

    reads = ("probe", "region", "target")

    def update(self) -> Status:
        probe = self.get("probe")
        rid = self.current_region()
        if probe is None or probe.get("collapsibility") is None or rid is None:
            return self.fail("no valid probe to apply")
        at = probe.get("at")
        self.services.maps.apply_probe(rid, probe["collapsibility"], None if at is None else (float(at[0]), float(at[1])))
        return Status.SUCCESS


class RetractArm(MissionBehaviour):
    """Retract the arm; RUNNING until it is stowed."""

    def initialise(self) -> None:
        self.services.rig.arm_retract()

    def update(self) -> Status:
        phase = self.services.rig.arm_status().phase
        if phase == ArmPhase.STOWED:
            return Status.SUCCESS
        self.services.rig.arm_retract()
        self.feedback_message = f"arm {phase.value}"
        return Status.RUNNING


class AvoidParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    #: m: while the region's nearest cell no press speaks for lies farther than this from the
    #: robot, give up later, not now (FAILURE): the camera has seen little of it yet, and the
    #: robot walks on until the footprint check stops it before that ground, where a probe
    #: point may fit. None: give up at once, wherever the region lies
    defer_beyond: float | None = Field(None, gt=0, le=50)


#: s of mission time: a region given up on again within this long is logged once.
LOG_EVERY_S = 5.0


class AvoidRegion(MissionBehaviour):
    """Mark ``region`` to be avoided (lethal) when it could not be probed (SUCCESS); FAILURE,
    region untouched, while its unprobed ground lies beyond ``defer_beyond`` m."""

    Params = AvoidParams
    reads = ("region", "target", "probe")

    def __init__(self, name: str, params, context) -> None:
        super().__init__(name, params, context)
        self._logged: dict[int, tuple[float, str]] = {}  # region -> mission time (s) and reason last logged

    def update(self) -> Status:
        rid = self.current_region()
        if rid is None:
            return self.fail("no region")
        if self.params.defer_beyond is not None:
            distance = self._unprobed_distance(rid)
            if distance > self.params.defer_beyond:
                return self.fail(f"region {rid}: its unprobed ground is {distance:.1f} m away: closer first")
        probe = self.get("probe")
        why = "could not be probed"
        if probe is not None and probe.get("region_id") == rid and not probe.get("valid", True):
            why = f"could not be probed ({probe.get('reason')})"
        target = self.get("target")
        near = tuple(target.point) if target is not None else self._nearest_unprobed(rid)
        self.services.maps.avoid_region(rid, why, near)
        # a region given up on piece by piece is given up on tick after tick, a metre further on
        # each time: one episode, logged once per LOG_EVERY_S of mission time (and reason)
        now = self.services.now()
        last = self._logged.get(rid)
        if last is None or last[1] != why or now - last[0] >= LOG_EVERY_S:
            self._logged[rid] = (now, why)
            self.services.log.event(f"region {rid} {why}: avoided")
        self.feedback_message = f"region {rid} {why}: avoided near ({near[0]:.2f}, {near[1]:.2f})"
        return Status.SUCCESS

    def _nearest_unprobed(self, rid: int) -> tuple[float, float]:
        """Where (m) the give-up is about when no probe point was found: the region's nearest
        cell that no press speaks for and that is not avoided yet (else the robot's position)."""
        services = self.services
        mapper = services.mapper
        xy = services.rig.state().pose.xy
        ij = mapper.unprobed_cells(rid)
        if len(ij):
            ij = ij[~services.maps.avoided_mask()[ij[:, 0], ij[:, 1]]]
        if len(ij) == 0:
            return float(xy[0]), float(xy[1])
        cells = mapper.map.geometry.cell_to_world(ij)
        d = cells - xy
        k = int(np.argmin(np.einsum("ij,ij->i", d, d)))
        return float(cells[k, 0]), float(cells[k, 1])

    def _unprobed_distance(self, rid: int) -> float:
        """m from the robot to the nearest cell of region ``rid`` no press speaks for (inf: none)."""
        mapper = self.services.mapper
        ij = mapper.unprobed_cells(rid)
        if len(ij) == 0:
            return math.inf
        d = mapper.map.geometry.cell_to_world(ij) - self.services.rig.state().pose.xy
        return float(np.sqrt(np.einsum("ij,ij->i", d, d).min()))
