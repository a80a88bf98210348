"""TerrainMapper end to end: robustness, incremental == whole-map results, windows, missions."""

import math

import numpy as np
import pytest
from scipy.ndimage import minimum_filter

from terraprobe.mapping import mapper_for
from terraprobe.schema import Mission
from terraprobe.sim.mission_schema import sim_mission
from terraprobe.terrain import (
    GridGeometry,
    TerrainMapper,
    costmap_from_traversability,
    ground_plane_fit,
    optical_pose,
)
from terraprobe.terrain.step import SEE_THROUGH_EVIDENCE


def snapshot(mapper):
    return {k: v.copy() for k, v in mapper.map.layers.items()}


def assert_same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_from_mission_sizes_the_map():
    mission = sim_mission({"terraprobe": 1, "name": "t", "world": {"bounds": [-1.0, -4.0, 15.0, 4.0]},
                                      "goal": {"position": [14.0, 0.0]}, "terrain": {"resolution": 0.1}})
    mapper = mapper_for(mission)
    # (15 - -1) / 0.1 = 160 cells along x, (4 - -4) / 0.1 = 80 along y
    assert mapper.geometry.shape == (160, 80) and mapper.geometry.origin == (-1.0, -4.0)
    assert mapper.window == 3  # 0.25 m / 0.1 m = 2.5 -> 3 (odd, at least 3)
    names = set(mapper.map.layers)
    assert {"elevation", "elevation_variance", "slope", "roughness", "semantic/plants", "semantic/water",
            "collapsibility", "collapsibility_variance", "traversability", "traversability_variance",
            "region", "observed"} <= names
    assert mapper.map["region"].dtype == np.int32 and mapper.observed.dtype == bool


@pytest.mark.parametrize("bad", ["nan", "inf", "zero", "far"])
def test_invalid_frames_change_nothing(helpers, bad):
    geo = GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05)
    mapper = TerrainMapper(geo)
    frame, seg = helpers.down_frame(labels=np.ones((60, 80)))
    mapper.integrate(frame, seg)
    before = snapshot(mapper)
    value = {"nan": np.nan, "inf": np.inf, "zero": 0.0, "far": 100.0}[bad]
    depth = np.full((60, 80), value, np.float32)
    mapper.integrate(helpers.make_frame(frame.camera_pose, depth, helpers.SMALL), seg)
    mapper.integrate(helpers.make_frame(frame.camera_pose, depth, helpers.SMALL), None)
    assert_same(before, snapshot(mapper))


def test_nan_pose_and_bad_segmentation(helpers):
    mapper = TerrainMapper(GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05))
    frame, _ = helpers.down_frame()
    before = snapshot(mapper)
    pose = frame.camera_pose.copy()
    pose[0, 3] = np.nan
    mapper.integrate(helpers.make_frame(pose, frame.depth, helpers.SMALL))
    assert_same(before, snapshot(mapper))
    from terraprobe.types import Segmentation

    with pytest.raises(ValueError, match="segmentation"):
        mapper.integrate(frame, Segmentation(np.zeros((5, 5), np.uint8)))
    assert_same(before, snapshot(mapper))


def test_points_outside_the_map_change_nothing(helpers):
    geo = GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05)
    mapper = TerrainMapper(geo)
    before = snapshot(mapper)
    frame, seg = helpers.down_frame(xy=(10.0, 10.0), labels=np.ones((60, 80)))
    mapper.integrate(frame, seg)
    assert_same(before, snapshot(mapper))
    # half in, half out: only cells inside change, and nothing raises
    frame, seg = helpers.down_frame(xy=(2.0, 0.0))
    mapper.integrate(frame, seg)
    assert 0 < mapper.observed.sum() and mapper.observed[-1].any()


def test_nan_pixels_in_a_frame_are_skipped(helpers):
    geo = GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05)
    mapper = TerrainMapper(geo)
    frame, _ = helpers.down_frame()
    depth = frame.depth.copy()
    depth[::2] = np.nan
    depth[1::4] = np.inf
    mapper.integrate(helpers.make_frame(frame.camera_pose, depth, helpers.SMALL))
    elev = mapper.map["elevation"][mapper.observed]
    assert len(elev) > 100 and np.all(np.abs(elev) < 1e-5)


