"""The ``point`` rig, tested with terraprobe's authoring kit."""

from __future__ import annotations

import math

import pydantic
import pytest

from terraprobe.rig import ArmPhase, GroundTruth, Rig
from terraprobe.testing import build_behaviour, make_context, make_mission, make_services, ticks
from terraprobe_example.rig import PointParams, PointRig

MOSS = {"name": "moss", "box": [2.0, -1.0, 3.0, 1.0], "rgb": [40, 160, 50], "force_n": 30.0, "ground": "soft"}


def point_rig(**params) -> PointRig:
    mission = make_mission((-1.0, -2.0, 7.0, 2.0), start=(0.5, 0.2, 0.1), probing={"reach": [0.4, 0.8]})
    return PointRig(PointParams(**params), make_context(mission=mission))


def test_it_is_a_rig_built_from_the_mission():
    rig = point_rig(patches=[MOSS], footprint_radius=0.25, camera_width=32, camera_height=24)
    assert isinstance(rig, Rig)
    assert (rig.pose.x, rig.pose.y, rig.pose.yaw) == (0.5, 0.2, 0.1)  # robot.start
    assert rig.arm_reach() == (0.4, 0.8) and rig.footprint.radius == 0.25
    assert rig.frame().depth.shape == (24, 32)
    assert rig.ground_truth(2.5, 0.0) == GroundTruth("moss", "plants", "soft")


def test_it_walks_as_commanded_and_presses_what_the_patch_says():
    rig = point_rig(patches=[MOSS])
    rig.place(1.4, 0.0, 0.0)
    rig.set_velocity(0.4, 0.0, deadline=math.inf)
    rig.step(1.0)
    assert rig.pose.x == pytest.approx(1.8)  # 0.4 m/s for 1 s
    rig.arm_probe((2.4, 0.0))  # 0.6 m ahead, on the moss
    rig.step(2.0)
    assert rig.arm_status().phase is ArmPhase.HOLDING
    assert {round(s.force_n, 6) for s in rig.tip_samples(1.5 + 1.0)} == {30.0}


def test_the_stop_behaviour_stops_it():
    rig = point_rig()
    rig.set_velocity(0.4, 0.0, deadline=math.inf)
    ticks(build_behaviour("stop", services=make_services(rig=rig)), expect=["SUCCESS"])
    assert rig.command == (0.0, 0.0)


def test_params_are_checked():
    with pytest.raises(pydantic.ValidationError, match="xmin < xmax"):
        PointParams(patches=[{**MOSS, "box": [3.0, -1.0, 2.0, 1.0]}])
    with pytest.raises(pydantic.ValidationError):
        PointParams(camera_widht=32)


def test_a_mission_with_the_point_rig_and_the_default_tree_reaches_the_goal(registry, missions):
    """No simulator: the point rig walks the default tree to ``reached``. The robot walks from
    x = 0 to within 0.3 m of the goal at x = 6 (5.7 m, 14.25 s at 0.4 m/s) and stands to probe
    the moss once (a 0.6 s pause, 0.5 s aim, 0.5 s press, the 0.7 s hold, 0.5 s retract): at
    least 17.05 s of mission time. The press reads the moss's 110 N: C = 0, and it walks on."""
    from terraprobe.testing import run_mission

    report = run_mission(missions / "point-robot.yaml", registry=registry)
    assert report["outcome"] == "reached", report["reason"]
    assert 17.05 <= report["sim_time_s"] <= 30.0
    (probe,) = report["probes"]
    assert probe["region"] == "moss" and probe["valid"] and probe["collapsibility"] == 0.0
    assert probe["force_n"] == pytest.approx(110.0, abs=1.0)  # the sim sensor's 0.5 N noise, averaged
    assert report["regions_entered"] == ["moss"] and report["safety_violations"] == [] and report["falls"] == []


def test_collapsible_moss_is_probed_and_never_entered(registry, missions):
    """The same strip, but a press reads 5 N: C = 0.95, lethal. The point rig's world has no
    edge (its missions have no world: the map grows), so the robot goes round the strip's end at
    y = 2 m: at least twice hypot(3 m, 2 m + 0.4 m clearance) = 7.7 m walked, never on the moss."""
    from terraprobe.testing import run_mission

    moss = "{name: moss, box: [2.5, -2.0, 3.5, 2.0], force_n: 5.0, ground: collapsible}"
    report = run_mission(missions / "point-robot.yaml", [f"plugins.rig.with.patches=[{moss}]"], registry=registry)
    assert report["outcome"] == "reached", report["reason"]
    (probe,) = report["probes"]
    assert probe["collapsibility"] == pytest.approx(0.95, abs=0.01)  # (100 - 5) / 100
    assert report["regions_entered"] == [] and report["falls"] == [] and report["safety_violations"] == []
    assert report["distance_m"] > 2 * math.hypot(3.0, 2.4)
