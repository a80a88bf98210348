"""The ray-cast ground floors: geometry and shading worked out by hand, and the picture against
TinyRenderer drawing the floors' mesh itself."""

from __future__ import annotations

import numpy as np
import pytest

from terraprobe.sim import camera as cam
from terraprobe.sim.ground_caster import FLOOR_LIFT, Floors, light_intensity
from terraprobe.sim.raster import Grid
from terraprobe.types import CameraIntrinsics
from tests.sim.helpers import make_rig, mission

CLIP = (cam.NEAR, cam.FAR)


def _texture() -> np.ndarray:
    """4 x 4 texels whose red channel is 10 (row) + col, green 100, blue 200."""
    t = np.zeros((4, 4, 3), dtype=np.uint8)
    t[..., 0] = 10 * np.arange(4)[:, None] + np.arange(4)[None, :]
    t[..., 1], t[..., 2] = 100, 200
    return t


def _down(x: float, y: float, z: float) -> np.ndarray:
    """A camera at (x, y, z) looking straight down, image x along map +x (optical y along -y)."""
    T = np.eye(4)
    T[:3, :3] = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
    T[:3, 3] = (x, y, z)
    return T


K = CameraIntrinsics(10.0, 10.0, 2.0, 2.0, 5, 5, 0.2, 6.0)  # 5 x 5 px, principal point at (2, 2)


def test_light_intensity_is_tinyrenderers_for_an_upward_face():
    # 0.6 ambient + 0.35 diffuse + 0.05 specular (exponent 2), the sum capped at 0.4
    lz = 100 / np.sqrt(50**2 + 30**2 + 100**2)
    assert float(light_intensity()) == pytest.approx(0.6 + 0.35 * lz + 0.05 * lz**2, abs=1e-7)  # 0.93966
    assert float(light_intensity((0, 0, 5))) == pytest.approx(1.0)  # cap
    assert float(light_intensity((1, 0, 0))) == pytest.approx(0.6)  # grazing: ambient only
    assert float(light_intensity((0, 0, -1))) == pytest.approx(0.6)  # from below


def test_a_camera_looking_down_sees_the_floor_at_its_height_with_the_texel_beneath():
    grid = Grid(0.0, 0.0, 0.5, 4, 4)  # 2 m x 2 m
    floors = Floors(grid, np.zeros((4, 4), np.int16), np.array([0.0]), _texture(), 2.0)
    depth, rgb = floors.cast(K, _down(0.3, 1.1, 1.5), CLIP, light_direction=(0, 0, 1))
    # a plane square to the optical axis: every pixel's optical depth is the height above it
    np.testing.assert_allclose(depth, 1.5 - FLOOR_LIFT, atol=1e-6)
    # the principal pixel looks at (0.3, 1.1): u = 0.15, v = 0.55 of the 2 m tile, column
    # int(0.15 * 4) = 0, row int((1 - 0.55) * 4) = 1; a light straight above shades by 1.0
    assert rgb[2, 2].tolist() == [10, 100, 200]
    # one pixel right is 0.15 m further along +x (1.5 m / fx 10): u = 0.225, still column 0;
    # two pixels down is 0.3 m along -y: v = 0.4, row int(0.6 * 4) = 2
    assert rgb[2, 3, 0] == 10 and rgb[4, 2, 0] == 20
    _, dim = floors.cast(K, _down(0.3, 1.1, 1.5), CLIP)  # the default light: truncated 0.93966
    assert dim[2, 2].tolist() == [9, 93, 187]


def test_a_ray_through_a_hole_sees_the_deeper_floor_and_none_beyond_the_grid():
    # three 1 m cells along x: ground, a pit whose floor is 0.5 m down, ground
    grid = Grid(0.0, 0.0, 1.0, 3, 1)
    level = np.array([[0], [1], [0]], dtype=np.int16)
    floors = Floors(grid, level, np.array([0.0, -0.5]), _texture(), 2.0)
    depth, _ = floors.cast(K, _down(1.5, 0.5, 1.0), CLIP)
    assert depth[2, 2] == pytest.approx(1.5 - FLOOR_LIFT, abs=1e-6)  # the pit floor
    # 0.7 m off axis (7 px at fx 10): the ray meets z = 0 at x = 1.5 + 0.7 = 2.2, over ground
    wide = CameraIntrinsics(10.0, 10.0, 7.0, 0.0, 15, 1, 0.2, 6.0)
    d, _ = floors.cast(wide, _down(1.5, 0.5, 1.0), CLIP)
    assert d[0, 14] == pytest.approx(1.0 - FLOOR_LIFT, abs=1e-6)
    assert d[0, 7] == pytest.approx(1.5 - FLOOR_LIFT, abs=1e-6)
    # no floor drawn in the pit (level -1): the ray passes it and finds nothing
    level[1, 0] = -1
    d, _ = floors.cast(K, _down(1.5, 0.5, 1.0), CLIP)
    assert np.isinf(d[2, 2])
    # beyond the grid, and upward rays, see nothing
    d, _ = floors.cast(K, _down(5.0, 0.5, 1.0), CLIP)
    assert np.isinf(d).all()
    up = _down(1.5, 0.5, 1.0)
    up[:3, 2] *= -1.0
    up[:3, 1] *= -1.0
    assert np.isinf(floors.cast(K, up, CLIP)[0]).all()


