"""A 1 km x 1 km mission runs a short walk in well under 1 GB: its map starts small around the
robot and grows with what is seen (terraprobe.terrain.growth), and the rig rasterises only the
ground around what the world holds (terraprobe.sim.world.ground_grid).

The run is a subprocess of its own, so its peak resident set size (``VmHWM`` of
/proc/self/status, where there is one: ``ru_maxrss`` can carry the RSS of the parent that forked
it, a test process of a gigabyte late in the suite) is the mission's alone.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.sim]

MISSION = Path(__file__).with_name("huge-world.yaml")
GIB = 2**30

_SCRIPT = r"""
import json, resource, sys
from pathlib import Path
from terraprobe.loader import load_mission
from terraprobe.plugin_manager import load_registry
from terraprobe.runner import MissionRunner

registry = load_registry(autoload=False)
runner = MissionRunner(load_mission(sys.argv[1], [], registry), registry, out_dir=Path(sys.argv[2]))
runner.setup()
first = runner.mapper.geometry
runner.run()
mem = runner.mapper.memory()
last = runner.mapper.geometry
report = runner.finish()
try:  # this process's own high-water mark (ru_maxrss may carry the forking parent's)
    hwm = [l for l in Path("/proc/self/status").read_text().splitlines() if l.startswith("VmHWM:")]
    peak = int(hwm[0].split()[1]) * 1024
except (OSError, IndexError):
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * (1 if sys.platform == "darwin" else 1024)
print(json.dumps({"outcome": report["outcome"], "violations": report["safety_violations"],
                  "first": [first.origin, first.shape], "last": [last.origin, last.shape],
                  "growing": runner.mapper.growth is not None, "map_bytes": mem.nbytes, "peak_rss": peak}))
"""


def test_a_1km_world_runs_a_short_walk_in_under_1_gb(tmp_path):
    done = subprocess.run([sys.executable, "-c", _SCRIPT, str(MISSION), str(tmp_path)], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["outcome"] == "reached" and result["violations"] == []
    assert result["growing"]
    # the first window: whole 64-cell (3.2 m) tiles round the start +- 8 m, on the lattice that
    # starts at the world's corner (-500, -500): cells 9840 .. 10160 -> tiles 153 .. 158, i.e.
    # 6 tiles = 384 cells from -500 + 153 * 3.2 = -10.4 m
    (x0, y0), shape = result["first"]
    assert (x0, y0) == pytest.approx((-10.4, -10.4)) and tuple(shape) == (384, 384)
    assert max(result["last"][1]) <= 512  # never wider than the window's 25.6 m
    assert result["map_bytes"] < 64 * 2**20
    assert result["peak_rss"] < 1 * GIB, f"peak RSS {result['peak_rss'] / GIB:.2f} GiB"
    assert (tmp_path / "report.json").exists() and (tmp_path / "map.png").exists()
