"""The ``replay`` force sensor: a recorded force log played back on the mission clock.

A log is a CSV file with the header ``stamp,force_n`` or ``stamp,force_n,valid`` (``valid`` is
1/0 or true/false), an NPZ file with arrays ``stamp``, ``force_n`` and optionally ``valid``, or a
ROS 2 bag (rosbag2 MCAP ``.mcap``, sqlite3 ``.db3``, or a bag folder; needs the ``ros`` extra)
with a ``topic`` of ``geometry_msgs/WrenchStamped`` (the force along ``axis``, times ``scale``,
stamped by its header) or of a scalar ``std_msgs/Float64`` / ``Float32`` (stamped by the bag's log
time); stamps are seconds, forces newtons. Playback is relative: the log's first stamp maps to the time
of ``start(now)``, so a log recorded at any clock replays as the same hold. Every sample is
flagged by :func:`validity_flags` (NaN, negative beyond ``negative_tolerance``, saturated at
``max_force``, a gap above ``max_gap_s``) on top of the log's own ``valid`` column.

Relative paths resolve against the ``base_dir`` in pydantic's validation context when the loader
gives one (the mission file's folder), else the working directory.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

from terraprobe.plugins.sensors.window import MAX_FORCE_N, validity_flags
from terraprobe.plugins_api import ForceSensor, PluginContext, as_params
from terraprobe.types import ForceSample

_TRUE = {"1", "true", "yes", "t", "y"}
_FALSE = {"0", "false", "no", "f", "n"}


BAG_SUFFIXES = (".mcap", ".db3")
WRENCH_AXES = ("x", "y", "z", "norm")


def is_bag(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a ROS 2 bag (an .mcap or .db3 file, or a folder with metadata.yaml)."""
    path = Path(path)
    return path.suffix.lower() in BAG_SUFFIXES or (path.is_dir() and (path / "metadata.yaml").is_file())


