"""The authoring kit (terraprobe.testing) against values worked out by hand: the fake rig's
kinematics, camera, arm and scene, the services and context helpers, and the tick table."""

from __future__ import annotations

import importlib.util
import math
import textwrap

import numpy as np
import py_trees
import pytest

from terraprobe.plugin_manager import load_registry
from terraprobe.rig import COMMAND_TIMEOUT_S, ArmPhase, GroundTruth, Rig, SpeedLimits
from terraprobe.safety import UNPROBED, UNSEEN
from terraprobe.terrain.projection import depth_sigma, depth_to_points
from terraprobe.testing import (
    GROUND_RGB,
    ArmTiming,
    FakeRig,
    FlatGroundCamera,
    ScriptedPatch,
    build_behaviour,
    build_tree,
    make_context,
    make_costmap,
    make_mission,
    make_services,
    read,
    run_mission,
    ticks,
    write,
)
from terraprobe.types import SEMANTIC_CLASSES

Status = py_trees.common.Status


# --- the base ---------------------------------------------------------------------------------
def test_the_fake_rig_is_a_whole_rig():
    assert isinstance(FakeRig(), Rig)  # instantiable: every capability implemented
    assert not Rig.__abstractmethods__ - set(dir(FakeRig))


def test_a_command_with_no_deadline_holds_half_a_second():
    rig = FakeRig()
    rig.set_velocity(0.4, 0.0)  # deadline now + 0.5 s
    rig.step(1.0)
    assert COMMAND_TIMEOUT_S == 0.5
    assert rig.pose.x == pytest.approx(0.4 * 0.5) and rig.pose.y == 0.0  # 0.2 m, then it stood
    assert rig.time == pytest.approx(1.0)


def test_a_unicycle_at_0_4_m_per_s_for_1_s_moves_0_4_m():
    rig = FakeRig(start=(1.0, 2.0, math.pi / 2))  # facing +y
    rig.set_velocity(0.4, 0.0, deadline=math.inf)
    rig.step(1.0)
    assert (rig.pose.x, rig.pose.y) == pytest.approx((1.0, 2.4))
    assert rig.state().speed == pytest.approx(0.4)


def test_an_explicit_deadline_stops_the_base_where_it_says():
    rig = FakeRig()
    rig.set_velocity(0.5, 0.0, deadline=0.3)
    for _ in range(5):
        rig.step(0.2)
    assert rig.pose.x == pytest.approx(0.5 * 0.3)  # 0.15 m: 0.3 s of it
    assert rig.state().speed == 0.0  # the last step stood still


def test_turning_on_the_spot_and_one_midpoint_step_of_an_arc():
    rig = FakeRig()
    rig.set_velocity(0.0, 0.5, deadline=math.inf)
    rig.step(1.0)
    assert rig.pose.yaw == pytest.approx(0.5) and (rig.pose.x, rig.pose.y) == (0.0, 0.0)
    arc = FakeRig()
    arc.set_velocity(0.4, 0.4, deadline=math.inf)
    arc.step(0.2)  # 0.08 m along the heading half-way through, 0.04 rad
    assert (arc.pose.x, arc.pose.y, arc.pose.yaw) == pytest.approx((0.08 * math.cos(0.04), 0.08 * math.sin(0.04), 0.08))


def test_commands_are_clipped_to_the_speed_limits():
    rig = FakeRig(speed_limits=SpeedLimits(1.0, 0.8))
    rig.set_velocity(2.0, -3.0)
    assert rig.command == (1.0, -0.8)


def test_the_base_never_walks_with_the_arm_out():
    rig = FakeRig()
    rig.set_velocity(0.4, 0.0, deadline=math.inf)
    rig.arm_probe((0.55, 0.0))
    assert rig.command == (0.0, 0.0)  # the probe stopped the base
    rig.set_velocity(0.4, 0.0, deadline=math.inf)  # refused
    rig.step(1.0)
    assert rig.pose.x == 0.0


