"""Calls with a time budget, and naming the code a failure or a hang came from.

Plugin calls (:class:`PluginCaller`, the one sandbox every plugin and rig call of a mission goes
through) and whole ticks of the tree (:class:`terraprobe.runner.MissionRunner`) each run on a
:class:`CallThread`, so that code which never returns is abandoned after its budget instead of
blocking the host. :func:`culprit` reads a traceback or a hung thread's stack and names the
innermost behaviour or rig in it.
"""

from __future__ import annotations

import math
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterator
from types import FrameType, TracebackType
from typing import Any

import py_trees

from terraprobe.errors import PlanningError
from terraprobe.rig import Rig

#: A plugin call that takes longer than this is considered hung (s, wall clock: a hang is a
#: property of the computer, not of the mission).
PLUGIN_CALL_TIMEOUT_S = 30.0


class PluginCallError(Exception):
    """A plugin call raised, hung or returned an unusable value; the message names it."""


class CallThread:
    """One daemon thread that runs calls one at a time; a call past its budget is abandoned
    (with its thread: a new one serves the calls after it)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._jobs: queue.Queue = queue.Queue()
        self._thread: threading.Thread | None = None
        #: The last thread abandoned in a hung call (its stack names the culprit), or None.
        self.abandoned: threading.Thread | None = None

    def _loop(self, jobs: queue.Queue) -> None:
        while True:
            fn, args, box, done = jobs.get()
            try:
                box["value"] = fn(*args)
            except BaseException as exc:  # handed back to the caller
                box["error"] = exc
            done.set()

    def run(self, fn: Callable[..., Any], args: tuple, timeout: float) -> Any:
        """``fn(*args)`` on the thread; its value, or its exception raised here; TimeoutError
        after ``timeout`` s (wall clock) without an answer."""
        if self._thread is None or not self._thread.is_alive():
            self._thread = threading.Thread(target=self._loop, args=(self._jobs,), name=self.name, daemon=True)
            self._thread.start()
        box: dict[str, Any] = {}
        done = threading.Event()
        self._jobs.put((fn, args, box, done))
        if not done.wait(timeout):
            self.abandoned = self._thread
            self._thread = None
            self._jobs = queue.Queue()
            raise TimeoutError(f"no answer within {timeout:g} s")
        if "error" in box:
            raise box["error"]
        return box.get("value")

    def stack(self) -> FrameType | None:
        """The innermost frame of the last abandoned thread, if it is still running."""
        thread = self.abandoned
        if thread is None or thread.ident is None:
            return None
        return sys._current_frames().get(thread.ident)


def _outward(frame: FrameType | None) -> Iterator[FrameType]:
    while frame is not None:
        yield frame
        frame = frame.f_back


def _inward(tb: TracebackType | None) -> Iterator[FrameType]:
    while tb is not None:
        yield tb.tb_frame
        tb = tb.tb_next


def culprit(frames: TracebackType | FrameType | None, rig_name: str) -> str | None:
    """The innermost behaviour (a leaf: not a composite or decorator) or rig whose method is in
    ``frames`` (a traceback, read inward, or a thread's innermost frame, read outward), as
    ``behaviour 'NAME' (method)`` or ``rig 'NAME' (method)``; None when neither is there."""
    if isinstance(frames, TracebackType):
        ordered = list(_inward(frames))
    else:
        ordered = list(reversed(list(_outward(frames))))
    found = None
    for frame in ordered:  # outermost first: the last match is the innermost
        owner = frame.f_locals.get("self")
        if isinstance(owner, Rig):
            found = f"rig {rig_name!r} ({frame.f_code.co_name})"
        elif isinstance(owner, py_trees.behaviour.Behaviour) and not isinstance(
                owner, (py_trees.composites.Composite, py_trees.decorators.Decorator)):
            found = f"behaviour {owner.name!r} ({frame.f_code.co_name})"
    return found


class PluginCaller:
    """The one sandbox for a mission's plugin and rig calls: each runs on a worker thread with a
    wall-clock budget of ``timeout_s`` (s), and one that raises, hangs or returns NaN becomes a
    :class:`PluginCallError` naming it. Typed planning errors (NoPathError, NoProbePointError)
    pass through: they are outcomes, which the behaviours turn into FAILURE."""

    def __init__(self, timeout_s: float = PLUGIN_CALL_TIMEOUT_S) -> None:
        self.timeout_s = timeout_s
        #: Wall time (s) spent in plugin calls and timed core work (map updates), for benchmarks.
        self.work_time_s = 0.0
        self._worker = CallThread("terraprobe-plugin-call")

    def call(self, label: str, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)`` in the sandbox; PluginCallError naming ``label`` if it raises or hangs."""
        started = time.perf_counter()
        try:
            return self._worker.run(fn, args, self.timeout_s)
        except PlanningError:
            raise
        except TimeoutError as exc:
            raise PluginCallError(f"{label} hung: {exc}") from None
        except Exception as exc:
            raise PluginCallError(f"{label} raised {type(exc).__name__}: {exc}") from exc
        finally:
            self.work_time_s += time.perf_counter() - started

    def timed(self, fn: Callable[..., Any], *args: Any) -> Any:
        """Core work (map updates) run here, its wall time counted in :attr:`work_time_s`."""
        started = time.perf_counter()
        try:
            return fn(*args)
        finally:
            self.work_time_s += time.perf_counter() - started


def finite_or_raise(label: str, value: float) -> float:
    """``value`` if finite, else a PluginCallError naming ``label``."""
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PluginCallError(f"{label} returned a non-finite value: {value!r}")
    return float(value)
