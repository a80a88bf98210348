"""Named trees, written in the mission's inline tree syntax (DESIGN section 4).

``default`` is the paper's pipeline: perceive, plan, and when a questionable region of unknown
collapsibility lies ahead, approach it, pause, probe, estimate C, update the map and replan; else
follow the path. ``vision-only`` is the same without probing (the paper's "without probing"):
it trusts what the camera sees. ``cautious`` never probes and never enters questionable ground.
``periodic`` and ``oracle`` are the mission benchmark's baselines (docs/benchmark.md): probing
every 2 m along the path whatever the camera sees, trusting it in between; and planning on the
true collapsibility of every region the map holds, which no real robot knows.
"""

from __future__ import annotations

from typing import Any


#: m: the default tree gives up on a region only once its unprobed ground is this close: the
#: arm's reach (0.7 m) and the footprint (0.3 m) plus 0.5 m, about where the footprint check
#: stops the robot before it. Farther, the camera has seen little of it and a stand may yet fit.
DEFER_GIVE_UP_M = 1.5


def _retries(context: Any) -> int:
    """``probing.retries`` of the mission the tree is built for (2 without one)."""
    mission = getattr(context, "mission", None)
    return int(getattr(getattr(mission, "probing", None), "retries", 2))


def _probing(timeout_s: float = 20.0, retries: int = 2) -> dict[str, Any]:
    return {
        "sequence": "probe-questionable",
        "children": [
            "detect-questionable",
            {
                "selector": "probe-or-avoid",
                "memory": True,
                "children": [
                    {
                        "sequence": "probing",
                        "children": [
                            "select-probe-point",
                            {"timeout": "approach-timeout", "duration": 90.0, "child": "approach"},
                            # closer now, the camera sees more of the region: choose again, inside it
                            {"behaviour": "select-probe-point", "name": "refine-probe-point"},
                            {"timeout": "final-approach-timeout", "duration": 30.0, "child": {"behaviour": "approach", "name": "final-approach"}},
                            "pause",
                            # a press the checks do not believe is made again, then given up on
                            {"retry": "press-again", "attempts": retries + 1, "child": {
                                "sequence": "press", "children": [
                                    {"timeout": "probe-timeout", "duration": timeout_s, "child": "probe"},
                                    "estimate-collapsibility",
                                ]}},
                            "update-map",
                            "retract-arm",
                            "resume",
                        ],
                    },
                    {"sequence": "give-up", "children": [
                        "retract-arm", {"behaviour": "avoid-region", "with": {"defer_beyond": DEFER_GIVE_UP_M}}, "resume"]},
                ],
            },
        ],
    }


#: Nav2's progress checker and back-up recovery: a robot that has not moved 0.5 m in 15 s
#: (probing and lost frames aside) walks back 0.8 m along its own trail, so the camera sees the
#: ground before its feet, and tries again; the fourth stall at one place ends ``stuck``.
RECOVER = {"failure_is_success": "recover-if-stalled", "child": {
    "sequence": "recover", "memory": True, "children": ["no-progress", "back-up"]}}


def _mission(follow: Any, probing: bool, retries: int = 2) -> dict[str, Any]:
    act: list[Any] = [_probing(retries=retries), follow] if probing else [follow]
    return {
        "selector": "mission",
        "children": [
            {"sequence": "arrive", "children": ["goal-reached", "stop"]},
            {
                "sequence": "navigate",
                "memory": False,
                "children": [
                    "perceive",
                    RECOVER,
                    "plan-path",
                    {"selector": "probe-or-follow", "children": act} if probing else follow,
                ],
            },
        ],
    }


def default_tree(params: Any = None, context: Any = None) -> dict[str, Any]:
    """The paper's navigation with terrain probing."""
    return _mission("follow-path", probing=True, retries=_retries(context))


def vision_only_tree(params: Any = None, context: Any = None) -> dict[str, Any]:
    """Perception and planning without probing: questionable ground is trusted (and may fall)."""
    return _mission({"behaviour": "follow-path", "with": {"trust_vision": True}}, probing=False)


def cautious_tree(params: Any = None, context: Any = None) -> dict[str, Any]:
    """Never probes and never enters questionable ground: plans around it or ends ``no_path``."""
    tree = _mission("follow-path", probing=False)
    nav = tree["children"][1]["children"]
    nav.insert(3, {"failure_is_success": "avoid-all", "child": {"sequence": "avoid-questionable", "children": ["detect-questionable", "avoid-region"]}})
    return tree


def periodic_tree(params: Any = None, context: Any = None) -> dict[str, Any]:
    """Probe every 2 m along the path (the prior work the paper contrasts with); trust vision
    between probes. A probe landing in a region fuses its C into that region; one on plain
    ground only records the reading."""
    probe = {
        "sequence": "periodic-probe",
        "children": [
            "periodic-probe-point",
            {"timeout": "approach-timeout", "duration": 30.0, "child": "approach"},
            "pause",
            {"timeout": "probe-timeout", "duration": 20.0, "child": "probe"},
            "estimate-collapsibility",
            {"failure_is_success": "apply-if-region", "child": "update-map"},
            "retract-arm",
            "resume",
        ],
    }
    follow = {"behaviour": "follow-path", "with": {"trust_vision": True}}
    tree = _mission(follow, probing=False)
    nav = tree["children"][1]["children"]
    nav[-1] = {"selector": "probe-or-follow", "children": [probe, follow]}
    return tree


def oracle_tree(params: Any = None, context: Any = None) -> dict[str, Any]:
    """Plan on the true collapsibility of every region as soon as the map holds it (simulated
    rigs only): the best path a robot with this camera could take, the benchmark's reference."""
    tree = _mission("follow-path", probing=False)
    tree["children"][1]["children"].insert(2, "reveal-truth")
    return tree


TREES = {
    "default": default_tree,
    "vision-only": vision_only_tree,
    "cautious": cautious_tree,
    "periodic": periodic_tree,
    "oracle": oracle_tree,
}
