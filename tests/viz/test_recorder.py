"""mission.rrd: every Recorder method, read back with rerun's own CLI; NullRecorder."""

from __future__ import annotations

import numpy as np
import pytest

from terraprobe.terrain.grid import GridGeometry, GridMap
from terraprobe.types import CameraIntrinsics, Path, RGBDFrame, Segmentation
from terraprobe.viz import Every, NullRecorder, Recorder

EXPECTED = {
    "camera/rgb", "camera/depth", "camera/segmentation", "world/camera",
    "map/traversability", "map/elevation", "map/slope", "map/roughness", "map/semantic/plants",
    "map/semantic/water", "map/collapsibility", "map/region", "world/map", "world/terrain",
    "world/robot", "world/trajectory", "world/path", "world/probes", "probe/force",
    "probe/collapsibility", "tree/status", "events",
}


def make_map() -> GridMap:
    g = GridGeometry.from_bounds((-1.0, -2.0, 5.0, 2.0), 0.05)
    m = GridMap(g)
    xs, ys = g.cell_centres()
    m["elevation"] = (0.02 * xs).astype(np.float32)
    m.add("slope", 0.05)
    m.add("roughness", 0.01)
    m.add("semantic/plants", np.nan)[40:60, 30:50] = 0.9
    m.add("semantic/water", 0.0)
    m.add("collapsibility", np.nan)[40:60, 30:50] = 0.85
    t = m.add("traversability", 1.0)
    t[40:60, 30:50] = 0.1
    t[:, :5] = np.nan
    m.add("region", 0.0)[40:60, 30:50] = 1
    return m


