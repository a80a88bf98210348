"""Paper Algorithm 1 (each branch, precedence, clipping) and the costmap."""

import numpy as np
import pytest

from terraprobe.terrain import (
    UNKNOWN_COST,
    GridGeometry,
    costmap_from_traversability,
    geometric_traversability,
    hierarchical_traversability,
    inflate,
)

NAN = np.nan
W = dict(w_roughness=0.5, critical_roughness=0.1, w_slope=0.5, critical_slope=0.5)


def test_geometric_branch_by_hand():
    # 1 - (0.5 * 0.02 / 0.1 + 0.5 * 0.2 / 0.5) = 1 - (0.1 + 0.2) = 0.7
    assert geometric_traversability(0.02, 0.2, **W) == pytest.approx(0.7)
    # flat and smooth: 1 ; G1 = c1 and G2 = c2: 1 - (0.5 + 0.5) = 0
    assert geometric_traversability(0.0, 0.0, **W) == 1.0
    assert geometric_traversability(0.1, 0.5, **W) == pytest.approx(0.0)


def test_geometric_branch_clips():
    # 1 - (0.5 * 0.3 / 0.1 + 0.5 * 1.0 / 0.5) = 1 - 2.5 = -1.5 -> 0 ; negative inputs cannot exceed 1
    assert geometric_traversability(0.3, 1.0, **W) == 0.0
    assert geometric_traversability(-0.1, 0.0, **W) == 1.0
    assert np.isnan(geometric_traversability(NAN, 0.1, **W))


def test_precedence_collapsibility_over_semantics_over_geometry():
    c = np.array([0.887, NAN, NAN, NAN, 0.0])
    s = np.array([0.8, 0.3, NAN, NAN, 0.3])
    g = np.array([1.0, 1.0, 0.7, NAN, 0.1])
    cv, sv, gv = np.full(5, 0.01), np.full(5, 0.05), np.full(5, 0.002)
    t, v = hierarchical_traversability(c, s, g, cv, sv, gv)
    # cell 0: C known -> 1 - 0.887 = 0.113 ; cell 1: class known (water) -> 0.3 ; cell 2: geometry 0.7
    # cell 3: nothing known -> NaN ; cell 4: C = 0 (hard, probed) -> 1, whatever vision said
    np.testing.assert_allclose(t, [0.113, 0.3, 0.7, NAN, 1.0], rtol=1e-6)
    np.testing.assert_allclose(v, [0.01, 0.05, 0.002, NAN, 0.01], rtol=1e-6)


def test_semantic_branch_needs_no_geometry():
    t, _ = hierarchical_traversability(np.array([NAN]), np.array([0.8]), np.array([NAN]))
    assert t[0] == pytest.approx(0.8)


def test_inflate_disk():
    lethal = np.zeros((11, 11), bool)
    lethal[5, 5] = True
    out = inflate(lethal, 2.0)
    # cells within 2 cells (centre to centre) of (5, 5): 1 + 4 + 4 (axis, d = 1, 2) + 4 (d = sqrt 2) = 13
    assert out.sum() == 13 and out[5, 7] and out[6, 6] and not out[7, 7]
    assert inflate(np.zeros((3, 3), bool), 3.0).sum() == 0


def test_costmap_masks_and_costs():
    geo = GridGeometry((0.0, 0.0), 0.1, (10, 10))
    t = np.full((10, 10), 1.0, np.float32)
    t[0, :] = NAN  # unobserved row
    t[5, 5] = 0.1  # lethal (<= 0.2)
    t[8, 8] = 0.5
    region = np.zeros((10, 10), np.int32)
    region[2, 2:4] = 1  # an unprobed region
    region[3, 2] = 2  # a probed one
    cm = costmap_from_traversability(geo, t, footprint_radius_m=0.1, lethal_below=0.2, region=region,
                                     probed=region == 2)  # per cell: a press spoke for region 2's
    assert cm.unknown[0].all() and cm.cost[0, 0] == UNKNOWN_COST
    assert np.isinf(cm.cost[5, 5]) and np.isinf(cm.cost[5, 6]) and np.isinf(cm.cost[4, 5])  # radius 1 cell
    assert np.isfinite(cm.cost[6, 6])  # sqrt(2) cells away > 1
    assert cm.cost[8, 8] == pytest.approx(1.0 + 4.0 * 0.5)  # cost_from_traversability
    assert cm.cost[1, 1] == pytest.approx(1.0)
    assert cm.questionable.sum() == 2 and not cm.questionable[3, 2]
    assert cm.is_lethal(np.array([[-1.0, 0.5]]))[0]  # outside the map: does not exist


def test_room_to_turn_costs_more_out_to_the_swept_radius_of_a_wall():
    """One wall cell (a step the legs cannot take) at (5, 5) of 0.1 m cells, lethal, a footprint
    of 0.1 m (1 cell) and room of 0.25 m (2.5 cells): the cells 1 < d <= 2.5 cells from it (d =
    sqrt 2, 2, sqrt 5) pay ROOM_COST (2) on top of clear ground's 1; d = sqrt 8 and beyond do
    not; lethal stays lethal. A lethal cell that is no wall (a press read it collapsible) gets
    no band. The mapper's incremental costmap with the same room equals the whole-map one."""
    from terraprobe.terrain import TerrainMapper
    from terraprobe.terrain.traversability import ROOM_COST

    assert ROOM_COST == 2.0
    geo = GridGeometry((0.0, 0.0), 0.1, (11, 11))
    t = np.full((11, 11), 1.0, np.float32)
    t[5, 5] = 0.0
    walls = np.zeros((11, 11), bool)
    walls[5, 5] = True
    cm = costmap_from_traversability(geo, t, footprint_radius_m=0.1, room_m=0.25, walls=walls)
    assert np.isinf(cm.cost[5, 6]) and cm.lethal[5, 6]
    for i, j in ((6, 6), (5, 7), (6, 7)):
        assert cm.cost[i, j] == pytest.approx(3.0), (i, j)
    assert cm.cost[7, 7] == pytest.approx(1.0) and cm.cost[5, 8] == pytest.approx(1.0)
    assert (cm.cost == 3.0).sum() == 4 + 4 + 8  # d = sqrt 2, 2, sqrt 5
    collapsible = costmap_from_traversability(geo, t, footprint_radius_m=0.1, room_m=0.25, walls=np.zeros_like(walls))
    assert (collapsible.cost[np.isfinite(collapsible.cost)] == 1.0).all()
    mapper = TerrainMapper(geo)  # critical_step 0.045 m: a 0.3 m step is a wall
    mapper.map["traversability"][...] = t
    mapper.map["step"][...] = 0.0
    mapper.map["step"][5, 5] = 0.3
    mapper.map["observed"][...] = True
    np.testing.assert_array_equal(mapper.walls(), walls)
    np.testing.assert_array_equal(mapper.costmap(0.1, 0.25).cost, cm.cost)
