"""Region ids: stable under growth, oldest id on merges, probe results kept and passed on."""

import numpy as np
import pytest

from terraprobe.terrain import Box, GridGeometry, Regions, TerrainMapper, collapsibility


def make(n=20):
    geo = GridGeometry((0.0, 0.0), 0.1, (n, n))
    layer = np.zeros((n, n), np.int32)
    return Regions(geo, layer, ("plants", "water")), layer


def test_new_grow_merge_keeps_oldest_id():
    regions, layer = make()
    full = Box(0, 20, 0, 20)
    codes = np.zeros((20, 20), np.int8)
    codes[2:5, 2:5] = 1
    regions.update(codes, full)
    codes[10:13, 2:5] = 1
    regions.update(codes, full)
    assert regions.ids() == [1, 2]
    assert regions.info(1).size == 9 and regions.info(2).size == 9
    codes[5:10, 3] = 1  # a bridge joins them: the oldest (1) survives
    changed, _ = regions.update(codes[1:14, 1:6], Box(1, 14, 1, 6))  # only the changed box + rim
    assert regions.ids() == [1] and regions.info(1).size == 9 + 9 + 5
    assert set(np.unique(layer)) == {0, 1}
    assert regions.at(np.array([1.15, 0.35])) == 1  # cell (11, 3)
    assert regions.at(np.array([[0.05, 0.05], [-1.0, 0.0]])).tolist() == [0, 0]
    cells = regions.cells(1)
    assert cells.shape == (23, 2) and np.allclose(cells[0], [0.25, 0.25])  # cell (2, 2) centre


def test_small_gaps_are_bridged_into_one_region():
    # GAP_CELLS = 2: pieces up to 4 cells apart are one cluster (occlusion gaps), 5 apart are two
    from terraprobe.terrain.regions import GAP_CELLS

    assert GAP_CELLS == 2
    regions, layer = make()
    codes = np.zeros((20, 20), np.int8)
    codes[2, 2:4] = 1
    codes[2, 8:10] = 1  # columns 4..7 empty: a 4-cell gap
    codes[2, 15:17] = 1  # columns 10..14 empty: a 5-cell gap
    regions.update(codes, Box(0, 20, 0, 20))
    assert regions.ids() == [1, 2]
    assert regions.info(1).size == 4 and regions.info(2).size == 2
    assert layer[2, 5] == 0  # the bridge itself carries no label


def test_resolve_follows_merges():
    regions, layer = make()
    full = Box(0, 20, 0, 20)
    codes = np.zeros((20, 20), np.int8)
    codes[2:4, 2:4] = 1
    codes[2:4, 12:14] = 1
    regions.update(codes, full)
    codes[2:4, 4:12] = 1
    regions.update(codes, full)
    assert regions.resolve(2) == 1 and regions.resolve(1) == 1
    codes[:] = 0
    regions.update(codes, full)
    assert regions.resolve(2) is None


def test_diagonal_cells_connect_and_classes_stay_apart():
    regions, layer = make()
    codes = np.zeros((20, 20), np.int8)
    codes[1, 1] = codes[2, 2] = 1  # 8-connected
    codes[3, 3] = 2  # water touching plants: its own region
    regions.update(codes, Box(0, 20, 0, 20))
    assert regions.ids() == [1, 2]
    assert regions.info(1).cls == "plants" and regions.info(1).size == 2
    assert regions.info(2).cls == "water"


def test_merge_keeps_higher_collapsibility_and_a_single_probe_result():
    regions, layer = make()
    full = Box(0, 20, 0, 20)
    codes = np.zeros((20, 20), np.int8)
    codes[2:4, 2:4] = 1
    codes[2:4, 12:14] = 1  # 8 cells apart: more than the 2 * GAP_CELLS tolerance
    codes[12:14, 2:4] = 1
    regions.update(codes, full)
    regions.set_probe(1, 0.2, 0.01)
    regions.set_probe(2, 0.9, 0.01)  # 1 and 2 probed; 3 not
    codes[2:4, 4:12] = 1  # join 1 and 2
    regions.update(codes, full)
    assert regions.ids() == [1, 3]
    assert regions.info(1).collapsibility == 0.9  # the higher (safer) result
    assert regions.pop_reseed() == {1}
    codes[4:12, 2] = 1  # join 1 and unprobed 3: the result survives
    regions.update(codes, full)
    assert regions.ids() == [1] and regions.info(1).collapsibility == 0.9