@pytest.mark.parametrize("deg", [10.0, 20.0])
def test_ramp_through_the_pipeline(helpers, deg):
    """A depth frame of the plane z = tan(a) x (analytic) gives slope a within 1 deg."""
    intr = helpers.INTR
    pose = optical_pose(np.array([0.0, 0.0, 1.2]), pitch_down=math.radians(60))
    depth = helpers.plane_depth(pose, intr, slope_x=math.tan(math.radians(deg))).astype(np.float32)
    mapper = TerrainMapper(GridGeometry.from_bounds((-1.0, -3.0, 5.0, 3.0), 0.05))
    mapper.integrate(helpers.make_frame(pose, depth, intr))
    slope = mapper.map["slope"]
    # cells on the frame's edge are only partly covered: their mean height belongs to the points'
    # centroid, not the cell centre (up to half a cell off), which tilts windows that include them.
    # Check the cells whose window and its rim (7 x 7) are fully observed.
    ok = minimum_filter(mapper.observed.astype(np.uint8), size=7, mode="constant") > 0
    assert ok.sum() > 200 and np.isfinite(slope[ok]).all()
    assert np.all(np.abs(np.degrees(slope[ok]) - deg) < 1.0)
    # geometric traversability: 1 - 0.5 * slope / 0.5 - 0.5 * roughness / 0.1 (roughness ~ 0)
    t = mapper.map["traversability"][ok]
    np.testing.assert_allclose(t, 1.0 - math.radians(deg), atol=0.03)


def test_incremental_results_equal_whole_map_results(helpers):
    """Box-limited updates give the same slope and costmap as a whole-map recomputation."""
    geo = GridGeometry.from_bounds((-2.0, -2.0, 3.0, 3.0), 0.05)
    mapper = TerrainMapper(geo)
    rng = np.random.default_rng(3)
    labels = np.zeros((60, 80), np.uint8)
    labels[20:40, 20:40] = 1
    spots = [(rng.uniform(-1.5, 2.5), rng.uniform(-1.5, 2.5), rng.uniform(0.6, 1.0)) for _ in range(5)]
    for k in range(10):  # each spot seen twice in a row: its plants become known
        x, y, height = spots[k // 2]
        frame, seg = helpers.down_frame(xy=(x, y), height=height, labels=labels)
        depth = frame.depth + rng.normal(0, 0.01, frame.depth.shape).astype(np.float32)
        depth[rng.random(depth.shape) < 0.05] = 0.0
        depth[10:20, 10:20] -= 0.3  # a box on the ground (closer to the camera = higher)
        mapper.integrate(helpers.make_frame(frame.camera_pose, depth, helpers.SMALL), seg)
        cm = mapper.costmap(0.2)
        if k == 3:
            mapper.apply_probe(mapper.regions.ids()[0], 0.95)
    cm = mapper.costmap(0.2)
    with np.errstate(invalid="ignore"):  # plant evidence (terrain.vegetation): heights that enter no plane fit
        vegetation = mapper.map["semantic/plants"] >= SEE_THROUGH_EVIDENCE
    assert vegetation.any()
    full = ground_plane_fit(mapper.map["elevation"], geo.resolution, mapper.window,
                            mapper.map["elevation_variance"], vegetation)
    np.testing.assert_allclose(mapper.map["slope"], full.slope, atol=1e-5, equal_nan=True)
    np.testing.assert_allclose(mapper.map["roughness"], full.roughness, atol=1e-5, equal_nan=True)
    ref = costmap_from_traversability(geo, mapper.map["traversability"], 0.2, 0.2, mapper.map["region"],
                                      mapper.probed_cells())
    assert cm.lethal.any() and cm.unknown.any() and not cm.unknown.all()
    assert cm.questionable.any() and (mapper.probed_cells() & (mapper.map["region"] > 0)).any()  # probed and unprobed
    for name in ("cost", "lethal", "unknown", "questionable"):
        np.testing.assert_array_equal(getattr(cm, name), getattr(ref, name), err_msg=name)


def test_costmap_is_cached_until_the_next_integrate(helpers):
    mapper = TerrainMapper(GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05))
    frame, _ = helpers.down_frame()
    mapper.integrate(frame)
    a = mapper.costmap(0.3)
    snap = a.copy()
    assert mapper.costmap(0.3) is a
    frame, _ = helpers.down_frame(xy=(1.0, 1.0))
    mapper.integrate(frame)
    b = mapper.costmap(0.3)
    assert b.unknown.sum() < snap.unknown.sum()  # live arrays updated; the copy kept the old state
    assert mapper.costmap(0.5) is not b  # another footprint: rebuilt
    with pytest.raises(ValueError, match="footprint"):
        mapper.costmap(float("nan"))