@pytest.mark.sim
@pytest.mark.parametrize("light", [None, (1.0, -0.5, 2.0)])
def test_the_cast_floors_look_as_tinyrenderer_draws_them(monkeypatch, light):
    # a world with a pit under water, a collapsible patch (its void floor showing where tiles
    # are gone), plants and a ramp; the floors' mesh (built for the GUI) drawn by TinyRenderer
    # against the ray-cast floors
    import terraprobe.sim.rig as rig_module

    build = rig_module.build_world
    monkeypatch.setattr(rig_module, "build_world", lambda *a, **kw: build(*a, **{**kw, "floor_mesh": True}))
    m = mission(patches=[
        {"name": "pond", "area": {"circle": [2.0, -1.2, 0.6]}, "cover": "water", "ground": "pit", "depth": 0.4},
        {"name": "crust", "area": {"box": [2.0, 0.2, 3.0, 1.2]}, "ground": "collapsible"},
        {"name": "bush", "area": {"box": [3.4, -1.0, 4.4, 0.6]}, "cover": "plants"},
    ], relief=[{"area": {"box": [0.6, 0.8, 1.4, 1.8]}, "kind": "ramp", "rise": 0.15, "axis": "y"}])
    rig = make_rig(m, depth_noise=False, camera_latency=0.0)
    try:
        p, c, w = rig._p, rig._cid, rig.world
        assert len(w.crust.update({b: 1e6 for b in w.crust.bodies[::4]}, dt=1.0)) > 3  # holes in the crust
        k = rig.intrinsics
        cast = cam.FrameRenderer(p, c, k, rig._lut, None, w.floors, tuple(w.floor_bodies))
        drawn = cam.FrameRenderer(p, c, k, rig._lut, None, None, ())
        views = [((0.0, 0.0, 0.6), (1.8, 0.0, 0.0)), ((1.0, -1.2, 0.9), (2.0, -1.2, 0.0)),
                 ((2.5, -0.6, 1.2), (2.5, 0.7, 0.0)), ((2.6, 0.0, 0.7), (4.2, -0.2, 0.0))]
        seen = 0
        for eye, target in views:
            pose = cam.look_at(eye, target)
            rgb_c, z_c, truth_c = cast.arrays(pose, None, light)
            rgb_d, z_d, truth_d = drawn.arrays(pose, None, light)
            assert np.mean((rgb_c != rgb_d).any(axis=-1)) < 5e-4  # texel ties at float rounding
            np.testing.assert_allclose(z_c, z_d, atol=2e-4)  # TinyRenderer's float32 depth buffer
            np.testing.assert_array_equal(truth_c, truth_d)
            seen += int((z_c > 0).sum())
        assert seen > 0.9 * len(views) * k.width * k.height
    finally:
        rig.close()


def test_plain_ground_beyond_the_raster_is_the_outer_floor():
    # a 1 m x 1 m raster holding a pit (floor 0.5 m down) inside a 10 m x 10 m plain world at z = 0
    grid = Grid(4.0, 4.0, 1.0, 1, 1)
    floors = Floors(grid, np.array([[1]], np.int16), np.array([0.0, -0.5]), _texture(), 2.0,
                    outer=(0.0, 0.0, 10.0, 10.0), outer_level=0)
    d, _ = floors.cast(K, _down(4.5, 4.5, 1.0), CLIP)
    assert d[2, 2] == pytest.approx(1.5 - FLOOR_LIFT, abs=1e-6)  # the pit, from the raster
    d, _ = floors.cast(K, _down(7.0, 2.0, 1.0), CLIP)
    np.testing.assert_allclose(d, 1.0 - FLOOR_LIFT, atol=1e-6)  # plain ground all round
    d, _ = floors.cast(K, _down(12.0, 2.0, 1.0), CLIP)
    assert np.isinf(d).all()  # beyond the world: nothing


def test_a_huge_world_is_rasterised_around_what_is_in_it():
    from terraprobe.sim.world import MARGIN, ground_grid, plain_strips

    small = mission()
    full, outer = ground_grid(small)
    assert outer is None and (full.nx, full.ny) == (100, 80)  # (7 + 3) / 0.1, (5 + 3) / 0.1
    m = mission(bounds=(-500.0, -500.0, 500.0, 500.0),
                patches=[{"name": "bush", "area": {"box": [2.0, -1.0, 3.0, 1.0]}, "cover": "plants"}])
    grid, outer = ground_grid(m)
    # patches, start (0, 0) and goal (5, 0), plus the 1.5 m margin: x [-1.5, 6.5], y [-2.5, 2.5]
    # on the world's 0.1 m raster, which starts at -501.5 m
    assert outer == pytest.approx((-500.0 - MARGIN, -500.0 - MARGIN, 500.0 + MARGIN, 500.0 + MARGIN))
    assert (grid.x0, grid.y0) == pytest.approx((-1.5, -2.5)) and (grid.nx, grid.ny) == (80, 50)
    strips = plain_strips(outer, grid)
    area = sum((x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in strips)
    assert len(strips) == 4 and area == pytest.approx(1003.0**2 - 8.0 * 5.0)