def test_split_and_vanish():
    regions, layer = make()
    full = Box(0, 20, 0, 20)
    codes = np.zeros((20, 20), np.int8)
    codes[2, 2:17] = 1
    regions.update(codes, full)
    regions.set_probe(1, 0.5, 0.01)
    codes[2, 5:10] = 0  # a 5-cell cut, wider than the gap tolerance: 3 cells | 7 cells
    regions.update(codes, full)
    assert regions.ids() == [1, 2]  # the larger part keeps id 1, the other inherits C
    assert regions.info(1).size == 7 and regions.info(2).size == 3
    assert regions.info(2).collapsibility == 0.5
    codes[:] = 0
    regions.update(codes, full)
    assert regions.ids() == []
    with pytest.raises(KeyError):
        regions.info(1)


def test_probed_region_growth_passes_collapsibility(helpers):
    """Mapper level: a probed region that grows passes its C to the new cells."""
    geo = GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05)
    mapper = TerrainMapper(geo)
    labels = np.zeros((60, 80), np.uint8)
    labels[:, 30:50] = 1  # a band of plants in the middle columns
    frame, seg = helpers.down_frame(labels=labels)
    for _ in range(2):
        mapper.integrate(frame, seg)
    (rid,) = mapper.regions.ids()
    size0 = mapper.regions.info(rid).size
    c = collapsibility(11.3, 100.0)
    mapper.apply_probe(rid, c)
    reg = mapper.map["region"] == rid
    np.testing.assert_allclose(mapper.map["collapsibility"][reg], 0.887, rtol=1e-6)
    np.testing.assert_allclose(mapper.map["traversability"][reg], 0.113, rtol=1e-4)  # 1 - C
    labels[:, 10:70] = 1  # the bush turns out wider
    frame, seg = helpers.down_frame(labels=labels)
    for _ in range(3):
        mapper.integrate(frame, seg)
    assert mapper.regions.ids() == [rid]
    info = mapper.regions.info(rid)
    assert info.size > 2 * size0 and info.collapsibility == pytest.approx(0.887)
    reg = mapper.map["region"] == rid
    np.testing.assert_allclose(mapper.map["collapsibility"][reg], 0.887, rtol=1e-6)
    np.testing.assert_allclose(mapper.map["traversability"][reg], 0.113, rtol=1e-4)
    cm = mapper.costmap(0.0)
    assert cm.lethal[reg].all() and not cm.questionable.any()  # T = 0.113 <= 0.2


def test_mapper_merge_keeps_oldest_id_and_higher_c(helpers):
    geo = GridGeometry.from_bounds((-2.0, -2.0, 2.0, 2.0), 0.05)
    mapper = TerrainMapper(geo)
    labels = np.zeros((60, 80), np.uint8)
    labels[:, 5:20] = 1
    labels[:, 60:75] = 1
    frame, seg = helpers.down_frame(labels=labels)
    for _ in range(2):
        mapper.integrate(frame, seg)
    assert mapper.regions.ids() == [1, 2]
    mapper.apply_probe(1, 0.1)
    mapper.apply_probe(2, 0.6)
    labels[:, 5:75] = 1
    frame, seg = helpers.down_frame(labels=labels)
    for _ in range(3):
        mapper.integrate(frame, seg)
    assert mapper.regions.ids() == [1]
    assert mapper.regions.info(1).collapsibility == pytest.approx(0.6)
    reg = mapper.map["region"] == 1
    np.testing.assert_allclose(mapper.map["collapsibility"][reg], 0.6, rtol=1e-6)


