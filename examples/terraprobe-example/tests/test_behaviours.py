"""``look-around`` and ``look-first``, tested with terraprobe's authoring kit."""

from __future__ import annotations

import math

import py_trees
import pytest

from terraprobe.rig import SpeedLimits
from terraprobe.testing import FakeRig, build_behaviour, build_tree, make_services, run_mission, ticks
from terraprobe_example.behaviours import LookAround

Status = py_trees.common.Status


def test_it_turns_until_it_has_turned_the_angle():
    # 0.5 rad/s for 0.2 s ticks is 0.1 rad a tick: tick k has seen 0.1 (k - 1) rad, and 1.6 rad
    # at tick 17 is the first that is at least pi / 2
    services = make_services()
    node = build_behaviour(LookAround, {"angle": math.pi / 2, "yaw_rate": 0.5}, services=services)
    ticks(node, expect=[("RUNNING", "turned 0.00 of 1.57 rad")] + ["RUNNING"] * 15 + [("SUCCESS", "looked round 1.60 rad")])
    assert services.rig.pose.yaw == pytest.approx(1.6)
    assert services.rig.command == (0.0, 0.0)  # stopped once done


def test_the_rigs_yaw_limit_caps_the_turn():
    # capped at 0.25 rad/s: 0.05 rad a tick, 0.5 rad >= 0.48 rad after 10 ticks
    rig = FakeRig(speed_limits=SpeedLimits(1.0, 0.25))
    node = build_behaviour(LookAround, {"angle": 0.48}, services=make_services(rig=rig))
    ticks(node, expect=["RUNNING"] * 10 + ["SUCCESS"])
    assert rig.pose.yaw == pytest.approx(0.5)


def test_preempted_it_stands_still(registry):
    services = make_services()
    node = build_behaviour("look-around", services=services, registry=registry)  # by its registered name
    ticks(node, 2)
    assert services.rig.command == (0.0, 0.5)
    node.stop(Status.INVALID)
    assert services.rig.command == (0.0, 0.0)


def test_look_first_is_a_look_then_the_default_tree(registry):
    tree = build_tree("look-first", services=make_services(), registry=registry)
    look, rest = tree.root.children
    assert tree.root.name == "look-first" and look.name == "look-once" and rest.name == "mission"
    assert [c.name for c in look.children[0].children] == ["perceive", "look-around"]


def test_a_mission_looks_round_first_then_walks(registry, missions):
    """Turning 2 pi at 0.5 rad/s takes 12.57 s, the next 0.2 s tick 12.6 s: the mission with
    ``look-first`` takes at least that much longer than with ``default``."""
    plain = run_mission(missions / "point-robot.yaml", registry=registry)
    looked = run_mission(missions / "point-robot.yaml", ["tree=look-first"], registry=registry)
    assert plain["outcome"] == looked["outcome"] == "reached"
    assert looked["sim_time_s"] >= plain["sim_time_s"] + 12.6
    assert looked["tree"] == "look-first" and looked["safety_violations"] == []
