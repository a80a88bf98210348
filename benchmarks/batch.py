"""Batches of independent mission runs: a local process pool or a Dask distributed cluster.

A batch is a list of :class:`RunSpec` (scenario x policy). Every run builds its own rig and
plugins in the process that runs it (a pybullet client cannot cross processes). Each finished run
is appended to ``OUT/runs.jsonl`` at once, keyed by (scenario, policy, seed), so an interrupted
batch resumes without redoing finished runs.

Failures stay with their run: a run that raises is recorded ``error`` with its traceback; a run
past its wall-clock limit is ended by its own tick loop and recorded ``error`` (its report and map
written); a pool child stuck inside one tick dumps every thread's stack with :mod:`faulthandler`
and exits, and that stack is its ``error``; a pool child that dies (killed, out of memory) is
started again once, then recorded ``error``; on Dask, the scheduler re-runs a task whose worker
died (``retries``) and a task that kills workers repeatedly is recorded ``error``.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any

import numpy as np

from terraprobe.benchmarks.policies import BATCH_OVERRIDES, policy_overrides
from terraprobe.expectations import unmet_expectations
from terraprobe.report import Outcome

#: m: a questionable patch whose area comes this close to the walked trajectory was "met" (the
#: default tree looks 3 m ahead along its path and 0.4 m either side of it).
MET_DISTANCE_M = 1.5
#: Names of the subtrees whose ticks count as probing time (approach, pause, press, retract).
PROBING_SUBTREES = frozenset({"probe-or-avoid", "periodic-probe"})
DEFAULT_WALL_LIMIT_S = 900.0
#: s past its limit after which a pool child still running (stuck inside one tick, where the tick
#: loop's own check cannot see it) dumps its threads' stacks and exits; the pool kills it at twice.
HANG_GRACE_S = 15.0
RESULTS_FILE = "runs.jsonl"


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a scenario's mission file under one policy."""

    scenario: str
    mission_path: str
    policy: str
    seed: int
    oracle_path_m: float | None
    lethal_patches: tuple[str, ...] = ()
    questionable_patches: tuple[str, ...] = ()
    expected: str = "reached"
    out_dir: str | None = None  # where report.json and map.png go (None: nowhere)
    wall_limit_s: float = DEFAULT_WALL_LIMIT_S
    #: ``--set`` overrides that stand in for the policy's (a run named by what it varies, as
    #: the fault matrix names its runs by fault); None: the policy's own
    overrides: tuple[str, ...] | None = None

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.scenario, self.policy, self.seed)


def _met(trajectory: np.ndarray, areas: Sequence[Any]) -> int:
    """How many of ``areas`` (schema ``Area``) come within :data:`MET_DISTANCE_M` of ``trajectory``."""
    if len(trajectory) == 0:
        return 0
    from scipy.spatial import cKDTree

    tree = cKDTree(trajectory)
    met = 0
    for area in areas:
        x0, y0, x1, y1 = area.bounds()
        gx, gy = np.meshgrid(np.arange(x0, x1 + 0.05, 0.1), np.arange(y0, y1 + 0.05, 0.1), indexing="ij")
        inside = area.contains(gx, gy)
        pts = np.stack([gx[inside], gy[inside]], axis=1)
        if len(pts) and float(tree.query(pts, k=1)[0].min()) <= MET_DISTANCE_M:
            met += 1
    return met