def _band_mapper(coverage, spread_confidence=0.9, intermediate=0.5):
    """A 6 m x 1 m strip of 0.05 m cells (120 x 20) whose cells 0..119 along x all carry plants,
    sure of it (fused probability 1): one region, relabelled directly (no camera)."""
    from terraprobe.terrain.config import MapperConfig

    mapper = TerrainMapper(GridGeometry((0.0, 0.0), 0.05, (120, 20)),
                           MapperConfig(probe_coverage=coverage, spread_confidence=spread_confidence,
                                        intermediate_coverage=intermediate))
    mapper.map["semantic/plants"][...] = 1.0
    codes = np.zeros((120, 20), np.int8)
    codes[:60] = 1  # the first 3 m seen so far
    mapper.relabel(codes, Box(0, 120, 0, 20))
    return mapper, codes


def test_a_press_speaks_for_the_cells_within_coverage_of_it():
    mapper, codes = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    mapper.apply_probe(rid, 0.0, at=(0.5, 0.5))  # hard ground, pressed 0.5 m into the strip
    coll = mapper.map["collapsibility"]
    # cell (i, j) has its centre at ((i + .5) .05, (j + .5) .05): within 2 m of (0.5, 0.5) up to
    # i = 49 on the centre line (x = 2.475 m), fewer cells toward the strip's edges
    assert np.isfinite(coll[:40]).all() and np.isnan(coll[50:60]).all()
    assert np.isfinite(coll[49, 9]) and np.isnan(coll[50, 9])
    assert mapper.costmap(0.0).questionable[50:60].all() and not mapper.costmap(0.0).questionable[:40].any()
    # the region grows on to x = 6 m: the new cells lie beyond the press's reach
    codes[60:] = 1
    mapper.relabel(codes, Box(0, 120, 0, 20))
    assert mapper.regions.ids() == [rid] and np.isnan(coll[60:]).all()
    # a second press 1.8 m from the far end reads soft-collapsible ground: C = 0.9 there, the
    # ground near the first press keeps C = 0, and where both reach the worse reading stands
    mapper.apply_probe(rid, 0.9, at=(4.2, 0.5))
    assert coll[5, 9] == 0.0 and coll[110, 9] == pytest.approx(0.9)
    assert coll[47, 9] == pytest.approx(0.9)  # x = 2.375 m: 1.875 m from the first press, 1.825 from the second
    assert mapper.regions.info(rid).collapsibility == pytest.approx(0.9)  # disagreeing presses: the worse
    assert np.isfinite(coll).all()  # every cell of the strip is now within 2 m of a press


def _two_patches_and_a_thread(thread_and_b: bool = True):
    """A 6 m x 2 m grid of 0.05 m cells (120 x 40), every cell sure of plants: patch A (x 0-2 m,
    cells i 0-39), and with ``thread_and_b`` a one-cell thread of stray cells (i 40-53 at j 20,
    x 2.0-2.7 m) joining it to patch B (x 2.7-6 m, i 54-119): one region."""
    from terraprobe.terrain.config import MapperConfig

    mapper = TerrainMapper(GridGeometry((0.0, 0.0), 0.05, (120, 40)), MapperConfig(probe_coverage=2.0))
    mapper.map["semantic/plants"][...] = 1.0
    codes = np.zeros((120, 40), np.int8)
    codes[:40] = 1
    if thread_and_b:
        codes[40:54, 20] = 1
        codes[54:] = 1
    mapper.relabel(codes, Box(0, 120, 0, 40))
    return mapper, codes


