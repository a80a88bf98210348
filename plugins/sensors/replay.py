"""The ``replay`` force sensor: a recorded force log played back on the mission clock.

A log is a CSV file with the header ``stamp,force_n`` or ``stamp,force_n,valid`` (``valid`` is
1/0 or true/false) or an NPZ file with arrays ``stamp``, ``force_n`` and optionally ``valid``;
stamps are seconds, forces newtons. Playback is relative: the log's first stamp maps to the time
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
from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from terraprobe.plugins.sensors.window import MAX_FORCE_N, validity_flags
from terraprobe.plugins_api import ForceSensor, PluginContext, as_params
from terraprobe.types import ForceSample

_TRUE = {"1", "true", "yes", "t", "y"}
_FALSE = {"0", "false", "no", "f", "n"}


def load_force_log(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(stamp s, force_n N, valid)`` arrays of a CSV or NPZ force log (see the module doc).

    Raises ValueError naming the file and the row for a malformed log."""
    path = Path(path)
    if path.suffix.lower() == ".npz":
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
    """The force log (CSV or NPZ); must exist and parse."""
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
        if not value.is_file():
            raise ValueError(f"force log {str(value)!r} does not exist or is not a file")
        load_force_log(value)  # fail at validation on a malformed log, naming file and line
        return value


class ReplayForceSensor(ForceSensor):
    """Plays a recorded force log back relative to ``start(now)``."""

    Params: ClassVar[type[BaseModel]] = ReplayParams

    def __init__(self, params: ReplayParams | dict, context: PluginContext | None = None):
        self.params = params = as_params(ReplayParams, params)
        stamp, force, valid = load_force_log(params.path)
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
