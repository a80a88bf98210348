"""MissionServices' footprint safety (DESIGN section 3) on hand-made maps.

A 2 m x 2 m map of 0.05 m cells, footprint radius 0.3 m (6 cells): a footprint centred on the
middle of cell (20, 20) covers the cells within 6 of it. Every expected answer below follows from
that geometry and the rules: unseen (unless a single-cell gap), lethal, avoided, unprobed.
"""

from __future__ import annotations

import numpy as np
import py_trees
import pytest

from terraprobe.rig import Footprint
from terraprobe.safety import AVOIDED, LETHAL, RELIEF, UNPROBED, UNSEEN
from terraprobe.services import MissionServices
from terraprobe.terrain.box import Box
from terraprobe.testing import FakeRig, make_mission, make_services

RES = 0.05


def standing_rig(footprint: Footprint = Footprint(0.3, 0.65, 0.32)) -> FakeRig:
    """The robot standing at (1.9, 1.9), never stepped: where it stands only matters for the
    ground the services count as stood on at the start, which the services below forget."""
    return FakeRig((1.9, 1.9, 0.0), footprint=footprint)


def centre(i: int, j: int) -> np.ndarray:
    return np.array([(i + 0.5) * RES, (j + 0.5) * RES])


def _seen_flat_services(rig=None, **mission_keys) -> MissionServices:
    """Services over the 2 m x 2 m map, every cell observed and traversable, none stood on."""
    mission = make_mission((0.0, 0.0, 2.0, 2.0), goal=(1.5, 1.5), **mission_keys)
    return make_services(rig=rig or standing_rig(), mission=mission, seen=True)


@pytest.fixture()
def services() -> MissionServices:
    return _seen_flat_services()


def test_the_footprint_is_the_rigs():
    """The rig owns the footprint: a lethal cell 0.4 m ahead of the base centre, i.e. 8 cells
    from cell 20 to cell 28 (centres 1.025 m and 1.425 m), is outside a 0.3 m disk and inside a
    0.45 m one, and the costmap inflates by the rig's radius plus the planning margin."""
    wide = standing_rig(Footprint(0.45, 0.9, 0.5))
    for rig, radius, blocked in ((standing_rig(), 0.3, False), (wide, 0.45, True)):
        s = _seen_flat_services(rig=rig)
        assert s.footprint_radius == radius
        s.mapper.map["traversability"][28, 20] = 0.1
        s.maps.invalidate()
        assert (s.safety.footprint_problem(centre(20, 20)) == "lethal ground") is blocked
        # inflated by radius + 0.1 m, 0.4 or 0.55 m: cell 19 lies 9 cells (0.45 m) from it
        assert bool(s.maps.costmap().lethal[19, 20]) is blocked


def test_observed_traversable_ground_is_safe(services):
    assert services.safety.footprint_problem(centre(20, 20)) is None
    assert services.safety.path_problem(np.array([centre(10, 10), centre(20, 20), centre(30, 30)])) is None
    assert not services.safety.safety_layer().any()


def test_single_cell_gap_is_tolerated_two_cells_are_not(services):
    services.mapper.observed[20, 20] = False
    services.maps.invalidate()
    assert services.safety.safety_layer()[20, 20] == 0  # four seen neighbours: an isolated gap
    assert services.safety.footprint_problem(centre(20, 20)) is None
    services.mapper.observed[20, 21] = False
    services.maps.invalidate()
    assert services.safety.safety_layer()[20, 20] == UNSEEN
    assert services.safety.footprint_problem(centre(20, 20)) == "unobserved ground"


def test_stood_on_counts_as_seen(services):
    services.mapper.observed[18:23, 18:23] = False
    services.maps.invalidate()
    assert services.safety.footprint_problem(centre(20, 20)) == "unobserved ground"
    services.maps.stood_on[18:23, 18:23] = True
    services.maps.invalidate()
    assert services.safety.footprint_problem(centre(20, 20)) is None