# --- the arm ----------------------------------------------------------------------------------
def test_the_arm_aims_presses_holds_and_retracts_on_its_timing():
    rig = FakeRig(timing=ArmTiming(aim=0.5, press=0.5, retract=0.5, hold_complete=1.0))
    rig.arm_probe((0.55, 0.0))
    phases = {}
    for k in range(1, 21):  # 0.1 s steps to 2.0 s
        rig.step(0.1)
        phases[round(rig.time, 1)] = rig.arm_status()
    assert phases[0.4].phase is ArmPhase.AIMING and phases[0.5].phase is ArmPhase.PRESSING
    assert phases[0.9].phase is ArmPhase.PRESSING and phases[1.0].phase is ArmPhase.HOLDING
    assert phases[1.9].detail == "" and phases[2.0].detail == "hold complete"  # held 1.0 s
    assert phases[2.0].tip == (0.55, 0.0, 0.0)
    rig.arm_retract()
    rig.arm_retract()  # idempotent: the retract does not start again
    rig.step(0.4)
    assert rig.arm_status().phase is ArmPhase.RETRACTING
    rig.step(0.1)
    assert rig.arm_status().phase is ArmPhase.STOWED


def test_tip_samples_read_the_force_function_of_the_target():
    rig = FakeRig(force_at=lambda x, y: 80.0 if x > 0.5 else 10.0, timing=ArmTiming(sample_hz=100.0))
    rig.arm_probe((0.6, 0.1))
    rig.step(1.5)
    samples = rig.tip_samples(0.0)
    assert len(samples) == 150  # 100 Hz over (0, 1.5] s
    by_stamp = {round(s.stamp, 3): s.force_n for s in samples}
    assert by_stamp[0.3] == 0.0  # aiming: free air
    assert by_stamp[0.75] == pytest.approx(40.0)  # half-way down the 0.5 s press: half of 80 N
    assert by_stamp[1.2] == pytest.approx(80.0)  # holding
    assert [round(s.stamp, 3) for s in rig.tip_samples(1.45)] == [1.46, 1.47, 1.48, 1.49, 1.5]


def test_a_target_out_of_reach_is_a_fault():
    rig = FakeRig(reach=(0.4, 0.7))
    rig.arm_probe((0.73, 0.0))  # 0.03 m beyond the band: more than the 0.02 m of slack
    status = rig.arm_status()
    assert status.phase is ArmPhase.FAULT
    assert status.detail == "target 0.73 m from the base, outside the reach band 0.40-0.70 m"
    rig.arm_retract()
    assert rig.arm_status().phase is ArmPhase.STOWED
    rig.arm_probe((0.72, 0.0))  # within the slack
    assert rig.arm_status().phase is ArmPhase.AIMING


# --- the camera -------------------------------------------------------------------------------
def test_flat_ground_depth_at_the_image_centre_is_h_over_sin_theta():
    h, theta = 0.5, math.radians(35.0)
    camera = FlatGroundCamera(width=64, height=48, mount=(0.3, 0.0, h), pitch=theta, depth_noise=False)
    rig = FakeRig(start=(2.0, -1.0, 0.7), camera=camera)
    frame = rig.frame()
    assert frame.depth[24, 32] == pytest.approx(h / math.sin(theta), rel=1e-6)  # 0.872 m
    # ten rows lower the ray is alpha = atan(10 / fy) further down: z-depth h cos(alpha) / sin(theta + alpha)
    fy = 24 / math.tan(math.radians(21.0))
    alpha = math.atan(10 / fy)
    assert frame.depth[34, 32] == pytest.approx(h * math.cos(alpha) / math.sin(theta + alpha), rel=1e-6)
    # every return lies on the ground, ahead of the camera
    points, _, _ = depth_to_points(frame)
    assert len(points) == 64 * 48 and np.abs(points[:, 2]).max() < 1e-5
    assert frame.camera_pose[:3, 3] == pytest.approx([2.0 + 0.3 * math.cos(0.7), -1.0 + 0.3 * math.sin(0.7), h])