@pytest.mark.parametrize("b_seen_first", [True, False])
def test_a_firm_press_does_not_speak_across_a_thin_thread_into_another_patch(b_seen_first):
    """A press reading C = 0 at (1, 1) m, 1 m inside patch A: its 2 m reach spans A and, on the
    centre line, B up to x = 2.975 m (cell 59) and the thread. It speaks for A's cells whose
    7-cell square lies in A (i and j 3-36) and the cells within 7 of them along each axis: all
    of A, corners included, and the thread's first four cells (i 40-43, the specks the cluster
    tolerance joins to A); not for the rest of the thread nor for B, whether B was in the region when it pressed (apply_probe) or joined after
    (the region's growth seeds new cells)."""
    mapper, codes = _two_patches_and_a_thread(thread_and_b=b_seen_first)
    (rid,) = mapper.regions.ids()
    mapper.apply_probe(rid, 0.0, at=(1.0, 1.0))
    if not b_seen_first:
        codes[40:54, 20] = 1
        codes[54:] = 1
        mapper.relabel(codes, Box(0, 120, 0, 40))
        assert mapper.regions.ids() == [rid]
    coll = mapper.map["collapsibility"]
    assert (coll[:40] == 0.0).all()  # all of A: the farthest cell, (39, 39), lies 1.38 m off
    assert (coll[40:44, 20] == 0.0).all() and np.isnan(coll[44:54, 20]).all()  # the thread
    assert np.isnan(coll[54:60, 20]).all()  # B's near edge, within 2 m of the press
    assert mapper.costmap(0.0).questionable[54:60, 20].all()
    # a press on B itself speaks for B
    mapper.apply_probe(rid, 0.0, at=(4.0, 1.0))
    assert (coll[54:100, 20] == 0.0).all()


def test_a_lethal_press_still_speaks_across_the_thread():
    """Believing a lethal reading costs a detour, never a fall: C = 1 at (1, 1) m speaks for
    its whole 2 m reach, B's near edge included."""
    mapper, _ = _two_patches_and_a_thread()
    (rid,) = mapper.regions.ids()
    mapper.apply_probe(rid, 1.0, at=(1.0, 1.0))
    assert mapper.map["collapsibility"][59, 20] == 1.0


def test_without_coverage_a_press_speaks_for_the_whole_region():
    mapper, codes = _band_mapper(None)
    (rid,) = mapper.regions.ids()
    mapper.apply_probe(rid, 0.3, at=(0.5, 0.5))
    codes[60:] = 1
    mapper.relabel(codes, Box(0, 120, 0, 20))
    np.testing.assert_allclose(mapper.map["collapsibility"], 0.3, rtol=1e-6)


def test_a_press_that_finds_lethal_ground_speaks_for_every_cell_no_other_press_covers():
    mapper, codes = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    mapper.apply_probe(rid, 0.0, at=(0.5, 0.5))  # hard near x = 0.5 m
    mapper.apply_probe(rid, 0.95, at=(2.2, 0.5))  # collapsible near x = 2.2 m: 1 - C = 0.05 <= 0.2
    coll = mapper.map["collapsibility"]
    assert coll[2, 9] == 0.0  # x = 0.125 m: 2.08 m from the second press, ground the first one cleared
    assert coll[30, 9] == pytest.approx(0.95)  # within both: the worse stands
    assert coll[59, 0] == pytest.approx(0.95)  # beyond both reaches: the lethal reading, not unknown
    codes[60:] = 1  # the region grows: its new cells, which no press reaches, are lethal too
    mapper.relabel(codes, Box(0, 120, 0, 20))
    assert np.allclose(coll[60:], 0.95)


def test_cells_joining_later_near_a_walkable_press_keep_its_reading_beside_a_lethal_one():
    mapper, codes = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    codes[:, 10:] = 0  # the strip's upper half is not seen yet
    mapper.relabel(codes, Box(0, 120, 0, 20))
    mapper.apply_probe(rid, 0.0, at=(0.5, 0.25))  # hard near x = 0.5 m
    mapper.apply_probe(rid, 1.0, at=(2.8, 0.25))  # a pit near x = 2.8 m (2.3 m from the first)
    codes[:60, 10:] = 1  # the upper half of the first 3 m comes into view
    mapper.relabel(codes, Box(0, 120, 0, 20))
    coll = mapper.map["collapsibility"]
    assert coll[10, 15] == 0.0  # (0.525, 0.775): 0.53 m from the hard press, 2.34 m from the pit
    assert coll[55, 15] == 1.0  # (2.775, 0.775): within the pit press's reach
    assert coll[45, 19] == 1.0  # (2.275, 0.975): 1.92 m from the first press, 0.9 m from the pit: the worse


