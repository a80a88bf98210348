#!/usr/bin/env python3
"""Repeatability checks, outside CI (docs/reliability.md).

``python tools/repeat.py mission MISSION [-n 20] [--seed S] [--set K=V ...]`` runs the mission
``n`` times, each in a fresh process, and prints every run's ``trajectory_hash``; it exits 1
unless all are the same.

``python tools/repeat.py suite [-n 10] [-- PYTEST ARGS]`` runs the whole test suite ``n`` times
in a row and exits 1 if any run fails, listing the tests that failed in some runs and passed in
others (flaky) and those that failed in all.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def repeat_mission(mission: str, n: int, seed: int | None, overrides: list[str]) -> int:
    hashes = []
    with tempfile.TemporaryDirectory(prefix="terraprobe-repeat-") as tmp:
        for k in range(n):
            out = Path(tmp) / f"run{k}"
            cmd = [sys.executable, "-m", "terraprobe.cli", "run", mission, "--quiet", "--out", str(out)]
            cmd += [f"--seed={seed}"] if seed is not None else []
            for o in overrides:
                cmd += ["--set", o]
            started = time.perf_counter()
            subprocess.run(cmd, capture_output=True, text=True)
            report = json.loads((out / "report.json").read_text())
            hashes.append(report.get("trajectory_hash"))
            print(f"run {k + 1:2d}/{n}: {report['outcome']:8s} {report['ticks']:5d} ticks  hash {hashes[-1]}  "
                  f"({time.perf_counter() - started:.1f} s)", flush=True)
    distinct = Counter(hashes)
    print(f"{len(distinct)} distinct trajectory hash(es) over {n} runs: {dict(distinct)}")
    return 0 if len(distinct) == 1 and None not in distinct else 1


def repeat_suite(n: int, pytest_args: list[str]) -> int:
    failed_in: Counter[str] = Counter()
    bad_runs = 0
    for k in range(n):
        started = time.perf_counter()
        result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rf", *pytest_args],
                                cwd=ROOT, capture_output=True, text=True)
        failures = re.findall(r"^FAILED (\S+)", result.stdout, flags=re.M)
        failed_in.update(failures)
        last = result.stdout.strip().splitlines()[-1] if result.stdout.strip() else ""
        print(f"suite run {k + 1:2d}/{n}: exit {result.returncode}  {last}  ({time.perf_counter() - started:.0f} s)", flush=True)
        for test in failures:
            print(f"    failed: {test}", flush=True)
        bad_runs += result.returncode != 0
    for test, count in sorted(failed_in.items()):
        print(f"{'failed always' if count == n else 'FLAKY'}: {test} failed in {count} of {n} runs")
    print(f"{n - bad_runs} of {n} suite runs passed")
    return 0 if bad_runs == 0 else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="tools/repeat.py", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    m = sub.add_parser("mission", help="run a mission n times: identical trajectory hashes?")
    m.add_argument("mission")
    m.add_argument("-n", type=int, default=20)
    m.add_argument("--seed", type=int, default=None)
    m.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    s = sub.add_parser("suite", help="run the test suite n times in a row: any flaky test?")
    s.add_argument("-n", type=int, default=10)
    s.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")
    args = parser.parse_args(argv)
    if args.what == "mission":
        return repeat_mission(args.mission, args.n, args.seed, args.overrides)
    return repeat_suite(args.n, args.pytest_args)


if __name__ == "__main__":
    sys.exit(main())