def load_bag_forces(path: str | os.PathLike, topic: str = "/probe/wrench", axis: str = "z",
                    scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(stamp s, force_n N, valid)`` from a bag's WrenchStamped or scalar topic (module doc).

    Raises ValueError naming the bag and the topic when the topic is absent, empty or of
    another type."""
    from rosbags.highlevel import AnyReader

    if axis not in WRENCH_AXES:
        raise ValueError(f"axis must be one of {', '.join(WRENCH_AXES)}; found {axis!r}")
    path = Path(path)
    stamps: list[float] = []
    forces: list[float] = []
    try:
        reader_cm = AnyReader([path])
    except Exception as exc:
        raise ValueError(f"{path}: not a readable ROS 2 bag ({type(exc).__name__}: {exc})") from None
    with reader_cm as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            raise ValueError(f"{path}: no topic {topic!r} (topics: {sorted({c.topic for c in reader.connections})})")
        msgtype = conns[0].msgtype
        if msgtype not in ("geometry_msgs/msg/WrenchStamped", "std_msgs/msg/Float64", "std_msgs/msg/Float32"):
            raise ValueError(f"{path}: topic {topic!r} is {msgtype}; expected geometry_msgs/msg/WrenchStamped "
                             "or a scalar std_msgs/msg/Float64 / Float32")
        for conn, t_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if msgtype.endswith("WrenchStamped"):
                st = msg.header.stamp
                f = msg.wrench.force
                value = float(np.sqrt(f.x ** 2 + f.y ** 2 + f.z ** 2)) if axis == "norm" else float(getattr(f, axis))
                stamps.append(st.sec + st.nanosec * 1e-9)
            else:
                value = float(msg.data)
                stamps.append(t_ns * 1e-9)
            forces.append(scale * value)
    if not stamps:
        raise ValueError(f"{path}: topic {topic!r} holds no samples")
    order = np.argsort(np.asarray(stamps), kind="stable")  # a bag is ordered by log time, not stamp
    stamp = np.asarray(stamps, dtype=np.float64)[order]
    return stamp, np.asarray(forces, dtype=np.float64)[order], np.ones(len(stamp), dtype=bool)


def load_force_log(path: str | os.PathLike, *, topic: str = "/probe/wrench", axis: str = "z",
                   scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(stamp s, force_n N, valid)`` arrays of a CSV, NPZ or bag force log (see the module
    doc); ``topic``, ``axis`` and ``scale`` apply to bags only.

    Raises ValueError naming the file and the row (or the bag and topic) for a malformed log."""
    path = Path(path)
    if is_bag(path):
        stamp, force, valid = load_bag_forces(path, topic, axis, scale)
    elif path.suffix.lower() == ".npz":
        with np.load(path, allow_pickle=False) as data:
            missing = {"stamp", "force_n"} - set(data.files)
            if missing:
                raise ValueError(f"{path}: NPZ force log lacks arrays {sorted(missing)} (has {sorted(data.files)})")
            stamp = np.asarray(data["stamp"], dtype=np.float64).reshape(-1)
            force = np.asarray(data["force_n"], dtype=np.float64).reshape(-1)
            valid = np.asarray(data["valid"], dtype=bool).reshape(-1) if "valid" in data.files else np.ones(len(stamp), bool)
    else:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        if not rows:
            raise ValueError(f"{path}: empty force log; expected the header stamp,force_n[,valid]")
        header = [h.strip() for h in rows[0]]
        if header not in (["stamp", "force_n"], ["stamp", "force_n", "valid"]):
            raise ValueError(f"{path}: line 1: expected the header stamp,force_n[,valid]; found {','.join(header)}")
        stamp_l, force_l, valid_l = [], [], []
        for lineno, row in enumerate(rows[1:], start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise ValueError(f"{path}: line {lineno}: expected {len(header)} fields; found {len(row)}")
            try:
                stamp_l.append(float(row[0]))
                force_l.append(float(row[1]) if row[1].strip() else float("nan"))
            except ValueError:
                raise ValueError(f"{path}: line {lineno}: stamp and force_n must be numbers; found {row[:2]}") from None
            if len(row) == 3:
                v = row[2].strip().lower()
                if v not in _TRUE | _FALSE:
                    raise ValueError(f"{path}: line {lineno}: valid must be 1/0 or true/false; found {row[2]!r}")
                valid_l.append(v in _TRUE)
            else:
                valid_l.append(True)
        stamp, force, valid = np.array(stamp_l), np.array(force_l), np.array(valid_l, dtype=bool)
    if not (len(stamp) == len(force) == len(valid)):
        raise ValueError(f"{path}: stamp, force_n and valid differ in length ({len(stamp)}, {len(force)}, {len(valid)})")
    if len(stamp) == 0:
        raise ValueError(f"{path}: the force log holds no samples")
    if not np.all(np.isfinite(stamp)):
        raise ValueError(f"{path}: every stamp must be a finite number of seconds")
    if np.any(np.diff(stamp) < 0):
        raise ValueError(f"{path}: stamps must not decrease")
    return stamp, force, valid


def save_force_log(path: str | os.PathLike, stamp, force_n, valid=None) -> Path:
    """Write a force log as CSV or NPZ (by suffix); the inverse of :func:`load_force_log`."""
    path = Path(path)
    stamp = np.asarray(stamp, dtype=np.float64)
    force_n = np.asarray(force_n, dtype=np.float64)
    if path.suffix.lower() == ".npz":
        arrays = {"stamp": stamp, "force_n": force_n}
        if valid is not None:
            arrays["valid"] = np.asarray(valid, dtype=bool)
        np.savez(path, **arrays)
        return path
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["stamp", "force_n"] + (["valid"] if valid is not None else []))
        for k in range(len(stamp)):
            row = [repr(float(stamp[k])), repr(float(force_n[k]))]
            if valid is not None:
                row.append("1" if valid[k] else "0")
            w.writerow(row)
    return path


class ReplayParams(BaseModel):
    """``with:`` parameters of the ``replay`` force sensor."""

    model_config = ConfigDict(extra="forbid")

    path: Path
    """The force log (CSV, NPZ, or a ROS 2 bag); must exist and parse."""
    topic: str = "/probe/wrench"
    """Bags only: the WrenchStamped (or Float64 / Float32) topic to read."""
    axis: Literal["x", "y", "z", "norm"] = "z"
    """Bags only: the wrench's force component that is the normal force (``norm``: its length)."""
    scale: float = Field(default=1.0, allow_inf_nan=False)
    """Bags only: factor on the component (-1 for a sensor that reads compression as negative)."""
    max_force: float = Field(default=MAX_FORCE_N, gt=0, le=10_000)
    """Saturation (N): samples at or above it are invalid."""
    negative_tolerance: float = Field(default=5.0, ge=0)
    """Samples below minus this (N) are invalid."""
    max_gap_s: float = Field(default=0.1, gt=0)
    """A sample more than this after the previous one (s) is invalid."""

    @field_validator("path")
    @classmethod
    def _exists(cls, value: Path, info: ValidationInfo) -> Path:
        base = (info.context or {}).get("base_dir") if info.context else None
        if not value.is_absolute() and base is not None:
            value = Path(base) / value
        if not (value.is_file() or is_bag(value)):
            raise ValueError(f"force log {str(value)!r} does not exist or is not a file")
        return value

    @model_validator(mode="after")
    def _parses(self) -> "ReplayParams":
        # fail at validation on a malformed log, naming file and line (or bag and topic)
        load_force_log(self.path, topic=self.topic, axis=self.axis, scale=self.scale)
        return self


class ReplayForceSensor(ForceSensor):
    """Plays a recorded force log back relative to ``start(now)``."""

    Params: ClassVar[type[BaseModel]] = ReplayParams

    def __init__(self, params: ReplayParams | dict, context: PluginContext | None = None):
        self.params = params = as_params(ReplayParams, params)
        stamp, force, valid = load_force_log(params.path, topic=params.topic, axis=params.axis, scale=params.scale)
        self._rel = stamp - stamp[0]
        self._force = force
        self._valid = validity_flags(
            stamp, force, valid, max_force=params.max_force,
            negative_tolerance=params.negative_tolerance, max_gap_s=params.max_gap_s,
        )
        self._t0: float | None = None
        self._next = 0

    def start(self, now: float) -> None:
        self._t0 = float(now)
        self._next = 0

    def stop(self) -> None:
        self._t0 = None

    def poll(self, now: float) -> list[ForceSample]:
        if self._t0 is None:
            return []
        end = int(np.searchsorted(self._rel, now - self._t0 + 1e-12, side="right"))
        out = [
            ForceSample(self._t0 + float(self._rel[k]), float(self._force[k]), bool(self._valid[k]))
            for k in range(self._next, end)
        ]
        self._next = max(self._next, end)
        return out