def test_a_lethal_press_spreads_only_over_cells_sure_of_their_class_joined_to_it():
    """A learned segmenter's halo: cells of the region beyond the press's 2 m whose plant
    probability fused below 0.9 stay questionable, and so do sure cells joined to the pressed
    ground only through them; with ``spread_confidence`` None every cell takes the reading."""
    for confidence, expect_halo in ((0.9, False), (None, True)):
        mapper, codes = _band_mapper(2.0, confidence)
        plants = mapper.map["semantic/plants"]
        plants[70:80] = 0.7  # x 3.5-4.0 m: a band of halo, unsure
        (rid,) = mapper.regions.ids()
        mapper.apply_probe(rid, 1.0, at=(0.5, 0.5))  # a pit at x = 0.5 m: lethal
        codes[60:] = 1
        mapper.relabel(codes, Box(0, 120, 0, 20))  # the region grows on to x = 6 m
        coll = mapper.map["collapsibility"]
        assert coll[50, 9] == 1.0 and coll[65, 9] == 1.0  # beyond 2 m (x = 2.525, 3.275): sure, joined
        assert np.isfinite(coll[75, 9]) == expect_halo  # x = 3.775 m: the halo
        assert np.isfinite(coll[100, 9]) == expect_halo  # x = 5.025 m: sure, but joined only through the halo


def test_an_intermediate_reading_is_doubt_until_a_second_press_agrees():
    """C = 0.5 is neither firm (<= 0.2) nor lethal (>= 0.8). Alone, the press speaks for 0.5 m
    round its point, and as doubt: lethal (C = 1 - lethal_below = 0.8) there, so the robot
    neither stands nor steps on it and presses elsewhere. A second press 1 m along that agrees
    (0.6, within 0.2) confirms both: each speaks for its 2 m, the worse where both reach. Without
    the rule (``intermediate_coverage`` None) the first press speaks for 2 m at once, as read."""
    mapper, codes = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    coll = mapper.map["collapsibility"]
    mapper.apply_probe(rid, 0.5, at=(0.5, 0.5))
    # on the centre line (j = 9, y = 0.475): cell i's centre x = 0.05 i + 0.025 is within
    # 0.5 m of (0.5, 0.5) (dy = 0.025) up to i = 19 (x = 0.975)
    assert coll[19, 9] == pytest.approx(0.8) and np.isnan(coll[20, 9])
    assert np.isnan(coll[30, 9])  # x = 1.525: within 2 m, but the reading is not confirmed
    assert mapper.map["traversability"][10, 9] <= 0.2  # lethal
    mapper.apply_probe(rid, 0.6, at=(1.5, 0.5))  # 1 m along: agrees
    assert coll[19, 9] == pytest.approx(0.6)  # both reach it: the worse
    assert coll[5, 9] == pytest.approx(0.6)  # x = 0.275: 1.23 m from the second, within its 2 m
    assert coll[50, 9] == pytest.approx(0.6)  # x = 2.525: 2.025 m from the first, only the second
    assert np.isfinite(coll[:60]).all()  # the first 3 m: within 2 m of one press or both
    mapper, _ = _band_mapper(2.0, intermediate=None)
    mapper.apply_probe(rid, 0.5, at=(0.5, 0.5))
    assert mapper.map["collapsibility"][30, 9] == pytest.approx(0.5)


