"""Reading recordings back with rerun's own tools (the ``rerun`` CLI that ships with rerun-sdk).

:func:`entity_paths` parses ``rerun rrd print`` (one summary line per chunk, grouped by store);
:func:`verify` runs ``rerun rrd verify``. The executable is the ``rerun`` next to
``sys.executable`` (a virtual environment's ``bin/``), else the one on ``PATH``, else
``python -m rerun``.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path as FsPath

__all__ = ["RecordingError", "entity_paths", "rerun_command", "verify"]

_CHUNK = re.compile(r"^Chunk\(.*?\) with \d+ rows .*? - (/\S*) - ")


class RecordingError(RuntimeError):
    """A recording that rerun's tools cannot read (the message carries their output)."""


def rerun_command() -> list[str]:
    """The command line that starts the rerun CLI."""
    exe = FsPath(sys.executable).with_name("rerun")
    if exe.is_file() and os.access(exe, os.X_OK):
        return [str(exe)]
    found = shutil.which("rerun")
    if found:
        return [found]
    return [sys.executable, "-m", "rerun"]


def _run(args: list[str], timeout_s: float) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(rerun_command() + args, capture_output=True, text=True,
                              timeout=timeout_s, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise RecordingError(f"could not run `rerun {' '.join(args)}`: {exc}") from exc


def _rrd(verb: str, rrd_path: str | FsPath, timeout_s: float) -> subprocess.CompletedProcess:
    """``rerun rrd VERB FILE``; :class:`RecordingError` with rerun's output when it fails."""
    path = FsPath(rrd_path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    res = _run(["rrd", verb, str(path)], timeout_s)
    if res.returncode != 0:
        raise RecordingError(f"`rerun rrd {verb} {path}` failed (exit {res.returncode}):\n"
                             f"{res.stdout}{res.stderr}".rstrip())
    return res


def verify(rrd_path: str | FsPath, *, timeout_s: float = 120.0) -> None:
    """Run ``rerun rrd verify`` on ``rrd_path``; raise :class:`RecordingError` with its output
    when it fails (a missing footer, e.g. an unclosed recorder, fails too)."""
    _rrd("verify", rrd_path, timeout_s)


def entity_paths(rrd_path: str | FsPath, *, include_internal: bool = False,
                 timeout_s: float = 120.0) -> set[str]:
    """Entity paths that hold data in the recording store(s) of ``rrd_path``, without the leading
    ``/`` (``"camera/rgb"``). Blueprint stores are skipped, and so are rerun's own entities
    (``__properties`` ...) unless ``include_internal``. Only entities with data appear (a parent
    such as ``map/semantic`` does not). Raises :class:`RecordingError` when the file can't be read.
    """
    res = _rrd("print", rrd_path, timeout_s)
    out: set[str] = set()
    kind = "Recording"
    in_store_info = False
    for line in res.stdout.splitlines():
        stripped = line.strip()
        if line.startswith("StoreInfo"):
            in_store_info = True
            continue
        if in_store_info and stripped in ("Recording,", "Blueprint,"):
            kind = stripped[:-1]
            in_store_info = False
            continue
        m = _CHUNK.match(line)
        if m and kind == "Recording":
            entity = m.group(1).lstrip("/")
            if entity and (include_internal or not entity.startswith("__")):
                out.add(entity)
    return out
