"""Property tests of the path planners over random maps (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from terraprobe.errors import NoPathError
from terraprobe.plugins.planners import AStarPlanner, DijkstraPlanner, GridPlannerParams
from terraprobe.plugins.planners import grid_graph as gg

from .helpers import centre, make_costmap


@st.composite
def maps(draw):
    nx = draw(st.integers(2, 24))
    ny = draw(st.integers(2, 24))
    seed = draw(st.integers(0, 2**32 - 1))
    density = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    rng = np.random.default_rng(seed)
    cost = (1.0 + rng.random((nx, ny)) * draw(st.sampled_from([0.0, 1.0, 5.0]))).astype(np.float32)
    cost[rng.random((nx, ny)) < density] = np.inf
    cells = np.argwhere(np.isfinite(cost))
    if len(cells) == 0:
        cost[0, 0] = 1.0
        cells = np.array([[0, 0]])
    s = tuple(cells[rng.integers(len(cells))])
    g = tuple(cells[rng.integers(len(cells))])
    return cost, s, g


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(maps(), st.booleans())
def test_planners_agree_and_are_valid(case, simplify):
    cost, s, g = case
    cm = make_costmap(cost, resolution=0.05)
    labels, _ = ndimage.label(np.isfinite(cost), structure=np.ones((3, 3), bool))
    connected = labels[s] == labels[g]
    results = {}
    for planner in (DijkstraPlanner(), AStarPlanner(), AStarPlanner(GridPlannerParams(coarse_factor=0))):
        if not connected:
            with pytest.raises(NoPathError):
                planner.plan(cm, centre(cm, *s), centre(cm, *g))
            continue
        path = planner.plan(cm, centre(cm, *s), centre(cm, *g))
        ij = cm.geometry.world_to_cell(path.points)
        assert tuple(ij[0]) == s and tuple(ij[-1]) == g
        assert np.all(np.isfinite(cost[ij[:, 0], ij[:, 1]]))
        assert np.all(np.abs(np.diff(ij, axis=0)).max(axis=1, initial=1) == 1)  # 8-connected steps
        assert path.cost == pytest.approx(gg.cells_cost(cost, ij, 0.05), abs=1e-9)
        results[type(planner).__name__ + str(planner.params.coarse_factor)] = path.cost
    if connected:
        costs = list(results.values())
        assert max(costs) - min(costs) <= 1e-6
    if connected and simplify:
        smooth = DijkstraPlanner(GridPlannerParams(simplify=True)).plan(cm, centre(cm, *s), centre(cm, *g))
        assert smooth.cost <= costs[0] + 1e-9