def test_blocked_by_unseen_ground_the_services_say_where_it_lies(services):
    """``unseen_at``: the centre of the unseen cells under the blocked footprint, the ground a
    recovery turns the camera to (not the footprint's centre)."""
    services.mapper.observed[24:26, 20:22] = False  # cells 4-5 ahead, 0-1 aside: inside the disk
    services.maps.invalidate()
    services.safety.note_unseen(centre(20, 20))
    # the four cells average to index (24.5, 20.5), whose centre is (24.5 + 0.5) * 0.05 = 1.25 m
    # and (20.5 + 0.5) * 0.05 = 1.05 m
    np.testing.assert_allclose(services.safety.unseen_at, [1.25, 1.05])
    services.safety.note_unseen(centre(10, 10))  # nothing unseen under this one: its own centre
    np.testing.assert_allclose(services.safety.unseen_at, centre(10, 10))


def test_ground_stood_on_is_safe_whatever_the_map_reads_there_now(services):
    services.mapper.map["traversability"][25, 20] = 0.1  # lethal, inside the footprint at (20, 20)
    services.maps.invalidate()
    assert services.safety.footprint_problem(centre(20, 20)) == "lethal ground"
    services.maps.stood_on[25, 20] = True  # the legs carried the robot over it
    services.maps.invalidate()
    assert services.safety.safety_layer()[25, 20] == 0
    assert services.safety.footprint_problem(centre(20, 20)) is None


def test_lethal_cell_inside_and_just_outside_the_footprint(services):
    services.mapper.map["traversability"][25, 20] = 0.1  # 5 cells = 0.25 m away: inside
    services.maps.invalidate()
    # lethal to the feet, and relief for the body: lethal by its geometry, not by a region or a press
    assert services.safety.safety_layer()[25, 20] == LETHAL | RELIEF
    assert services.safety.footprint_problem(centre(20, 20)) == "lethal ground"
    assert services.safety.footprint_problem(centre(18, 20)) is None  # 7 cells = 0.35 m: outside
    # the first of several footprint centres that touches it
    found = services.safety.path_problem(np.array([centre(10, 20), centre(15, 20), centre(21, 20), centre(25, 20)]))
    assert found == (2, "lethal ground")


def test_lethal_under_each_footprint(services):
    services.mapper.map["traversability"][25, 20] = 0.1
    services.mapper.observed[5:8, 5:8] = False  # unseen is not lethal
    services.maps.invalidate()
    found = services.safety.lethal_under(np.array([centre(20, 20), centre(18, 20), centre(6, 6)]))
    assert found.tolist() == [True, False, False]  # 5 cells (inside), 7 cells (outside), unseen only


def test_unseen_is_named_before_lethal(services):
    services.mapper.map["traversability"][22, 20] = 0.0
    services.mapper.observed[18, 20] = services.mapper.observed[18, 21] = False
    services.maps.invalidate()
    assert services.safety.footprint_problem(centre(20, 20)) == "unobserved ground"


def _plant_region(services) -> int:
    codes = np.zeros(services.mapper.map.geometry.shape, dtype=np.int32)
    codes[24:30, 18:23] = 1  # plants (the first questionable class)
    services.mapper.regions.update(codes, Box(0, codes.shape[0], 0, codes.shape[1]))
    services.maps.invalidate()
    (rid,) = services.mapper.regions.ids()
    return rid


def test_unprobed_region_probed_region_and_trusting_vision(services):
    rid = _plant_region(services)
    assert services.safety.safety_layer()[25, 20] == UNPROBED
    assert services.safety.footprint_problem(centre(20, 20)) == f"questionable region {rid} not probed"
    assert services.safety.footprint_problem(centre(17, 20)) is None  # 7 cells from the region's edge
    services.safety.policy.allow_questionable = True
    assert services.safety.footprint_problem(centre(20, 20)) is None
    services.safety.policy.allow_questionable = False
    services.maps.apply_probe(rid, 0.0)  # hard ground under the plants
    assert services.maps.revision == 1
    assert services.safety.footprint_problem(centre(20, 20)) is None


def test_avoided_region(services):
    rid = _plant_region(services)
    services.maps.avoid_region(rid, "could not be probed")
    assert services.safety.safety_layer()[25, 20] == AVOIDED
    assert services.safety.footprint_problem(centre(20, 20)) == f"avoided region {rid} (could not be probed)"
    services.safety.policy.allow_questionable = True  # trusting vision does not enter an avoided region
    assert services.safety.footprint_problem(centre(20, 20)) == f"avoided region {rid} (could not be probed)"


