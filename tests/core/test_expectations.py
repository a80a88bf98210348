"""The ``expect:`` checker, and the ground truth's depth inside a patch it relies on."""

from __future__ import annotations

import pytest

from terraprobe.expectations import on_edge, unmet_expectations
from terraprobe.loader import load_mission
from terraprobe.plugin_manager import load_registry
from terraprobe.sim.mission_schema import Area


@pytest.mark.parametrize("area, point, depth", [
    ({"box": [3.5, -2.2, 5.0, 2.2]}, (4.125, -2.175), 0.025),  # 2.5 cm inside the south side
    ({"box": [3.5, -2.2, 5.0, 2.2]}, (4.25, 0.0), 0.75),  # the middle: 0.75 from both x sides
    ({"box": [3.5, -2.2, 5.0, 2.2]}, (5.3, 2.6), -0.5),  # outside the corner: hypot(0.3, 0.4)
    ({"circle": [0.0, 0.0, 1.0]}, (0.6, 0.0), 0.4),
    ({"circle": [0.0, 0.0, 1.0]}, (0.0, -1.5), -0.5),
    # a right triangle (0, 0), (4, 0), (0, 3): from (1, 1) the legs are 1 away, the hypotenuse
    # 3x + 4y = 12 is |3 + 4 - 12| / 5 = 1 too; from (1, 0.5) the x leg is nearest
    ({"polygon": [[0, 0], [4, 0], [0, 3]]}, (1.0, 1.0), 1.0),
    ({"polygon": [[0, 0], [4, 0], [0, 3]]}, (1.0, 0.5), 0.5),
    ({"polygon": [[0, 0], [4, 0], [0, 3]]}, (2.0, -0.25), -0.25),
])
def test_depth_inside_an_area(area, point, depth):
    assert Area.model_validate(area).depth_inside(*point) == pytest.approx(depth)


def _press(c, edge_m, region="leaves-over-hole"):
    return {"region": region, "edge_m": edge_m, "at": [4.0, 0.0], "collapsibility": c, "valid": True}


def _report(*probes):
    return {"outcome": "reached", "reason": "goal reached", "probes": list(probes), "regions_entered": []}


@pytest.fixture(scope="module")
def hidden_pit():
    # expects C in [0.95, 1.0] on leaves-over-hole; the map's cells are 0.05 m
    return load_mission("hidden-pit", [], load_registry(autoload=False)).mission


def test_a_press_on_the_patchs_border_is_not_judged(hidden_pit):
    # hsv, seed 2 on the matrix: the pit read C = 1 at its middle, then a press 2.5 cm inside
    # the south side met the hard rim (121.7 N, C = 0)
    assert unmet_expectations(hidden_pit, _report(_press(1.0, 2.275), _press(0.0, 0.025))) == []
    assert on_edge(_press(0.0, 0.025), 0.05) and not on_edge(_press(0.0, 0.05), 0.05)


def test_a_press_a_cell_or_more_inside_is_judged(hidden_pit):
    unmet = unmet_expectations(hidden_pit, _report(_press(1.0, 2.275), _press(0.0, 0.05)))
    assert unmet == ["collapsibility of 'leaves-over-hole' was [1.0, 0.0], expected within [0.95, 1.0]"]


def test_presses_only_on_the_border_measure_nothing_inside(hidden_pit):
    unmet = unmet_expectations(hidden_pit, _report(_press(0.0, 0.01), _press(0.0, 0.04)))
    assert len(unmet) == 1 and "no collapsibility measured inside 'leaves-over-hole'" in unmet[0]
    assert "[0.0, 0.0]" in unmet[0]
    assert "no collapsibility measured on 'leaves-over-hole'" in unmet_expectations(hidden_pit, _report())


def test_a_press_without_ground_truth_depth_is_judged(hidden_pit):
    # a rig that does not know the patch's border: every press counts
    unmet = unmet_expectations(hidden_pit, _report(_press(0.0, None)))
    assert unmet == ["collapsibility of 'leaves-over-hole' was [0.0], expected within [0.95, 1.0]"]
