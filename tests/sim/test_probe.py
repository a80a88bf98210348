"""Probing each ground material gives C (paper Eq. 5, computed here) in its band."""

from __future__ import annotations

import pytest

from tests.sim.helpers import collapsibility, make_rig, mission, probe

pytestmark = pytest.mark.sim

# upper bounds a hair over 1: the raw samples carry zero-mean noise, so F can average below 0
BANDS = {"hard": (0.0, 0.1), "soft": (0.2, 0.6), "collapsible": (0.8, 1.02), "pit": (0.95, 1.02)}
POINTS = [(0.5, 0.0), (0.65, 0.2), (0.75, -0.25)]


@pytest.fixture(scope="module", params=[(g, s) for g in BANDS for s in (1, 2)], ids=lambda p: f"{p[0]}-seed{p[1]}")
def probed(request):
    ground, seed = request.param
    m = mission(patches=[{"name": "p", "area": {"box": [0.3, -1.5, 2.5, 1.5]}, "ground": ground, "cover": "plants"}])
    rig = make_rig(m, seed=seed, force_noise_std=1.5)
    results = [probe(rig, pt) for pt in POINTS]
    fell = rig.fall()
    rig.close()
    return ground, results, fell


def test_collapsibility_in_band(probed):
    ground, results, fell = probed
    lo, hi = BANDS[ground]
    cs = [collapsibility(f) for f, _ in results]
    assert all(lo <= c <= hi for c in cs), (ground, cs)
    assert fell is None


def test_probe_is_quick(probed):
    _, results, _ = probed
    assert all(t <= 3.0 for _, t in results), [t for _, t in results]


def test_material_override_changes_reading():
    # a stiffer soft ground reads harder: F = k * travel
    m = mission(patches=[{"name": "p", "area": {"box": [0.3, -1.5, 2.5, 1.5]}, "ground": "soft"}],
                materials={"soft": {"stiffness": 3000.0, "damping": 600.0}})
    rig = make_rig(m, seed=0)
    f, _ = probe(rig, (0.55, 0.0))
    rig.close()
    assert 0.0 <= collapsibility(f) < 0.35  # default soft (2000 N/m) reads ~0.4


def test_a_stance_on_soft_ground_reads_the_same_soft_ground_alike():
    # F = k * travel = 2000 N/m * 0.03 m = 60 N: C = 0.4 whatever the feet stand on (less the
    # ~2 mm the tip goes in before its force passes the contact threshold: C ~ 0.36). The press
    # unloads the feet nearest the tip; on soft ground they rise and the trunk with them, and
    # the joint's travel alone left the tip ~1.3 cm short: C 0.68-0.74 from the soft stance.
    readings = {}
    for stance, box in (("hard", [0.3, -1.5, 2.5, 1.5]), ("soft", [-1.0, -1.5, 2.5, 1.5])):
        m = mission(patches=[{"name": "p", "area": {"box": box}, "ground": "soft", "cover": "plants"}])
        rig = make_rig(m, seed=1)
        readings[stance] = [collapsibility(probe(rig, pt)[0]) for pt in POINTS]
        assert rig.fall() is None
        rig.close()
    for stance, cs in readings.items():
        assert all(0.3 <= c <= 0.45 for c in cs), (stance, cs)
    assert max(abs(a - b) for a, b in zip(readings["hard"], readings["soft"])) < 0.08, readings


def test_out_of_reach_faults_and_reach_honours_mission():
    from terraprobe.rig import ArmPhase

    m = mission(probing={"reach": [0.45, 0.75]})
    rig = make_rig(m)
    assert rig.arm_reach() == (0.45, 0.75)
    rig.arm_probe((1.2, 0.0))
    st = rig.arm_status()
    assert st.phase is ArmPhase.FAULT and "reach" in st.detail
    rig.arm_retract()
    rig.step(1.0)
    assert rig.arm_status().phase is ArmPhase.STOWED
    rig.close()


def test_phases_in_order_and_samples_stamped():
    from terraprobe.rig import ArmPhase

    rig = make_rig(mission())
    rig.arm_probe((0.6, 0.0))
    seen = []
    for _ in range(60):
        rig.step(0.05)
        ph = rig.arm_status().phase
        if not seen or seen[-1] is not ph:
            seen.append(ph)
    assert seen[:3] == [ArmPhase.AIMING, ArmPhase.PRESSING, ArmPhase.HOLDING]
    samples = rig.tip_samples(0.0)
    stamps = [s.stamp for s in samples]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    assert abs((stamps[1] - stamps[0]) - 1 / 240) < 1e-9  # one sample per physics step
    assert rig.arm_status().tip[2] < 0.05  # tip on the ground
    rig.close()