def test_local_window(helpers):
    mapper = TerrainMapper(GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05))
    frame, _ = helpers.down_frame()
    mapper.integrate(frame)
    win = mapper.local_window((0.0, 0.0), 1.0)
    assert win.geometry.shape == (20, 20) and win.geometry.origin == pytest.approx((-0.5, -0.5))
    # cell (0, 0) of the window is global cell (30, 30)
    np.testing.assert_array_equal(win["elevation"], mapper.map["elevation"][30:50, 30:50])
    assert mapper.local_window((0.0, 0.0)).geometry.shape == (80, 80)  # terrain.local_size = 4 m
    corner = mapper.local_window((-2.0, -2.0), 1.0)  # 3/4 outside: padded as unknown
    assert np.isnan(corner["elevation"][:10]).all() and not corner["observed"][:10].any()
    assert (corner["region"] == 0).all()


def test_apply_probe_validates():
    mapper = TerrainMapper(GridGeometry.from_bounds((0.0, 0.0, 1.0, 1.0), 0.05))
    with pytest.raises(KeyError):
        mapper.apply_probe(7, 0.5)
    with pytest.raises(ValueError):
        mapper.apply_probe(1, float("nan"))


def test_the_mapper_config_defaults_are_the_mission_schemas():
    # two places hold the paper's values (the schema and the mapper's own config): they agree
    from terraprobe.mapping import mapper_config
    from terraprobe.terrain.config import MapperConfig

    mission = Mission.model_validate({"terraprobe": 1, "name": "x", "goal": {"position": [0, 0]}})
    assert mapper_config(mission) == MapperConfig()
    assert dict(MapperConfig().semantic_traversability) == {"plants": 0.8, "water": 0.3}


@pytest.mark.parametrize("cover, walled", [("water", True), ("plants", False)])
def test_a_block_in_water_is_geometry_and_one_in_plants_is_not(helpers, cover, walled):
    """A camera 1 m above a 1.14 m x 0.86 m field of ``cover`` (the whole 80 x 60 SMALL image)
    with a 0.3 m box at its middle, seen three times. Water is no vegetation (``terrain.vegetation``
    is ``[plants]``): its heights enter the plane fits and steps, so the box's rim is lethal by
    its geometry (a 0.3 m step against ``critical_step`` 0.045 m), which the step gate makes
    lethal whatever the class (Algorithm 1 alone gives water's 0.3). Plant heights are blade
    tops: left out, the same rim is judged by its class (T 0.8)."""
    from terraprobe.types import SEMANTIC_CLASSES

    geo = GridGeometry.from_bounds((-1.0, -1.0, 1.0, 1.0), 0.05)
    mapper = TerrainMapper(geo)
    labels = np.full((60, 80), SEMANTIC_CLASSES.index(cover), np.uint8)
    frame, seg = helpers.down_frame(labels=labels, intr=helpers.SMALL)
    depth = frame.depth.copy()
    depth[25:35, 35:45] -= 0.3  # the box: 10 x 10 pixels, 0.14 m square, 0.3 m closer
    for _ in range(3):
        mapper.integrate(helpers.make_frame(frame.camera_pose, depth, helpers.SMALL), seg)
    lethal = mapper.map["traversability"] <= 0.2
    assert bool(lethal.any()) is walled
    if walled:  # about the box at the map's middle, not anywhere else
        i, j = np.nonzero(lethal)
        centre = geo.cell_to_world(np.stack([i, j], axis=1))
        assert np.abs(centre).max() < 0.3
