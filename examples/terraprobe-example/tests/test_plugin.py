"""Tests of the example plugin, written the way a plugin author would test theirs."""

from __future__ import annotations

import math

import numpy as np
import pydantic
import pytest

from terraprobe.errors import NoPathError, StartBlockedError
from terraprobe.plugins_api import PluginContext
from terraprobe.terrain import Costmap, GridGeometry
from terraprobe.types import SEMANTIC_CLASSES, CameraIntrinsics, RGBDFrame
from terraprobe_example import plugin


def ctx() -> PluginContext:
    return PluginContext(mission=None)  # a unit test needs no mission


def costmap(cost) -> Costmap:
    cost = np.asarray(cost, dtype=np.float32)
    z = np.zeros(cost.shape, dtype=bool)
    return Costmap(GridGeometry((0.0, 0.0), 0.1, cost.shape), cost, ~np.isfinite(cost), z, z.copy())


def test_hooks_register_one_component_each():
    assert set(plugin.terraprobe_segmenters()) == {"threshold"}
    assert set(plugin.terraprobe_path_planners()) == {"straight"}
    assert set(plugin.terraprobe_probe_planners()) == {"closest-cell"}
    assert set(plugin.terraprobe_force_sensors()) == {"constant"}
    assert set(plugin.terraprobe_behaviours()) == {"look-around"}
    assert set(plugin.terraprobe_trees()) == {"look-first"}
    assert set(plugin.terraprobe_rigs()) == {"point"}


def test_threshold_labels_green_pixels():
    rgb = np.zeros((2, 3, 3), dtype=np.uint8)
    rgb[0, 1] = (30, 200, 40)  # green
    rgb[1, 2] = (200, 200, 200)  # grey
    k = CameraIntrinsics(1.0, 1.0, 1.5, 1.0, 3, 2)
    frame = RGBDFrame(rgb, np.ones((2, 3), np.float32), k, np.eye(4), 0.0)
    seg = plugin.ThresholdSegmenter(plugin.ThresholdParams(), ctx()).segment(frame)
    assert seg.labels.dtype == np.uint8 and seg.labels.shape == (2, 3)
    assert seg.labels[0, 1] == SEMANTIC_CLASSES.index("plants")
    assert seg.labels.sum() == SEMANTIC_CLASSES.index("plants")


def test_params_reject_typos_and_bad_values():
    with pytest.raises(pydantic.ValidationError):
        plugin.ThresholdParams(lable="plants")
    with pytest.raises(pydantic.ValidationError):
        plugin.ThresholdParams(label="lava")
    with pytest.raises(pydantic.ValidationError):
        plugin.ConstantParams(force_n=-1)


def test_straight_planner_line_and_blocked():
    planner = plugin.StraightPlanner(plugin.StraightParams(), ctx())
    path = planner.plan(costmap(np.ones((5, 5))), (0.05, 0.05), (0.45, 0.45))
    assert math.isclose(path.cost, 4 * math.sqrt(2) * 0.1)
    assert np.allclose(path.points[0], (0.05, 0.05)) and np.allclose(path.points[-1], (0.45, 0.45))
    walled = np.ones((5, 5))
    walled[2, 2] = np.inf
    with pytest.raises(NoPathError):
        planner.plan(costmap(walled), (0.05, 0.05), (0.45, 0.45))
    with pytest.raises(StartBlockedError):
        planner.plan(costmap(walled), (0.25, 0.25), (0.45, 0.45))


def test_constant_sensor_rate_and_value():
    sensor = plugin.ConstantForceSensor(plugin.ConstantParams(force_n=80.0, rate_hz=10.0), ctx())
    sensor.start(5.0)
    first = sensor.poll(5.25)
    again = sensor.poll(5.5)
    assert [round(s.stamp, 6) for s in first] == [5.1, 5.2]
    assert [round(s.stamp, 6) for s in again] == [5.3, 5.4, 5.5]
    assert all(s.force_n == 80.0 and s.valid for s in first + again)