def test_doubt_does_not_turn_lethal_the_ground_an_agreeing_confirmed_press_speaks_for():
    """Presses at (0.5, 0.5) and (1.5, 0.5) read 0.5 and 0.6: they agree and lie 0.5 m deep in
    the 1 m strip, so they confirm each other, each for 2 m. A third, at (3.6, 0.5), reads 0.45:
    2.1 m from the nearest, beyond its coverage, so alone it is doubt, lethal (0.8) within
    0.5 m. Where the second press speaks (x up to 3.5 m on the centre line) the ground keeps
    its 0.6: the doubt agrees with it, the same ground measured again (the robot stood there to
    press, and the doubt would have turned its stand lethal under it); beyond, 0.8."""
    mapper, codes = _band_mapper(2.0)
    codes[60:] = 1
    mapper.relabel(codes, Box(0, 120, 0, 20))
    (rid,) = mapper.regions.ids()
    coll = mapper.map["collapsibility"]
    mapper.apply_probe(rid, 0.5, at=(0.5, 0.5))
    mapper.apply_probe(rid, 0.6, at=(1.5, 0.5))
    assert coll[30, 9] == pytest.approx(0.6)  # (1.525, 0.475): both reach it, the worse
    mapper.apply_probe(rid, 0.45, at=(3.6, 0.5))
    assert coll[66, 9] == pytest.approx(0.6)  # (3.325, 0.475): 1.83 m from the second, 0.28 from the third
    assert coll[76, 9] == pytest.approx(0.8)  # (3.825, 0.475): 2.33 m from the second, 0.23 from the third
    assert np.isnan(coll[84, 9])  # (4.225, 0.475): 0.63 m from the third, beyond every reach


def test_agreeing_presses_at_the_edge_confirm_nothing_until_one_lies_deep():
    """Two presses 0.15 m inside the strip's edge (cell j = 2: its centre 3 cells from the
    outside cell j = -1) read 0.5 and 0.55: they agree, but both lie shallower than
    ``confirm_depth`` (0.25 m), where a pit's rim reads half the force: doubt, each for its 0.5 m.
    The next press must lie 0.25 m deep (cells j = 4..15 and i = 4..55 of the 1 m x 3 m region);
    one there that agrees (0.6, at 0.5 m depth) confirms all three."""
    mapper, codes = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    coll = mapper.map["collapsibility"]
    mapper.apply_probe(rid, 0.5, at=(0.5, 0.1))
    mapper.apply_probe(rid, 0.55, at=(1.5, 0.1))
    # (2.025, 0.475): 0.645 m from the second press, beyond its 0.5 m: not confirmed, unknown
    assert np.isnan(coll[40, 9])
    assert coll[20, 2] == pytest.approx(0.8)  # (1.025, 0.125): 0.475 m from both, doubt: lethal
    assert mapper.needs_deep_press(rid)
    ij = mapper.probe_candidates(rid)
    assert len(ij) and (ij[:, 1] >= 4).all() and (ij[:, 1] <= 15).all()
    assert (ij[:, 0] >= 4).all() and (ij[:, 0] <= 55).all()
    assert not np.isfinite(coll[ij[:, 0], ij[:, 1]]).any()
    mapper.apply_probe(rid, 0.6, at=(2.0, 0.5))  # 1.55 m from the first, 0.64 from the second
    assert not mapper.needs_deep_press(rid)
    assert coll[40, 9] == pytest.approx(0.6) and coll[20, 2] == pytest.approx(0.6)
    assert coll[0, 0] == pytest.approx(0.55)  # (0.025, 0.025): 2.03 m from the deep press, beyond its 2 m
    # without the depth rule the two edge presses confirm each other at once
    from terraprobe.terrain.config import MapperConfig

    mapper = TerrainMapper(mapper.geometry, MapperConfig(confirm_depth=None))
    mapper.map["semantic/plants"][...] = 1.0
    mapper.relabel(codes, Box(0, 120, 0, 20))
    mapper.apply_probe(rid, 0.5, at=(0.5, 0.1))
    mapper.apply_probe(rid, 0.55, at=(1.5, 0.1))
    assert mapper.map["collapsibility"][40, 9] == pytest.approx(0.55) and not mapper.needs_deep_press(rid)


