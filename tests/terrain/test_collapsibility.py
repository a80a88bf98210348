"""Paper Eq. 5: C = max(F_hard - F_ext, 0) / F_hard in [0, 1]."""

import math

import pytest

from terraprobe.terrain import check_collapsibility, collapsibility


def test_no_reaction_is_fully_collapsible():
    assert collapsibility(0.0, 100.0) == 1.0  # (100 - 0) / 100


def test_hard_ground_is_not_collapsible():
    assert collapsibility(100.0, 100.0) == 0.0  # max(0, 0) / 100
    assert collapsibility(250.0, 100.0) == 0.0  # max(-150, 0) / 100


def test_paper_example():
    # (100 - 11.3) / 100 = 0.887 (DESIGN's report example rounds it to 0.89)
    assert collapsibility(11.3, 100.0) == pytest.approx(0.887)
    assert collapsibility(40.0, 80.0) == pytest.approx(0.5)


@pytest.mark.parametrize(
    "f_ext, f_hard",
    [(math.nan, 100.0), (math.inf, 100.0), (-1.0, 100.0), (10.0, 0.0), (10.0, -5.0), (10.0, math.nan),
     (10.0, math.inf), ("ten", 100.0), (None, 100.0)],
)
def test_bad_inputs_raise(f_ext, f_hard):
    with pytest.raises(ValueError, match="f_ext|f_hard"):
        collapsibility(f_ext, f_hard)


@pytest.mark.parametrize("value", [math.nan, -0.1, 1.1, math.inf, "x"])
def test_check_collapsibility(value):
    with pytest.raises(ValueError, match="collapsibility"):
        check_collapsibility(value)
