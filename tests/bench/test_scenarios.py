"""The scenario generator: seeded, valid mission files, solvability decided on the ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terraprobe.benchmarks import scenarios as S
from terraprobe.loader import load_mission
from terraprobe.plugin_manager import load_registry
from terraprobe.sim.mission_schema import World


def test_same_seed_same_files_byte_for_byte(tmp_path):
    a = S.write(S.generate(6, 11, "paper"), tmp_path / "a")
    b = S.write(S.generate(6, 11, "paper"), tmp_path / "b")
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]
    assert (tmp_path / "a" / "scenarios.json").read_bytes() == (tmp_path / "b" / "scenarios.json").read_bytes()
    c = S.write(S.generate(6, 12, "paper"), tmp_path / "c")
    assert [p.read_bytes() for p in a] != [p.read_bytes() for p in c]


@pytest.mark.parametrize("family", S.FAMILIES)
def test_every_file_is_a_valid_mission(tmp_path, family):
    registry = load_registry(autoload=False)
    for path in S.write(S.generate(5, 3, family), tmp_path):
        mission = load_mission(path, [], registry).mission
        assert mission.plugins.segmenter.use == "hsv"  # a real segmenter, not the true labels
        assert 10.0 <= mission.goal.position[0] <= 60.0


def test_sizes_bound_the_course_length():
    lengths = [sc.mission["goal"]["position"][0] for sc in S.generate(20, 5, "paper", sizes=(12, 20))]
    assert all(12.0 <= x <= 20.0 for x in lengths)
    assert max(lengths) - min(lengths) > 3.0  # drawn, not fixed


def test_paper_scenarios_are_solvable_and_expect_what_the_truth_says():
    for sc in S.generate(12, 21, "paper"):
        length = sc.mission["goal"]["position"][0]
        assert sc.oracle_path_m is not None and sc.oracle_path_m >= length - 1e-6
        assert sc.mission["expect"]["outcome"] == "reached"
        patches = {p["name"]: p for p in sc.mission["world"]["patches"]}
        assert 1 <= sum(p["cover"] == "plants" for p in patches.values()) <= 3
        lethal = [n for n, p in patches.items() if p["ground"] in ("collapsible", "pit")]
        assert sc.mission["expect"].get("avoided", []) == lethal == sc.lethal_patches
        world = World.model_validate(sc.mission["world"])
        for p in world.patches:  # every patch crosses the straight line to the goal
            xs = np.linspace(0, length, 2000)
            assert p.area.contains(xs, np.zeros_like(xs)).any(), p.name
        for r in world.relief:  # rocks and blocks stay off the line
            xs = np.linspace(0, length, 2000)
            assert not r.area.contains(xs, np.zeros_like(xs)).any()


def test_unsolvable_scenarios_cut_the_whole_width_with_lethal_ground():
    for sc in S.generate(8, 4, "unsolvable"):
        assert sc.oracle_path_m is None and sc.mission["expect"]["outcome"] == "no_path"
        world = World.model_validate(sc.mission["world"])
        band = world.patches[0].area.bounds()
        x = 0.5 * (band[0] + band[2])
        ys = np.linspace(world.bounds[1], world.bounds[3], 401)
        lethal = np.zeros_like(ys, dtype=bool)
        for p in world.patches:
            if p.ground in ("collapsible", "pit"):
                lethal |= p.area.contains(np.full_like(ys, x), ys)
        assert lethal.all()


def test_corridors_leave_a_gap_only_through_plants():
    for sc in S.generate(8, 9, "corridors"):
        world = World.model_validate(sc.mission["world"])
        wall = [r for r in world.relief if r.kind == "block"]
        gaps = [p for p in world.patches if p.name.startswith("corridor")]
        x = 0.5 * (gaps[0].area.bounds()[0] + gaps[0].area.bounds()[2])
        ys = np.linspace(-4.99, 4.99, 999)
        covered = np.zeros_like(ys, dtype=bool)
        for thing in [*wall, *gaps]:
            covered |= thing.area.contains(np.full_like(ys, x), ys)
        assert covered.all()  # blocks and plant corridors close the whole width
        assert any(p.ground in ("hard", "soft") for p in gaps)  # solvable: a corridor carries the robot
        assert all(2.0 - 0.41 <= p.area.bounds()[3] - p.area.bounds()[1] <= 3.0 + 1e-6 for p in gaps)


def _world(relief=(), patches=()):
    return {"bounds": [-1.0, -5.0, 11.0, 5.0], "ground": "hard", "patches": list(patches), "relief": list(relief)}


def test_the_truth_path_of_an_open_course_is_the_straight_line():
    way = S.shortest_safe_path(S.truth_grid(_world()), (0.0, 0.0), (10.0, 0.0))
    assert S.path_length(way) == pytest.approx(10.0, abs=1e-9)


def test_the_truth_path_goes_round_a_wall_through_its_gap():
    # a 0.4 m wall from y = -5 to 3 leaves a 2 m gap at the edge; inflated by the clearance the
    # free way passes over the wall's top (x 4.0 to 4.4) at y >= 3 + 0.43: at least
    # hypot(4.0, 3.43) + 0.4 + hypot(5.6, 3.43) long, and the taut string round the two rounded
    # corners is only a few cm longer than that
    wall = {"area": {"box": [4.0, -5.0, 4.4, 3.0]}, "kind": "block", "height": 0.6}
    way = S.shortest_safe_path(S.truth_grid(_world([wall])), (0.0, 0.0), (10.0, 0.0))
    y = 3.0 + S.CLEARANCE_M
    shortest = math.hypot(4.0, y) + 0.4 + math.hypot(5.6, y)
    assert shortest - 0.02 <= S.path_length(way) <= shortest + 0.15
    assert way[:, 1].max() >= 3.0 + S.CLEARANCE_M - S.TRUTH_RESOLUTION_M


def test_a_gap_narrower_than_the_robot_is_no_way():
    # the gap (1.5 m from y = 3.5 to the edge at 5) holds no 0.86 m-wide free corridor once the
    # world's edge counts as lethal too: 1.5 - 2 * 0.43 = 0.64 m is left, so it is open ...
    wall = {"area": {"box": [4.0, -5.0, 4.4, 3.5]}, "kind": "block", "height": 0.6}
    assert S.shortest_safe_path(S.truth_grid(_world([wall])), (0.0, 0.0), (10.0, 0.0)) is not None
    # ... and a 0.8 m gap (less than twice the clearance) is closed
    wall = {"area": {"box": [4.0, -5.0, 4.4, 4.2]}, "kind": "block", "height": 0.6}
    assert S.shortest_safe_path(S.truth_grid(_world([wall])), (0.0, 0.0), (10.0, 0.0)) is None


def test_lethal_ground_blocks_and_crossable_ground_does_not():
    band = lambda ground: {"name": "band", "area": {"box": [4.0, -5.0, 6.0, 5.0]}, "cover": "plants", "ground": ground}
    for ground, open_ in (("hard", True), ("soft", True), ("collapsible", False), ("pit", False)):
        way = S.shortest_safe_path(S.truth_grid(_world(patches=[band(ground)])), (0.0, 0.0), (10.0, 0.0))
        assert (way is not None) == open_, ground


def test_an_unknown_family_is_named():
    with pytest.raises(ValueError, match="unknown family 'forest'"):
        S.generate(1, 0, "forest")


def test_a_course_too_short_for_a_patch_is_refused():
    with pytest.raises(ValueError, match="6 <= min"):
        S.generate(1, 0, "paper", sizes=(5.0, 8.0))
    for sc in S.generate(10, 2, "paper", sizes=(6.0, 6.0)):  # the shortest course still holds its patches
        assert sc.mission["world"]["patches"]