def _in_subtree(node: Any, names: frozenset[str]) -> bool:
    while node is not None:
        if node.name in names:
            return True
        node = node.parent
    return False


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run one batch run in this process and return its row (never raises: a failure is a row
    with outcome ``error`` and the traceback in ``error``)."""
    started = time.perf_counter()
    row = _blank_row(spec)
    runner = None
    try:
        from terraprobe.loader import load_mission
        from terraprobe.plugin_manager import load_registry
        from terraprobe.runner import MissionRunner

        registry = load_registry()
        policy = policy_overrides(spec.policy) if spec.overrides is None else list(spec.overrides)
        loaded = load_mission(spec.mission_path, [*policy, *BATCH_OVERRIDES, f"seed={spec.seed}"], registry)
        runner = MissionRunner(loaded, registry, out_dir=spec.out_dir)
        runner.setup()
        period = loaded.mission.limits.period
        probing = 0.0
        while runner.outcome is None:
            runner.tick()
            tip = runner.tree.tip()
            if tip is not None and _in_subtree(tip, PROBING_SUBTREES):
                probing += period
            if time.perf_counter() - started > spec.wall_limit_s:
                runner.end(Outcome.ERROR, f"wall-clock limit {spec.wall_limit_s:.0f} s passed at sim time {runner.rig.time:.1f} s")
                row["error"] = runner.reason
        report = runner.finish()
        from terraprobe.sim.mission_schema import sim_world

        areas = [p.area for p in sim_world(loaded.mission).patches if p.name in spec.questionable_patches]
        row.update({
            "outcome": report["outcome"], "falls": len(report["falls"]),
            "entered_lethal": [n for n in report["regions_entered"] if n in spec.lethal_patches],
            "path_m": report["distance_m"], "probes": len(report["probes"]),
            "regions_met": _met(np.asarray(runner.trajectory), areas), "probe_time_s": round(probing, 2),
            "mission_time_s": report["sim_time_s"], "safety_violations": len(report["safety_violations"]),
            "reason": report["reason"], "unmet": unmet_expectations(loaded.mission, report),
        })
    except Exception as exc:  # a broken run is a row, never a broken batch
        row["outcome"] = "error"
        row["reason"] = f"{type(exc).__name__}: {exc}"
        row["error"] = traceback.format_exc()
        if runner is not None:
            try:
                runner.outcome, runner.reason = Outcome.ERROR, row["reason"]
                runner.finish()
            except Exception:
                pass
    row["wall_time_s"] = round(time.perf_counter() - started, 2)
    return row


# ------------------------------------------------------------------------------ results store
class ResultStore:
    """``OUT/runs.jsonl``: one JSON row a finished run, appended and flushed as each ends."""

    def __init__(self, out_dir: str | Path, resume: bool):
        self.path = Path(out_dir) / RESULTS_FILE
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists() and not resume:
            raise FileExistsError(f"{self.path} exists: pass --resume to go on with that batch, or choose another --out")
        self.rows: list[dict[str, Any]] = []
        if self.path.exists():
            for n, line in enumerate(self.path.read_text().splitlines(), 1):
                if not line.strip():
                    continue
                try:
                    self.rows.append(json.loads(line))
                except json.JSONDecodeError:  # a line cut short by a kill: that run is redone
                    print(f"warning: {self.path}:{n}: unreadable row skipped (its run will be redone)", file=sys.stderr)

    def done(self) -> set[tuple[str, str, int]]:
        return {(r["scenario"], r["policy"], int(r["seed"])) for r in self.rows}

    def add(self, row: dict[str, Any]) -> None:
        self.rows.append(row)
        with self.path.open("a") as fh:
            fh.write(json.dumps(row, sort_keys=True) + "\n")
            fh.flush()
            os.fsync(fh.fileno())


# ------------------------------------------------------------------------------ executors
def _child(spec: RunSpec, conn, dump_path: str) -> None:
    import faulthandler

    # the run's own prints (pybullet's banner, warnings) go to its folder, not over the bar
    if spec.out_dir is not None:
        os.makedirs(spec.out_dir, exist_ok=True)
        log = os.open(os.path.join(spec.out_dir, "run.log"), os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    else:
        log = os.open(os.devnull, os.O_WRONLY)
    os.dup2(log, 1)
    os.dup2(log, 2)
    dump = open(dump_path, "w")
    faulthandler.dump_traceback_later(spec.wall_limit_s + HANG_GRACE_S, exit=True, file=dump)
    try:
        conn.send(run_one(spec))
    finally:
        faulthandler.cancel_dump_traceback_later()
        dump.close()
        conn.close()


@dataclass
class _Running:
    spec: RunSpec
    process: Any
    conn: Any
    dump_path: str
    started: float
    attempt: int


@dataclass
class PoolStats:
    """What a pool did beside the rows: restarts of runs whose process died."""

    restarts: list[tuple[tuple[str, str, int], int | None]] = field(default_factory=list)


def run_pool(specs: Sequence[RunSpec], workers: int, on_row: Callable[[dict[str, Any]], None],
             on_start: Callable[[RunSpec, int], None] | None = None, max_attempts: int = 2) -> PoolStats:
    """Run ``specs`` in up to ``workers`` child processes, one process a run; ``on_row`` gets
    each row as its run ends (in the order they end)."""
    from terraprobe.plugin_manager import load_registry

    load_registry()  # every plugin module imported once here: forked children inherit them

    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    queue = list(specs)[::-1]
    retry: list[tuple[RunSpec, int]] = []
    running: list[_Running] = []
    stats = PoolStats()
    tmp = tempfile.mkdtemp(prefix="terraprobe-batch-")

    def start(spec: RunSpec, attempt: int) -> None:
        parent, child = ctx.Pipe(duplex=False)
        dump_path = os.path.join(tmp, f"{len(stats.restarts)}-{abs(hash(spec.key))}-{attempt}.txt")
        process = ctx.Process(target=_child, args=(spec, child, dump_path), daemon=True)
        process.start()
        child.close()
        running.append(_Running(spec, process, parent, dump_path, time.monotonic(), attempt))
        if on_start is not None:
            on_start(spec, process.pid)

    try:
        while queue or retry or running:
            while len(running) < max(1, workers) and (retry or queue):
                spec, attempt = retry.pop() if retry else (queue.pop(), 1)
                start(spec, attempt)
            ready = wait([r.conn for r in running] + [r.process.sentinel for r in running], timeout=1.0)
            now = time.monotonic()
            for r in list(running):
                row = None
                if r.conn in ready or r.conn.poll():
                    try:
                        row = r.conn.recv()
                    except (EOFError, OSError):
                        row = None
                if row is None and r.process.is_alive() and now - r.started <= r.spec.wall_limit_s + 2 * HANG_GRACE_S:
                    continue
                if row is None and r.process.is_alive():
                    r.process.kill()
                r.process.join(timeout=10)
                r.conn.close()
                running.remove(r)
                if row is not None:
                    on_row(row)
                    continue
                dumped = Path(r.dump_path).read_text() if os.path.exists(r.dump_path) else ""
                if dumped.strip():  # faulthandler fired: the run hung past its wall-clock limit
                    on_row(_error_row(r.spec, f"hung past its wall-clock limit of {r.spec.wall_limit_s:.0f} s", dumped, now - r.started))
                elif r.attempt < max_attempts:
                    stats.restarts.append((r.spec.key, r.process.exitcode))
                    retry.append((r.spec, r.attempt + 1))
                else:
                    on_row(_error_row(r.spec, f"its process died {r.attempt} times (last exit code {r.process.exitcode})", "", now - r.started))
    finally:
        for r in running:  # an interrupt: leave no child behind
            if r.process.is_alive():
                r.process.kill()
            r.process.join(timeout=5)
    return stats


def _blank_row(spec: RunSpec) -> dict[str, Any]:
    """A run's row before it has done anything (outcome ``error`` until it reports)."""
    return {"scenario": spec.scenario, "policy": spec.policy, "seed": spec.seed, "outcome": "error",
            "expected": spec.expected, "falls": 0, "entered_lethal": [], "path_m": 0.0,
            "oracle_path_m": spec.oracle_path_m, "probes": 0, "regions_met": 0, "probe_time_s": 0.0,
            "mission_time_s": 0.0, "safety_violations": 0, "wall_time_s": 0.0, "reason": "", "error": None,
            "unmet": []}