def test_rays_above_the_horizon_have_no_return():
    frame = FakeRig(camera=FlatGroundCamera(pitch=math.radians(10.0), depth_noise=False)).frame()
    assert (frame.depth[0] == 0).all()  # the top row looks 11 deg above the horizon
    assert tuple(frame.rgb[0, 0]) == (200, 200, 200)
    assert (frame.depth[-1] > 0).all()  # the bottom row 31 deg below it meets the ground


def test_the_ground_colour_is_no_class_for_the_hsv_segmenter():
    if importlib.util.find_spec("cv2") is None:
        pytest.skip("the hsv segmenter needs OpenCV")
    from terraprobe.plugins.segmenters.hsv import HsvSegmenter

    frame = FakeRig().frame()
    assert (frame.rgb.reshape(-1, 3) == GROUND_RGB).all()
    assert not HsvSegmenter().segment(frame).labels.any()


def test_patches_paint_press_and_tell_the_truth():
    moss = ScriptedPatch("moss", (1.0, -1.0, 2.0, 1.0), rgb=(40, 160, 50), force_n=30.0, cover="plants", ground="soft")
    rig = FakeRig(patches=[moss], camera=FlatGroundCamera(depth_noise=False))
    frame = rig.frame()  # the image centre looks at (0.33 + 0.45 / tan 30 deg, 0) = (1.11, 0): moss
    assert tuple(frame.rgb[24, 32]) == (40, 160, 50) and frame.truth[24, 32] == SEMANTIC_CLASSES.index("plants")
    assert tuple(frame.rgb[47, 32]) == GROUND_RGB  # the bottom row meets the ground at 0.69 m
    assert rig.force_on(1.5, 0.0) == 30.0 and rig.force_on(0.5, 0.0) == 110.0
    assert rig.ground_truth(1.5, 0.0) == GroundTruth("moss", "plants", "soft")
    assert rig.ground_truth(0.5, 0.0) == GroundTruth(None, "none", "hard")
    assert FakeRig(truth=False).ground_truth(0.5, 0.0) is None


def test_one_frame_per_stamp_and_no_two_alike():
    rig = FakeRig()
    first = rig.frame()
    assert rig.frame() is first  # asked again at the same time
    rig.step(0.2)  # standing still: the same view, other noise
    second = rig.frame()
    assert second.stamp == pytest.approx(0.2) and not np.array_equal(first.depth, second.depth)
    clean = FakeRig(camera=FlatGroundCamera(depth_noise=False)).frame().depth
    # each frame's error has the D435 sigma at that depth (26 mm at 2.7 m): two differ by sqrt(2) of it
    assert (np.abs(first.depth - second.depth) <= 6 * math.sqrt(2) * depth_sigma(clean)).all()


def test_scripted_frames_are_returned_in_turn():
    a, b = FakeRig().frame(), FakeRig(start=(1.0, 0.0, 0.0)).frame()
    rig = FakeRig(frames=[a, b])
    assert rig.frame() is a and rig.frame() is a  # asked twice at one time: the same frame
    rig.step(0.2)
    assert rig.frame() is b
    rig.step(0.2)
    assert rig.frame() is b  # the last one repeats
    made = []
    scripted = FakeRig(frames=lambda r: made.append(r.time) or a)
    scripted.frame(), scripted.frame()
    scripted.step(0.2)
    scripted.frame()
    assert made == [0.0, 0.2]


def test_a_base_entering_a_pit_falls():
    rig = FakeRig(patches=[ScriptedPatch("hole", (0.95, -1.0, 2.0, 1.0), cover="plants", ground="pit")])
    rig.set_velocity(0.5, 0.0, deadline=math.inf)
    for _ in range(12):
        rig.step(0.2)
        if rig.fall() is not None:
            break
    fall = rig.fall()
    assert fall is not None and fall.reason == "stepped into hole (pit)"
    assert fall.stamp == pytest.approx(2.0) and fall.position == pytest.approx((1.0, 0.0))  # 0.5 m/s for 2 s


