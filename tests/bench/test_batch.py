"""Batches: the process pool and a local Dask cluster give the same runs; a killed worker's run is
retried; an interrupted batch resumes without redoing finished runs; a broken run is a row."""

from __future__ import annotations

import json
import os
import signal
import threading

import pytest

from terraprobe.benchmarks import batch, scenarios

pytestmark = [pytest.mark.sim, pytest.mark.slow]

COMPARED = ("outcome", "falls", "entered_lethal", "path_m", "probes", "mission_time_s", "safety_violations")


@pytest.fixture(scope="module")
def small_batch(tmp_path_factory):
    """Four short generated `paper` scenarios (6-8 m courses) under the default policy."""
    root = tmp_path_factory.mktemp("scenarios")
    scenarios.write(scenarios.generate(4, 31, "paper", sizes=(6.0, 8.0)), root)
    return root


def specs(root, tmp, policies=("default",), **kw):
    return batch.specs_for(root, policies, tmp / "runs", **kw)


def test_the_pool_and_a_local_dask_cluster_give_identical_runs(small_batch, tmp_path):
    distributed = pytest.importorskip("distributed")
    pool_rows = batch.run_batch(specs(small_batch, tmp_path / "pool"), tmp_path / "pool", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, worker_dashboard_address=None) as cluster:
        dask_rows = batch.run_batch(specs(small_batch, tmp_path / "dask"), tmp_path / "dask",
                                    scheduler=cluster.scheduler_address, progress=False)
    assert len(pool_rows) == len(dask_rows) == 4
    key = lambda r: r["scenario"]
    for a, b in zip(sorted(pool_rows, key=key), sorted(dask_rows, key=key)):
        assert a["error"] is None and b["error"] is None, (a["error"], b["error"])
        assert {k: a[k] for k in COMPARED} == {k: b[k] for k in COMPARED}
    # every run wrote its report and map where the failure list points
    for r in pool_rows:
        assert (tmp_path / "pool" / "runs" / f"{r['scenario']}-default" / "map.png").exists()


def test_a_run_whose_worker_is_killed_is_run_again(small_batch, tmp_path):
    run = specs(small_batch, tmp_path)[:2]
    killed = []

    def kill_first(spec, pid):
        if not killed:
            killed.append(spec.key)
            threading.Timer(1.5, os.kill, (pid, signal.SIGKILL)).start()  # mid-run: the world is being built or walked

    rows = []
    stats = batch.run_pool(run, 2, rows.append, on_start=kill_first)
    assert [k for k, _ in stats.restarts] == killed
    assert stats.restarts[0][1] == -signal.SIGKILL
    assert sorted(r["scenario"] for r in rows) == sorted(s.scenario for s in run)
    assert all(r["outcome"] != "error" for r in rows)


def test_a_run_killed_every_time_is_recorded_error(small_batch, tmp_path):
    run = specs(small_batch, tmp_path)[:1]
    rows = []
    stats = batch.run_pool(run, 1, rows.append, on_start=lambda spec, pid: os.kill(pid, signal.SIGKILL))
    assert len(stats.restarts) == 1
    assert rows[0]["outcome"] == "error" and "died 2 times" in rows[0]["reason"]


def test_an_interrupted_batch_resumes_without_redoing_finished_runs(small_batch, tmp_path):
    out = tmp_path / "batch"
    all_specs = specs(small_batch, out)[:3]
    started = []

    def interrupt_on_third(spec, pid):
        started.append(spec.key)
        if len(started) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        batch.run_batch(all_specs, out, workers=1, progress=False, on_start=interrupt_on_third)
    finished = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert len(finished) == 2
    with pytest.raises(FileExistsError, match="--resume"):
        batch.run_batch(all_specs, out, workers=1, progress=False)
    resumed = []
    rows = batch.run_batch(all_specs, out, workers=1, progress=False, resume=True,
                           on_start=lambda spec, pid: resumed.append(spec.key))
    assert resumed == [all_specs[2].key]  # only the run the interrupt cut off
    assert len(rows) == 3
    assert rows[:2] == finished  # the finished rows, untouched


def test_a_run_past_its_wall_limit_or_broken_is_an_error_row_with_its_reason(small_batch, tmp_path):
    spec = specs(small_batch, tmp_path, wall_limit_s=2.0)[0]
    row = batch.run_one(spec)
    assert row["outcome"] == "error" and "wall-clock limit 2 s" in row["reason"]
    report = json.loads((tmp_path / "runs" / f"{spec.scenario}-default" / "report.json").read_text())
    assert report["outcome"] == "error"  # the outputs are written all the same
    broken = batch.RunSpec("s999", str(tmp_path / "missing.yaml"), "default", 0, 1.0)
    row = batch.run_one(broken)
    assert row["outcome"] == "error" and "MissionError" in row["reason"] and "Traceback" in row["error"]
