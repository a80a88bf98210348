"""The ``nearest`` probe planner on hand-made regions (paper 5.3)."""

from __future__ import annotations

import numpy as np
import pytest

from terraprobe.errors import NoProbePointError
from terraprobe.plugins.planners import NearestParams, NearestProbePlanner, downsample

from .helpers import make_costmap

RES = 0.05


def world(nx=120, ny=80):
    """12 m x 4 m of free ground at 0.05 m, origin (0, -2)."""
    return np.ones((nx, ny), dtype=np.float32)


def region_box(cm, x0, x1, y0, y1):
    xs, ys = cm.geometry.cell_centres()
    inside = (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)
    return inside, np.stack([xs[inside], ys[inside]], axis=1)


def setup(x0=3.0, x1=4.0, y0=-0.5, y1=0.5, cost=None):
    cost = world() if cost is None else cost
    cm0 = make_costmap(cost, resolution=RES, origin=(0.0, -2.0))
    mask, cells = region_box(cm0, x0, x1, y0, y1)
    cm = make_costmap(cost, resolution=RES, origin=(0.0, -2.0), questionable=mask)
    return cm, cells


def test_downsample_keeps_one_member_per_voxel():
    pts = np.array([[0.01, 0.01], [0.05, 0.05], [0.19, 0.02], [0.25, 0.05], [0.31, 0.15]])
    out = downsample(pts, 0.2)
    assert len(out) == 2
    for p in out:
        assert any(np.allclose(p, q) for q in pts)  # members, not centroids
    assert downsample(np.zeros((0, 2)), 0.2).shape == (0, 2)


def test_inset_probes_inside_the_border():
    cm, cells = setup()
    target = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (1.0, 0.0), (0.4, 0.8), cm)
    px, py = target.point
    # the region starts at x = 3.0; an inset of 0.15 m keeps the point > 0.15 m inside it, and the
    # nearest such down-sampled point is within one 0.2 m voxel of that depth
    assert 3.15 < px <= 3.15 + 0.2 + 1e-9 and abs(py) <= 0.15


def test_nearest_point_faces_the_robot():
    cm, cells = setup()
    target = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.0)).plan(cells, (1.0, 0.0), (0.4, 0.8), cm)
    px, py = target.point
    assert 3.0 <= px <= 3.2 and abs(py) <= 0.15  # the region's near edge, on the robot's side
    sx, sy = target.stand
    d = np.hypot(px - sx, py - sy)
    assert 0.4 - 1e-9 <= d <= 0.8 + 1e-9
    assert sx < 3.0 - 0.35  # the footprint stays off the region
    assert target.distance == pytest.approx(np.hypot(sx - 1.0, sy))
    # the chosen point is the nearest candidate that has a stand
    cands = downsample(cells, 0.2, cm.geometry.origin)
    nearest = np.min(np.linalg.norm(cands - (1.0, 0.0), axis=1))
    assert np.hypot(px - 1.0, py) == pytest.approx(nearest, abs=0.05)


def test_robot_already_in_reach_stays_put():
    cm, cells = setup()
    # the nearest point is (3.175, -0.075): 0.679 m from (2.5, 0), inside [0.4, 0.8] less the
    # 0.03 m margins
    target = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (2.5, 0.0), (0.4, 0.8), cm)
    assert target.distance == pytest.approx(0.0)
    assert target.stand == pytest.approx((2.5, 0.0))


def test_a_stand_on_the_edge_of_reach_moves_inside_it_to_a_cell_centre():
    cm, cells = setup()
    # from (2.4, 0) the point is 0.779 m away: in reach, but only 2.1 cm inside it
    target = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (2.4, 0.0), (0.4, 0.8), cm)
    sx, sy = target.stand
    d = np.hypot(target.point[0] - sx, target.point[1] - sy)
    assert 0.43 - 1e-9 <= d <= 0.77 + 1e-9 and target.distance > 0.0
    # a path to the stand ends at the centre of its cell, so the stand is one (0.05 m cells)
    ij = cm.geometry.world_to_cell(np.array([[sx, sy]]))
    assert cm.geometry.cell_to_world(ij)[0] == pytest.approx((sx, sy))
    # without the margins the robot stays on the edge
    edge = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15, stand_margin=0.0)).plan(cells, (2.4, 0.0), (0.4, 0.8), cm)
    assert edge.stand == pytest.approx((2.4, 0.0))


def test_blocked_side_uses_another_side():
    cost = world()
    cost[:56, :] = np.inf  # lethal up to x = 2.8: the robot's side of the region is blocked
    cm, cells = setup(cost=cost)
    target = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (1.0, 0.0), (0.4, 0.8), cm)
    sx, sy = target.stand
    # stand cells are checked at their centres: allow half a cell of rounding
    assert sx >= 2.8 + 0.35 - RES
    assert abs(sy) > 0.475 + 0.35 - RES or sx > 4.0 + 0.35 - RES  # from above, below or behind