def _update_codes(services, codes: np.ndarray) -> None:
    services.mapper.relabel(codes.astype(np.int8), Box(0, codes.shape[0], 0, codes.shape[1]))
    services.maps.invalidate()


def test_an_avoided_region_that_grows_unprobed_is_avoided_whole(services):
    codes = np.zeros(services.mapper.map.geometry.shape, dtype=np.int32)
    codes[24:27, 18:21] = 1
    _update_codes(services, codes)
    (rid,) = services.mapper.regions.ids()
    services.maps.avoid_region(rid, "could not be probed")
    codes[27:32, 18:21] = 1  # the camera sees more of the same bush: still unknown ground
    _update_codes(services, codes)
    assert services.mapper.regions.ids() == [rid]
    assert services.safety.safety_layer()[31, 20] == AVOIDED


def test_an_avoided_speck_merging_into_a_probed_region_stays_a_speck(services):
    # a probed bush (C = 0, hard ground) and, two cells off it, a 2x2 speck nobody could probe
    codes = np.zeros(services.mapper.map.geometry.shape, dtype=np.int32)
    codes[10:30, 10:20] = 1
    _update_codes(services, codes)
    (bush,) = services.mapper.regions.ids()
    services.maps.apply_probe(bush, 0.0, at=(0.75, 0.75))  # 2 m coverage: the whole 2 m x 2 m map
    codes[10:12, 30:32] = 1  # 11 cells from the bush: a region of its own
    _update_codes(services, codes)
    speck = max(services.mapper.regions.ids())
    assert speck != bush
    services.maps.avoid_region(speck, "could not be probed")
    codes[10:12, 20:30] = 1  # a strip of plant labels joins them: one region, the bush's id
    _update_codes(services, codes)
    assert services.mapper.regions.ids() == [bush]
    layer = services.safety.safety_layer()
    assert (layer[10:12, 30:32] == AVOIDED).all()  # the cells given up on stay given up on
    assert layer[20, 15] == 0 and layer[11, 20] == 0  # the bush, and the strip where it leaves it, carry its probe
    # the strip is two cells wide, other ground than the bush: the press speaks for the bush's
    # cells whose 7-cell square lies in it (j 13-16) and 7 cells round them (to j 23)
    assert layer[11, 23] == 0 and layer[11, 24] == UNPROBED
    assert services.safety.footprint_problem(centre(20, 15)) is None
    assert services.safety.footprint_problem(centre(11, 36)) == f"avoided region {bush} (could not be probed)"
    cm = services.maps.costmap()
    assert np.isinf(cm.cost[11, 31]) and np.isfinite(cm.cost[20, 15])


def test_map_edge_and_outside(services):
    # cells beyond the edge are not tested; a footprint wholly beyond it is
    assert services.safety.footprint_problem(centre(0, 0)) is None
    assert services.safety.footprint_problem(np.array([-1.0, 1.0])) == "outside the map"
    services.mapper.map["traversability"][0, 3] = 0.0
    services.maps.invalidate()
    assert services.safety.path_problem(np.array([[-1.0, 1.0], [0.02, 0.02]])) == (0, "outside the map")
    assert services.safety.path_problem(np.array([[0.3, 1.0], [-0.2, 0.1]])) == (1, "lethal ground")


def test_the_layer_is_cached_until_invalidated(services):
    assert services.safety.footprint_problem(centre(20, 20)) is None
    services.mapper.map["traversability"][20, 20] = 0.0
    assert services.safety.footprint_problem(centre(20, 20)) is None  # the cached layer
    services.maps.invalidate()
    assert services.safety.footprint_problem(centre(20, 20)) == "lethal ground"