def make_frame(stamp: float) -> tuple[RGBDFrame, Segmentation]:
    k = CameraIntrinsics(fx=100.0, fy=100.0, cx=32.0, cy=24.0, width=64, height=48)
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[:, :32] = (40, 160, 40)
    depth = np.full((48, 64), 2.0, np.float32)
    depth[0, 0] = np.nan
    depth[1, 1] = 10.0  # beyond max range
    pose = np.eye(4)
    pose[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # optical z forward along map x
    pose[:3, 3] = [0.3, 0.0, 0.5]
    labels = np.zeros((48, 64), np.uint8)
    labels[:, :32] = 1
    return RGBDFrame(rgb, depth, k, pose, stamp), Segmentation(labels)


def exercise(rec) -> None:
    """Call every Recorder method a few times, as a runner would."""
    m = make_map()
    traj = []
    for tick in range(4):
        t = 0.2 * tick
        rec.set_time(t, tick)
        frame, seg = make_frame(t)
        rec.log_frame(frame, seg)
        rec.log_maps(m, 0.2)
        traj.append((0.1 * tick, 0.0))
        rec.log_robot((0.1 * tick, 0.0, 0.45, 0.05 * tick), np.array(traj))
        rec.log_path(Path(np.array([[0.1 * tick, 0.0], [2.0, 1.0], [4.5, 0.0]]), cost=3.0))
        rec.log_tree("[-] mission\n    --> perceive [RUNNING]", "RUNNING")
        rec.log_event(f"tick {tick}")
    for k in range(5):
        rec.log_force(0.6 + 0.01 * k, 10.0 + k)
    rec.log_probe((2.0, 0.0), 11.3, 0.89)
    rec.log_probe([2.5, 0.2], 95.0, 0.05)
    rec.log_maps(m, 0.2, roi=(0.0, -1.0, 3.0, 1.0), layers=["traversability"], force=True)
    rec.log_path([])  # no path: cleared
    rec.log_event("done", level="WARN")
    rec.close()
    rec.close()  # idempotent
    rec.log_event("after close is ignored")


def test_null_recorder_accepts_everything():
    rec = NullRecorder()
    assert isinstance(rec, Recorder) and rec.enabled is False
    exercise(rec)
    with NullRecorder() as r:
        r.log_event("x")


def test_rerun_recording_verifies_and_has_every_entity(tmp_path):
    pytest.importorskip("rerun")
    from terraprobe.viz import RerunRecorder, entity_paths, verify

    out = tmp_path / "out" / "mission.rrd"
    rec = RerunRecorder(out, recording_name="test-mission")
    assert isinstance(rec, Recorder) and rec.enabled
    exercise(rec)
    assert rec.closed and out.is_file()
    verify(out)
    paths = entity_paths(out)
    assert EXPECTED <= paths, EXPECTED - paths
    assert not any(p.startswith(("view/", "viewport", "container/", "__")) for p in paths)
    assert "__properties" in entity_paths(out, include_internal=True)


def test_verify_rejects_garbage(tmp_path):
    pytest.importorskip("rerun")
    from terraprobe.viz import RecordingError, entity_paths, verify

    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not a recording at all")
    with pytest.raises(RecordingError):
        verify(bad)
    with pytest.raises(RecordingError):
        verify(tmp_path / "missing.rrd")
    with pytest.raises(RecordingError):
        entity_paths(tmp_path / "missing.rrd")


def test_map_entity_names():
    pytest.importorskip("rerun")
    from terraprobe.viz.recorder import map_entity

    assert map_entity("traversability") == "map/traversability"
    assert map_entity("semantic/plants") == "map/semantic/plants"


def test_every_throttles_on_the_mission_clock():
    every = Every(1.0)
    assert [every(t) for t in (0.0, 0.2, 0.99, 1.0, 1.5, 2.1)] == [True, False, False, True, False, True]
    assert all(Every(0.0)(t) for t in (0.0, 0.0, 0.1))
    e = Every(1.0)
    assert e(5.0) and e(0.0)  # a clock that goes back (new mission) logs again


def test_maps_are_strided_to_the_cell_budget_unless_a_call_gives_its_own(tmp_path):
    pytest.importorskip("rerun")
    from terraprobe.viz import RerunRecorder

    m = make_map()  # 120 x 80 cells
    rec = RerunRecorder(tmp_path / "m.rrd", map_max_cells=1000, blueprint=False)
    sizes: list[tuple[int, int]] = []

    class Spy:  # the rerun module, noting the size of every picture the recorder makes
        def __init__(self, rr):
            self._rr = rr

        def __getattr__(self, name):
            return getattr(self._rr, name)

        def Image(self, picture, *args, **kwargs):
            sizes.append(picture.shape[:2])
            return self._rr.Image(picture, *args, **kwargs)

    rec._rr = Spy(rec._rr)
    rec.log_maps(m, 0.2, force=True)  # 9600 cells over a budget of 1000: every 4th cell
    live = set(sizes)
    sizes.clear()
    rec.log_maps(m, 0.2, force=True, max_cells=10_000)  # in full
    rec.close()
    assert live == {(20, 30)} and set(sizes) == {(80, 120)}  # pictures are y-up: (ny, nx)


def test_the_trajectory_is_throttled_and_logged_whole_at_close_and_the_tree_when_it_changes(tmp_path):
    pytest.importorskip("rerun")
    from terraprobe.viz import RerunRecorder

    rec = RerunRecorder(tmp_path / "t.rrd", trajectory_period_s=1.0, blueprint=False)
    strips: list[int] = []
    texts: list[str] = []

    class Spy:  # the rerun module, noting every trajectory line and tree text the recorder makes
        def __init__(self, rr):
            self._rr = rr

        def __getattr__(self, name):
            return getattr(self._rr, name)

        def LineStrips3D(self, lines, *args, **kwargs):
            strips.append(len(lines[0]))
            return self._rr.LineStrips3D(lines, *args, **kwargs)

        def TextDocument(self, text, *args, **kwargs):
            texts.append(text)
            return self._rr.TextDocument(text, *args, **kwargs)

    rec._rr = Spy(rec._rr)
    trail: list[tuple[float, float]] = []
    for tick in range(12):  # 0.0 .. 2.2 s
        rec.set_time(0.2 * tick, tick)
        trail.append((0.1 * tick, 0.0))
        rec.log_robot((0.1 * tick, 0.0, 0.45, 0.0), trail)
        rec.log_tree("--> perceive" if tick < 6 else "--> follow-path", "RUNNING")
    rec.close()
    # due at 0.0 s (one point: no line), 1.0 s (6 points), 2.0 s (11), then whole at close (12)
    assert strips == [6, 11, 12]
    assert texts == ["status: RUNNING\n\n--> perceive", "status: RUNNING\n\n--> follow-path"]
