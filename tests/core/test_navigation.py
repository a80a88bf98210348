"""Pure pursuit and footprint geometry, checked against hand-worked values."""

import math

import numpy as np
import pytest

from terraprobe.navigation import disk_offsets, footprint_cells, points_ahead, pursuit_command, wrap_angle
from terraprobe.terrain.grid import GridGeometry
from terraprobe.types import Pose2D


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-3 * math.pi / 2) == pytest.approx(math.pi / 2)


def test_straight_path_drives_straight_at_full_speed():
    path = np.array([[x, 0.0] for x in np.arange(0, 5, 0.05)])
    v, w = pursuit_command(Pose2D(0, 0, 0), path, max_speed=0.4, lookahead=0.5)
    assert v == pytest.approx(0.4)
    assert w == pytest.approx(0.0)


def test_target_behind_turns_in_place():
    path = np.array([[-1.0, 0.0], [-2.0, 0.0]])
    v, w = pursuit_command(Pose2D(0, 0, 0), path, max_speed=0.4)
    assert v == 0.0
    assert w == pytest.approx(0.8)  # heading error pi, clipped to max_yaw_rate


def test_small_heading_error_steers_toward_the_path():
    # target at (1, 0.2): alpha = atan2(0.2, 1) = 0.1974 rad, w = 2 alpha = 0.3948
    path = np.array([[0.0, 0.0], [1.0, 0.2]])
    v, w = pursuit_command(Pose2D(0, 0, 0), path, max_speed=0.4, lookahead=0.5)
    assert w == pytest.approx(2 * math.atan2(0.2, 1.0))
    assert 0 < v <= 0.4


def test_disk_offsets_count():
    # radius 0.1 m at 0.05 m: offsets with (di^2 + dj^2) * 0.0025 <= 0.01 -> di^2 + dj^2 <= 4
    # 1 (centre) + 4 (distance 1) + 4 (sqrt 2) + 4 (distance 2) = 13
    assert len(disk_offsets(0.1, 0.05)) == 13


def test_footprint_clipped_to_map():
    geo = GridGeometry((0.0, 0.0), 0.05, (10, 10))
    cells = footprint_cells(geo, np.array([0.01, 0.01]), 0.1)
    # cell (0, 0) with the disk: only offsets with di, dj >= 0 stay: (0,0),(1,0),(2,0),(0,1),(0,2),(1,1)
    assert {tuple(c) for c in cells} == {(0, 0), (1, 0), (2, 0), (0, 1), (0, 2), (1, 1)}


def test_points_ahead_spacing_and_limit():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pts = points_ahead(path, np.array([0.0, 0.0]), distance=1.5, spacing=0.5)
    np.testing.assert_allclose(pts, [[0, 0], [0.5, 0], [1.0, 0], [1.0, 0.5]], atol=1e-12)
