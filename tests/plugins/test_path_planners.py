"""Path planners on hand-made maps: optimal costs worked out by hand, typed errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.errors import GoalBlockedError, NoPathError, StartBlockedError
from terraprobe.plugins.planners import AStarPlanner, DijkstraPlanner, GridPlannerParams
from terraprobe.plugins.planners import grid_graph as gg
from terraprobe.plugins.planners.simplify import segment_cost

from .helpers import centre, make_costmap

PLANNERS = [DijkstraPlanner, AStarPlanner]
S2 = math.sqrt(2.0)


def cells_of(costmap, path):
    return costmap.geometry.world_to_cell(path.points)


@pytest.mark.parametrize("planner", PLANNERS)
def test_uniform_diagonal(planner):
    cm = make_costmap(np.ones((5, 5)), resolution=0.1)
    path = planner().plan(cm, centre(cm, 0, 0), centre(cm, 4, 4))
    assert path.cost == pytest.approx(4 * S2 * 0.1, abs=1e-12)
    assert np.allclose(path.points[0], centre(cm, 0, 0)) and np.allclose(path.points[-1], centre(cm, 4, 4))
    assert len(path.points) == 5


@pytest.mark.parametrize("planner", PLANNERS)
def test_uniform_cost_scales(planner):
    cm = make_costmap(np.full((4, 7), 3.0), resolution=0.05)
    path = planner().plan(cm, centre(cm, 0, 0), centre(cm, 0, 6))
    assert path.cost == pytest.approx(6 * 0.05 * 3.0)


@pytest.mark.parametrize("planner", PLANNERS)
def test_wall_with_gap(planner):
    # 7 x 7, wall along i = 3 except the gap at j = 6; from (0, 0) to (6, 0).
    cost = np.ones((7, 7))
    cost[3, :6] = np.inf
    cm = make_costmap(cost, resolution=1.0)
    path = planner().plan(cm, centre(cm, 0, 0), centre(cm, 6, 0))
    # by hand: (0,0) -> (2,4) is 2 diagonals + 2 straight, then (2,5) diag... the optimum is
    # (0,0)->(2,5): 2 diag + 3 straight; (2,5)->(3,6)->(4,5): 2 diag; (4,5)->(6,0): 2 diag + 3 straight
    expected = 2 * (2 * S2 + 3) + 2 * S2
    assert path.cost == pytest.approx(expected)
    ij = cells_of(cm, path)
    assert np.all(np.isfinite(cost[ij[:, 0], ij[:, 1]]))
    assert [3, 6] in ij.tolist()


@pytest.mark.parametrize("planner", PLANNERS)
def test_expensive_band_detour_vs_crossing(planner):
    # crossing a 1-cell band of cost 10 costs 1*(1+10)/2*2 = 11 extra-ish; going round is cheaper
    cost = np.ones((3, 9))
    cost[:, 4] = 10.0
    cm = make_costmap(cost, resolution=1.0)
    path = planner().plan(cm, centre(cm, 1, 0), centre(cm, 1, 8))
    # must cross the band (it spans all rows): 6 unit steps + 2 steps into/out of the band
    assert path.cost == pytest.approx(6 * 1.0 + 2 * (1 + 10) / 2)


@pytest.mark.parametrize("planner", PLANNERS)
def test_never_through_lethal_and_walled_in(planner):
    cost = np.ones((9, 9))
    cost[2:7, 2] = cost[2:7, 6] = cost[2, 2:7] = cost[6, 2:7] = np.inf  # a closed box around (4, 4)
    cm = make_costmap(cost)
    with pytest.raises(NoPathError, match="no path"):
        planner().plan(cm, centre(cm, 0, 0), centre(cm, 4, 4))
    with pytest.raises(NoPathError):
        planner().plan(cm, centre(cm, 4, 4), centre(cm, 8, 8))


@pytest.mark.parametrize("planner", PLANNERS)
def test_start_goal_blocked_and_outside(planner):
    cost = np.ones((5, 5))
    cost[2, 2] = np.inf
    cm = make_costmap(cost)
    p = planner()
    with pytest.raises(StartBlockedError, match="lethal"):
        p.plan(cm, centre(cm, 2, 2), centre(cm, 0, 0))
    with pytest.raises(GoalBlockedError, match="lethal"):
        p.plan(cm, centre(cm, 0, 0), centre(cm, 2, 2))
    with pytest.raises(StartBlockedError, match="outside the map"):
        p.plan(cm, (-1.0, 0.2), centre(cm, 0, 0))
    with pytest.raises(GoalBlockedError, match="outside the map"):
        p.plan(cm, centre(cm, 0, 0), (0.2, 9.0))
    # the typed errors are NoPathErrors too
    assert issubclass(StartBlockedError, NoPathError) and issubclass(GoalBlockedError, NoPathError)


@pytest.mark.parametrize("planner", PLANNERS)
def test_start_equals_goal(planner):
    cm = make_costmap(np.ones((3, 3)))
    path = planner().plan(cm, centre(cm, 1, 1), (0.14, 0.16))
    assert path.cost == 0.0 and len(path.points) == 1


def test_allow_unknown_false_blocks_unknown():
    cost = np.ones((3, 5))
    unknown = np.zeros((3, 5), bool)
    unknown[:, 2] = True
    cm = make_costmap(cost, unknown=unknown)
    DijkstraPlanner().plan(cm, centre(cm, 1, 0), centre(cm, 1, 4))
    with pytest.raises(NoPathError):
        DijkstraPlanner(GridPlannerParams(allow_unknown=False)).plan(cm, centre(cm, 1, 0), centre(cm, 1, 4))
    with pytest.raises(GoalBlockedError, match="unknown"):
        AStarPlanner(GridPlannerParams(allow_unknown=False)).plan(cm, centre(cm, 1, 0), centre(cm, 1, 2))


def test_allow_questionable_false_routes_around():
    cost = np.ones((5, 5))
    q = np.zeros((5, 5), bool)
    q[1:4, 2] = True
    cm = make_costmap(cost, questionable=q, resolution=1.0)
    direct = DijkstraPlanner().plan(cm, centre(cm, 2, 0), centre(cm, 2, 4))
    around = DijkstraPlanner(GridPlannerParams(allow_questionable=False)).plan(cm, centre(cm, 2, 0), centre(cm, 2, 4))
    assert direct.cost == pytest.approx(4.0)
    assert around.cost == pytest.approx(4 * S2)  # (2,0)->(1,1)->(0,2)->(1,3)->(2,4), or via row 4
    ij = cells_of(cm, around)
    assert not q[ij[:, 0], ij[:, 1]].any()


def test_astar_expands_fewer_nodes_same_cost():
    rng = np.random.default_rng(3)
    cost = 1.0 + rng.random((120, 120)) * 0.5
    cost[rng.random(cost.shape) < 0.1] = np.inf
    cost[0, 0] = cost[100, 90] = 1.0
    cm = make_costmap(cost, resolution=0.05)
    d = DijkstraPlanner().plan(cm, centre(cm, 0, 0), centre(cm, 100, 90))
    a = AStarPlanner().plan(cm, centre(cm, 0, 0), centre(cm, 100, 90))
    assert a.cost == pytest.approx(d.cost, abs=1e-6)
    assert a.meta["expanded"] < d.meta["expanded"]


def test_coarse_bound_is_a_real_path_and_keeps_optimum():
    rng = np.random.default_rng(5)
    cost = 1.0 + rng.random((300, 300))
    cost[100:104, :250] = np.inf
    cost[200:204, 50:] = np.inf
    cm = make_costmap(cost, resolution=0.05)
    s, g = centre(cm, 5, 5), centre(cm, 290, 280)
    full = DijkstraPlanner(GridPlannerParams(coarse_factor=0)).plan(cm, s, g)
    for planner in (DijkstraPlanner(), AStarPlanner()):
        p = planner.plan(cm, s, g)
        assert p.cost == pytest.approx(full.cost, abs=1e-6)
        assert p.meta["upper_bound"] >= p.cost - 1e-9
    bound = gg.coarse_upper_bound(cost, (5, 5), (290, 280), 0.05, 5)
    assert math.isfinite(bound) and bound >= full.cost - 1e-9


def test_weight_cache_updates_changed_box():
    cost = np.ones((60, 60))
    cm = make_costmap(cost)
    p = DijkstraPlanner()
    first = p.plan(cm, centre(cm, 0, 0), centre(cm, 59, 59))
    cost2 = cost.copy()
    cost2[10:50, 10:50] = np.inf  # a block on the diagonal
    cm2 = make_costmap(cost2)
    cached = p.plan(cm2, centre(cm2, 0, 0), centre(cm2, 59, 59))
    fresh = DijkstraPlanner(GridPlannerParams(cache=False)).plan(cm2, centre(cm2, 0, 0), centre(cm2, 59, 59))
    assert cached.cost == pytest.approx(fresh.cost)
    assert cached.cost > first.cost
    again = p.plan(cm, centre(cm, 0, 0), centre(cm, 59, 59))
    assert again.cost == pytest.approx(first.cost)


@pytest.mark.parametrize("planner", PLANNERS)
def test_simplify_is_collision_free_and_no_dearer(planner):
    cost = np.ones((40, 40))
    cost[10:30, 15:18] = np.inf
    cost[:, 30] = 2.0
    cm = make_costmap(cost)
    raw = planner().plan(cm, centre(cm, 2, 2), centre(cm, 37, 35))
    smooth = planner(GridPlannerParams(simplify=True)).plan(cm, centre(cm, 2, 2), centre(cm, 37, 35))
    assert len(smooth.points) < len(raw.points)
    assert smooth.cost <= raw.cost + 1e-9
    assert np.allclose(smooth.points[0], raw.points[0]) and np.allclose(smooth.points[-1], raw.points[-1])
    total = sum(segment_cost(cost, cm.geometry, a, b) for a, b in zip(smooth.points[:-1], smooth.points[1:]))
    assert math.isfinite(total) and total == pytest.approx(smooth.cost)


def test_segment_cost_by_hand():
    cost = np.ones((4, 4))
    cost[1, :] = 3.0
    cm = make_costmap(cost, resolution=1.0)
    # from the centre of (0, 0) to the centre of (2, 0): 0.5 in cell 0, 1 in cell 1, 0.5 in cell 2
    assert segment_cost(cost, cm.geometry, (0.5, 0.5), (2.5, 0.5)) == pytest.approx(0.5 + 3 + 0.5)
    cost[1, 1] = np.inf
    assert segment_cost(cost, cm.geometry, (0.5, 0.5), (2.5, 2.5)) == math.inf


def test_graph_structure_is_cached_and_read_only():
    a = gg.graph_structure((7, 5))
    b = gg.graph_structure((7, 5))
    assert a[0] is b[0]
    with pytest.raises(ValueError):
        a[0][0] = 1


def test_registered_through_the_hook():
    from terraprobe.plugin_manager import load_registry

    reg = load_registry(autoload=False)
    assert reg.get("path_planner", "dijkstra").factory is DijkstraPlanner
    assert reg.get("path_planner", "astar").factory is AStarPlanner
    assert reg.get("path_planner", "dijkstra").distribution == "terraprobe"
    params = DijkstraPlanner.Params.model_validate({"simplify": True})
    planner = reg.get("path_planner", "dijkstra").factory(params, None)
    assert planner.params.simplify
    import pydantic

    with pytest.raises(pydantic.ValidationError):
        DijkstraPlanner.Params.model_validate({"simplfy": True})