def _error_row(spec: RunSpec, reason: str, trace: str, wall: float) -> dict[str, Any]:
    return {**_blank_row(spec), "wall_time_s": round(wall, 2), "reason": reason, "error": trace or reason}


def run_dask(specs: Sequence[RunSpec], scheduler: str, on_row: Callable[[dict[str, Any]], None], retries: int = 1) -> None:
    """Run ``specs`` on the Dask cluster at ``scheduler`` (``tcp://host:port``); ``on_row`` gets
    each row as its run ends."""
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - the bench extra is missing
        raise RuntimeError("--scheduler needs Dask: pip install 'terraprobe[bench]'") from exc
    with Client(scheduler, timeout="30s") as client:
        futures = {client.submit(run_one, spec, pure=False, retries=retries, key=f"run-{spec.scenario}-{spec.policy}-{spec.seed}"): spec
                   for spec in specs}
        for future in as_completed(list(futures)):
            spec = futures[future]
            try:
                on_row(future.result())
            except Exception as exc:  # e.g. KilledWorker: the task took workers down with it
                on_row(_error_row(spec, f"{type(exc).__name__}: {exc}", traceback.format_exc(), 0.0))


def specs_for(scenario_dir: str | Path, policies: Iterable[str], runs_dir: str | Path | None,
              wall_limit_s: float = DEFAULT_WALL_LIMIT_S) -> list[RunSpec]:
    """One spec per (scenario in ``scenario_dir``/scenarios.json, policy), seeds from the files."""
    import yaml

    root = Path(scenario_dir)
    index = json.loads((root / "scenarios.json").read_text())
    specs = []
    for name in sorted(index):
        info = index[name]
        path = root / f"{name}.yaml"
        seed = int(yaml.safe_load(path.read_text())["seed"])
        for policy in policies:
            policy_overrides(policy)  # a clear error for an unknown name, before anything runs
            out = None if runs_dir is None else str(Path(runs_dir) / f"{name}-{policy}")
            specs.append(RunSpec(
                scenario=name, mission_path=str(path), policy=policy, seed=seed,
                oracle_path_m=info["oracle_path_m"], lethal_patches=tuple(info["lethal_patches"]),
                questionable_patches=tuple(info["questionable_patches"]),
                expected="no_path" if info["oracle_path_m"] is None else "reached",
                out_dir=out, wall_limit_s=wall_limit_s))
    return specs


