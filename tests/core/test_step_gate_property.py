"""The footprint rule as a property (hypothesis): over generated maps (observed ground with
unseen holes, lethal blocks, an unprobed questionable region), start poses and paths, the path
follower never commands a step whose footprint touches unseen, lethal or unprobed questionable
ground: every such step is refused before it is taken. The base is the kit's FakeRig: it moves
exactly as commanded for one 0.2 s tick (unicycle, midpoint heading), and the test checks where it
lands."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from terraprobe.behaviours.motion import FollowParams, PathDriver
from terraprobe.services import MissionServices
from terraprobe.testing import FakeRig, make_mission, make_services

RES, SIZE = 0.05, 3.0
DT = 0.2  # s, one tick at the paper's 5 Hz


class Follower:
    """What PathDriver needs of its behaviour."""

    def __init__(self, services: MissionServices) -> None:
        self.services = services


boxes = st.lists(st.tuples(st.integers(0, 59), st.integers(0, 59), st.integers(1, 12), st.integers(1, 12)), max_size=4)
coord = st.floats(0.2, SIZE - 0.2, allow_nan=False)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(unseen=boxes, lethal=boxes, region=st.none() | st.tuples(st.integers(0, 50), st.integers(0, 50), st.integers(3, 15), st.integers(3, 15)),
       start=st.tuples(coord, coord, st.floats(-math.pi, math.pi)), path=st.lists(st.tuples(coord, coord), min_size=2, max_size=4))
def test_no_step_lands_on_ground_the_rule_forbids(unseen, lethal, region, start, path):
    services = make_services(rig=FakeRig(start), mission=make_mission((0.0, 0.0, SIZE, SIZE), goal=(1.5, 1.5)), seen=True)
    rig, mapper = services.rig, services.mapper
    for i, j, w, h in unseen:
        mapper.observed[i:i + w, j:j + h] = False
    for i, j, w, h in lethal:
        mapper.map["traversability"][i:i + w, j:j + h] = 0.0
    if region is not None:  # a questionable region nobody has probed
        i, j, w, h = region
        codes = np.zeros(mapper.map.geometry.shape, dtype=np.int32)
        codes[i:i + w, j:j + h] = 1
        from terraprobe.terrain.box import Box

        mapper.regions.update(codes, Box(0, codes.shape[0], 0, codes.shape[1]))
    services.maps.invalidate()
    if services.safety.footprint_problem(rig.pose.xy) is not None:
        return  # the property is about steps from safe ground
    driver = PathDriver(Follower(services), FollowParams())
    points = np.asarray(path, dtype=float)
    for _ in range(15):
        driver.step(points)
        before = rig.pose
        rig.step(DT)
        moved = math.hypot(rig.pose.x - before.x, rig.pose.y - before.y) > 1e-9
        if moved:
            problem = services.safety.footprint_problem(rig.pose.xy)
            assert problem is None, f"stepped from {before} onto {problem} at {rig.pose}"