def test_in_a_region_thinner_than_confirm_depth_its_deepest_cells_confirm():
    """A 0.3 m wide strip (cells j = 0..5) is at most 3 cells (0.15 m) deep: a press in its
    deepest cells (j = 2, 3, which are also the only ones ``probe_inset`` deep) is as deep as the
    region goes, so it needs no deeper one, and an agreeing press confirms it."""
    mapper, codes = _band_mapper(2.0)
    codes[:, 6:] = 0
    mapper.relabel(codes, Box(0, 120, 0, 20))
    (rid,) = mapper.regions.ids()
    mapper.apply_probe(rid, 0.5, at=(0.5, 0.125))
    assert not mapper.needs_deep_press(rid)
    assert np.isnan(mapper.map["collapsibility"][40, 3])  # (2.025, 0.175): not confirmed yet
    ij = mapper.probe_candidates(rid)
    assert len(ij) and set(ij[:, 1]) == {2, 3}
    mapper.apply_probe(rid, 0.55, at=(1.5, 0.175))
    assert mapper.map["collapsibility"][40, 3] == pytest.approx(0.55) and not mapper.needs_deep_press(rid)


def test_probe_candidates_lie_probe_inset_deep():
    """Before any press, the candidates are the cells at least ``probe_inset`` (0.15 m: 3 cells
    from their centre to the nearest outside cell's) inside the region: j = 2..17 across the 1 m
    strip, i = 2..57 along its 3 m."""
    mapper, _ = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    ij = mapper.probe_candidates(rid)
    assert ij[:, 1].min() == 2 and ij[:, 1].max() == 17 and ij[:, 0].min() == 2 and ij[:, 0].max() == 57
    assert len(ij) == 56 * 16


def test_a_firm_press_confirms_no_intermediate_one():
    mapper, codes = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    coll = mapper.map["collapsibility"]
    mapper.apply_probe(rid, 0.5, at=(0.5, 0.5))  # a pit's rim reads half
    mapper.apply_probe(rid, 0.05, at=(1.5, 0.5))  # firm: its own 2 m at once, and 0.45 apart
    assert coll[21, 9] == pytest.approx(0.05)  # x = 1.075: 0.575 m from the first, beyond its 0.5
    assert coll[15, 9] == pytest.approx(0.8)  # x = 0.775: the doubt stands (the worse)
    assert coll[30, 9] == pytest.approx(0.05)


def test_a_firm_press_at_the_rim_is_doubt_until_a_deep_press_agrees():
    """C = 0 pressed in the strip's edge cell (j = 0: its centre 0.05 m from the outside cell
    j = -1's, shallower than ``probe_inset`` 0.15 m), where the tip may rest on the hard rim of a
    pit: lethal (1 - ``lethal_below`` = 0.8) within ``intermediate_coverage`` 0.5 m, nothing
    beyond, and the next press must lie ``confirm_depth`` (0.25 m) deep. A firm press there
    (C = 0.05, 0.475 m from the first, within ``PROBES_AGREE``) confirms it: both speak their
    2 m, and where both reach the worse, 0.05, stands."""
    mapper, codes = _band_mapper(2.0)
    (rid,) = mapper.regions.ids()
    coll = mapper.map["collapsibility"]
    mapper.apply_probe(rid, 0.0, at=(1.5, 0.025))
    assert coll[30, 0] == pytest.approx(0.8)  # (1.525, 0.025): 0.025 m from the press
    assert np.isnan(coll[30, 12])  # (1.525, 0.625): 0.6 m from it, beyond 0.5
    assert mapper.needs_deep_press(rid)
    ij = mapper.probe_candidates(rid)
    assert len(ij) and (ij[:, 1] >= 4).all() and (ij[:, 1] <= 15).all()
    mapper.apply_probe(rid, 0.05, at=(1.5, 0.5))
    assert not mapper.needs_deep_press(rid)
    assert coll[30, 0] == pytest.approx(0.05) and coll[30, 12] == pytest.approx(0.05)
    # without the depth rule a firm press speaks for its 2 m at once, wherever it lies
    from terraprobe.terrain.config import MapperConfig

    mapper = TerrainMapper(mapper.geometry, MapperConfig(confirm_depth=None))
    mapper.map["semantic/plants"][...] = 1.0
    mapper.relabel(codes, Box(0, 120, 0, 20))
    mapper.apply_probe(rid, 0.0, at=(1.5, 0.025))
    assert mapper.map["collapsibility"][30, 12] == 0.0 and not mapper.needs_deep_press(rid)