def run_batch(specs: Sequence[RunSpec], out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False, progress: bool = True,
              on_start: Callable[[RunSpec, int], None] | None = None) -> list[dict[str, Any]]:
    """Run the specs not yet in ``OUT/runs.jsonl`` (on the pool, or on Dask with ``scheduler``)
    and return every row of the batch, finished earlier ones included."""
    store = ResultStore(out_dir, resume)
    done = store.done()
    todo = [s for s in specs if s.key not in done]
    wanted = {s.key for s in specs}
    bar = _progress_bar(len(specs), len(specs) - len(todo), progress)
    failures = [0]

    def on_row(row: dict[str, Any]) -> None:
        store.add(row)
        if row["outcome"] == "error":
            failures[0] += 1
        if bar is not None:
            bar.set_postfix_str(f"errors {failures[0]}, last {row['scenario']}/{row['policy']}: {row['outcome']}")
            bar.update(1)

    try:
        if scheduler:
            run_dask(todo, scheduler, on_row)
        else:
            run_pool(todo, workers or os.cpu_count() or 1, on_row, on_start=on_start)
    finally:
        if bar is not None:
            bar.close()
    return [r for r in store.rows if (r["scenario"], r["policy"], int(r["seed"])) in wanted]


def _progress_bar(total: int, done: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # the bench extra is missing: rows still print as they end
        print("(pip install 'terraprobe[bench]' for a progress bar)", file=sys.stderr)
        return None

    tqdm.monitor_interval = 0  # no monitor thread in a process that forks its runs
    return tqdm(total=total, initial=done, unit="run", desc="batch", file=sys.stderr, dynamic_ncols=True)