# --- services, context, behaviours ------------------------------------------------------------
def test_make_services_hands_the_behaviours_the_tests_costmap():
    cm = make_costmap(bounds=(0.0, 0.0, 4.0, 2.0), resolution=0.05)
    services = make_services(cm, rig=FakeRig((0.5, 1.0, 0.0)))
    assert services.maps.costmap() is cm
    assert services.mapper.map.geometry == cm.geometry  # the mission is built over its grid
    assert services.mission.map_bounds() == (0.0, 0.0, 4.0, 2.0)
    services.maps.invalidate()
    assert services.maps.costmap() is cm  # still the test's own


def test_seen_services_hold_only_what_the_test_sets():
    services = make_services(mission=make_mission((0.0, 0.0, 2.0, 2.0)), seen=True)
    assert not services.safety.safety_layer().any() and not services.maps.stood_on.any()
    services.mapper.observed[10:12, 10:12] = False
    services.maps.invalidate()
    assert (services.safety.safety_layer()[10:12, 10:12] == UNSEEN).all()
    fresh = make_services(mission=make_mission((0.0, 0.0, 2.0, 2.0)))
    # a fresh map: unseen everywhere but the start clearance (0.3 + 0.5 m about (0, 0))
    assert fresh.safety.safety_layer()[30, 30] == UNSEEN and fresh.safety.safety_layer()[2, 2] == 0
    assert UNPROBED not in np.unique(fresh.safety.safety_layer())


def test_make_mission_takes_more_keys():
    mission = make_mission((0.0, 0.0, 4.0, 2.0), goal=(3.0, 1.0), probing={"reach": [0.4, 0.8]}, limits={"rate": 10.0})
    assert mission.goal.position == [3.0, 1.0] and mission.probing.reach == [0.4, 0.8]
    assert mission.limits.rate == 10.0 and mission.probing.f_hard == 100.0  # the rest: defaults


def test_a_mission_behaviour_sets_up_with_the_kits_context_only():
    from terraprobe.behaviours.motion import Stop

    bare = Stop("stop", None, make_context())  # no services: it cannot set up, and says how
    with pytest.raises(RuntimeError, match="terraprobe.testing.make_context"):
        bare.setup()
    services = make_services()
    node = build_behaviour("stop", services=services)
    services.rig.set_velocity(0.3, 0.0)
    node.tick_once()
    assert node.status == Status.SUCCESS and services.rig.command == (0.0, 0.0)


def test_each_context_has_its_own_blackboard():
    a, b = make_context(), make_context()
    write(a, target=(1.0, 2.0))
    assert read(a, "target") == (1.0, 2.0)
    assert read(b, "target") is None


def test_params_of_a_behaviour_built_by_name_are_validated():
    from terraprobe.errors import MissionError

    with pytest.raises(MissionError, match="duraton"):
        build_behaviour("pause", {"duraton": 1.0}, services=make_services())


# --- tick tables ------------------------------------------------------------------------------
def test_a_pause_ticks_on_the_fake_rigs_clock():
    pause = build_behaviour("pause", {"duration": 0.6}, services=make_services())
    rows = ticks(pause, expect=["RUNNING", "RUNNING", ("running", "standing 0.4/0.6 s"), Status.SUCCESS])
    assert [round(r.time, 6) for r in rows] == [0.0, 0.2, 0.4, 0.6]  # one 5 Hz tick period apart


def test_a_table_that_differs_fails_with_the_whole_table():
    pause = build_behaviour("pause", {"duration": 0.6}, services=make_services())
    with pytest.raises(AssertionError) as failed:
        ticks(pause, expect=["RUNNING", "SUCCESS", ..., "SUCCESS"])
    assert str(failed.value) == textwrap.dedent("""\
        tick table differs at tick 2:
           tick    t (s)  expected  got       feedback
              1     0.00  RUNNING   RUNNING   standing 0.0/0.6 s
        >>    2     0.20  SUCCESS   RUNNING   standing 0.2/0.6 s
              3     0.40  ...       RUNNING   standing 0.4/0.6 s
              4     0.60  SUCCESS   SUCCESS   standing 0.4/0.6 s""")