def test_unreachable_region_raises():
    cost = world()
    cm, cells = setup(cost=cost)
    lethal = cost.copy()
    mask, _ = region_box(cm, 1.5, 5.5, -1.5, 1.5)
    lethal[mask] = np.inf
    lethal[np.asarray(cm.questionable)] = 1.0  # the region itself is fine, everything around lethal
    cm2 = make_costmap(lethal, resolution=RES, origin=(0.0, -2.0), questionable=cm.questionable)
    with pytest.raises(NoProbePointError, match="standable"):
        NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (0.5, 0.0), (0.4, 0.8), cm2)


def test_big_region_interior_only_edge_points_reachable():
    cm, cells = setup(x0=3.0, x1=8.0, y0=-1.5, y1=1.5)
    target = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (1.0, 0.0), (0.4, 0.8), cm)
    assert target.point[0] < 3.0 + 0.8 - 0.35 + 0.2  # reach minus footprint, plus a voxel


def test_unknown_ground_is_not_standable():
    cost = world()
    cm, cells = setup()
    unknown = np.zeros(cost.shape, bool)
    unknown[:58, :] = True  # nothing observed up to x = 2.9
    cm2 = make_costmap(cost, resolution=RES, origin=(0.0, -2.0), unknown=unknown, questionable=cm.questionable)
    target = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (1.0, 0.0), (0.4, 0.8), cm2)
    assert target.stand[0] >= 2.9 + 0.35 - 1e-9 or abs(target.stand[1]) > 0.85


def test_empty_region_and_bad_reach():
    cm, cells = setup()
    with pytest.raises(NoProbePointError):
        NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(np.zeros((0, 2)), (1.0, 0.0), (0.4, 0.8), cm)
    with pytest.raises(ValueError):
        NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, (1.0, 0.0), (0.8, 0.4), cm)


def test_path_metric_avoids_points_behind_a_wall():
    cost = world()
    # a wall at x = 2.0 .. 2.2 from y = -2 to y = 1.4: the near side is reachable only round it
    cost[40:44, :68] = np.inf
    cm, cells = setup(x0=2.6, x1=3.6, y0=-1.6, y1=1.0, cost=cost)
    robot = (1.0, -1.2)
    euclid = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15)).plan(cells, robot, (0.4, 0.8), cm)
    path = NearestProbePlanner(NearestParams(footprint_radius=0.35, inset=0.15, metric="path")).plan(cells, robot, (0.4, 0.8), cm)
    assert euclid.point != path.point
    assert path.point[1] > euclid.point[1]  # toward the wall's open end


def test_params_validate():
    import pydantic

    with pytest.raises(pydantic.ValidationError):
        NearestParams(spacing=0)
    with pytest.raises(pydantic.ValidationError):
        NearestParams(radius=0.3)
    assert NearestParams().spacing == 0.2 and NearestParams().footprint_radius is None
    # the behaviour passes cells already probing.inset deep: the planner adds none of its own
    assert NearestParams().inset == 0.0


def test_lethal_ground_is_tested_against_the_costmaps_own_inflation():
    """One untraversable cell at (20, 20) of a 0.05 m grid, grown by 0.4 m (the footprint plus
    the planning margin): a stand of radius 0.35 m is fine 0.45 m from it (its centre is outside
    the grown cells, so the disk holds no untraversable cell) and not 0.35 m from it (inside
    them: no path ends there). Growing the grown cells by the disk again would have asked for
    0.75 m. On a costmap grown by nothing the disk itself must clear the cell: 0.30 m is too
    near, 0.40 m is not."""
    from terraprobe.plugins.planners import standable_mask
    from terraprobe.terrain.costmap import Costmap
    from terraprobe.terrain.grid import GridGeometry
    from terraprobe.terrain.traversability import inflate

    raw = np.zeros((60, 40), dtype=bool)
    raw[20, 20] = True
    geo = GridGeometry((0.0, 0.0), RES, raw.shape)
    none = np.zeros_like(raw)
    for inflation in (0.4, 0.0):
        lethal = inflate(raw, inflation / RES)
        cost = np.where(lethal, np.inf, 1.0).astype(np.float32)
        cm = Costmap(geo, cost, lethal, none, none, inflation)
        ok = standable_mask(cm, (0, 60, 0, 40), 0.35)
        if inflation:
            assert ok[29, 20] and not ok[27, 20]  # 0.45 m and 0.35 m from the cell
        else:
            assert ok[28, 20] and not ok[26, 20]  # 0.40 m and 0.30 m