def test_giving_up_waits_until_the_unprobed_ground_is_near(services):
    from terraprobe.behaviours.probing import AvoidRegion
    from terraprobe.testing import build_behaviour, make_context, write

    rid = _plant_region(services)  # cells (24..29, 18..22); the robot stands at (1.9, 1.9)
    context = make_context(services)
    write(context, region=rid)
    # nearest region cell centre (1.475, 1.125): 0.884 m from the robot
    far = build_behaviour(AvoidRegion, {"defer_beyond": 0.8}, context=context, name="give-up-later")
    assert far.update() == py_trees.common.Status.FAILURE
    assert far.feedback_message == f"region {rid}: its unprobed ground is 0.9 m away: closer first"
    assert services.maps.avoid_regions == {}
    near = build_behaviour(AvoidRegion, {"defer_beyond": 0.9}, context=context, name="give-up-now")
    assert near.update() == py_trees.common.Status.SUCCESS
    assert services.maps.avoid_regions == {rid: "could not be probed"}


def test_a_give_up_near_a_point_avoids_the_unprobed_ground_within_a_metre_of_it():
    """``avoid_region(id, why, near)``: a try that failed at one end of a partly pressed strip
    gives up the strip's unprobed cells within ``GIVE_UP_RADIUS`` (1 m: reach and footprint)
    of that point; unprobed cells farther off stay questionable, for a press from elsewhere."""
    s = _seen_flat_services(probing={"coverage": 0.5})
    mapper = s.mapper
    codes = np.zeros(mapper.map.geometry.shape, dtype=np.int8)
    codes[2:38, 19:22] = 1  # a strip x 0.1 .. 1.9 m at y ~ 1.0 m
    mapper.relabel(codes, Box(0, 40, 0, 40))
    (rid,) = mapper.regions.ids()
    s.maps.apply_probe(rid, 0.0, at=(0.3, 1.025))  # firm, coverage 0.5 m: x up to 0.8 m
    s.maps.avoid_region(rid, "could not be probed", near=(1.9, 1.025))
    layer = s.safety.safety_layer()
    assert layer[10, 20] == 0  # x = 0.525: pressed
    assert layer[16, 20] == UNPROBED  # x = 0.825: 0.525 m from the press, 1.075 m from the give-up
    assert layer[22, 20] == AVOIDED  # x = 1.125: 0.775 m from where it gave up


def test_a_region_given_up_on_tick_after_tick_is_logged_once_per_five_seconds(services):
    """Given up on piece by piece, a region is given up on every tick: 31 ticks of 0.2 s (0 to
    6 s of mission time) log it at 0 s and again at 5 s (``LOG_EVERY_S``), not 31 times; the
    feedback names the place every tick."""
    from terraprobe.behaviours.probing import LOG_EVERY_S, AvoidRegion
    from terraprobe.testing import build_behaviour, make_context, ticks, write

    rid = _plant_region(services)
    context = make_context(services)
    write(context, region=rid)
    give_up = build_behaviour(AvoidRegion, {}, context=context)
    rows = ticks(give_up, 31, dt=0.2)
    assert all(r.status == py_trees.common.Status.SUCCESS for r in rows)
    logged = [t for t, e in services.log.events if e == f"region {rid} could not be probed: avoided"]
    assert LOG_EVERY_S == 5.0 and logged == pytest.approx([0.0, 5.0])
    assert give_up.feedback_message.startswith(f"region {rid} could not be probed: avoided near (")


def test_ground_lethal_as_the_footprint_comes_over_it_is_not_stood_on(services):
    """The robot stands at (1.9, 1.9), in cell (38, 38). Cell (33, 38), 5 cells (0.25 m) from
    it, lies under the footprint: lethal when the footprint comes over it, it is not counted as
    stood on (the feet stand inside the disk, not on all of it) and stays lethal to the next
    step; cell (38, 33), turned lethal only after the robot stood there, stays stood on."""
    services.mapper.map["traversability"][33, 38] = 0.1
    services.maps.invalidate()
    services.safety.mark_stood_on()
    assert not services.maps.stood_on[33, 38] and services.maps.stood_on[34, 38]
    assert services.safety.safety_layer()[33, 38] & LETHAL
    assert services.safety.footprint_problem(np.array([1.9, 1.9])) == "lethal ground"
    services.mapper.map["traversability"][38, 33] = 0.1
    services.maps.invalidate()
    assert services.maps.stood_on[38, 33] and services.safety.safety_layer()[38, 33] == 0