def test_actions_run_before_their_tick_and_a_tree_reports_its_tip():
    services = make_services(seen=True)
    tree = build_tree({"sequence": "guarded", "memory": False, "children": ["footprint-safe", "stop"]}, services=services)
    unsafe = lambda: services.mapper.observed.__setitem__((slice(None), slice(None)), False) or services.maps.invalidate()  # noqa: E731
    rows = ticks(tree, [None, unsafe], expect=["SUCCESS", ("FAILURE", "footprint-safe: unobserved ground")])
    assert rows[0].tip == "stop" and rows[1].tip == "footprint-safe"


def test_plain_py_trees_behaviours_tick_without_a_rig():
    rows = ticks(py_trees.behaviours.SuccessEveryN("every-2", 2), expect=["FAILURE", "SUCCESS", "FAILURE"])
    assert [r.time for r in rows] == pytest.approx([0.0, 0.2, 0.4])


# --- plugins handed to the registry, and a whole mission --------------------------------------
class _FakeRigPlugin:
    """A plugin object (not installed): the fake rig as rig ``fake``."""

    __name__ = "kit-test-rig"

    @staticmethod
    def terraprobe_rigs():
        return {"fake": lambda params, context: FakeRig(context.mission.robot.start, reach=context.mission.probing.reach)}


def _registry():
    from terraprobe.hookspecs import hookimpl

    plugin = _FakeRigPlugin()
    plugin.terraprobe_rigs = hookimpl(_FakeRigPlugin.terraprobe_rigs)
    return load_registry(autoload=False, plugins=[plugin])


def test_the_runner_warns_when_f_hard_is_below_the_peak_foot_load(tmp_path):
    """The paper's caveat, reported once, by the runner: the kit rig's foot carries 120 N, so
    F_hard = 100 N (the paper's) is below it and 150 N is not."""
    mission = tmp_path / "caveat.yaml"
    mission.write_text("terraprobe: 1\nname: caveat\ngoal: {position: [1.0, 0.0]}\n"
                       "plugins: {rig: {use: fake}, segmenter: {use: oracle}}\nlimits: {sim_time: 10}\n")
    low = run_mission(mission, registry=_registry())
    assert low["warnings"] == ["probing.f_hard = 100 N is below the robot's peak foot load 120 N: "
                               "ground that carries the probe may still give way under a foot"]
    assert run_mission(mission, ["probing.f_hard=150"], registry=_registry())["warnings"] == []


def test_a_plugin_handed_to_the_registry_registers_without_installing():
    component = _registry().get("rig", "fake")
    assert component.plugin == "kit-test-rig" and component.distribution == "(not installed)"


def test_the_default_tree_reaches_the_goal_on_the_fake_rig(tmp_path):
    """Flat ground, the goal 4 m straight ahead, 0.4 m/s: the goal's 0.3 m tolerance is met after
    3.7 m, 9.25 s at full speed from the first tick on, and seen at the next 0.2 s tick, 9.4 s
    (the planner's path runs along cell centres, 0.025 m off the x axis)."""
    mission = tmp_path / "fake.yaml"
    mission.write_text(textwrap.dedent("""\
        terraprobe: 1
        name: fake-walk
        goal: {position: [4.0, 0.0]}
        plugins: {rig: {use: fake}, segmenter: {use: oracle}}
        limits: {sim_time: 30}
        """))
    report = run_mission(mission, registry=_registry())
    assert report["outcome"] == "reached", report["reason"]
    assert report["safety_violations"] == [] and report["probes"] == []
    assert report["sim_time_s"] == pytest.approx(9.4) and report["ticks"] == 48
    assert report["final_pose"][0] == pytest.approx(0.4 * 9.4, abs=0.005)
