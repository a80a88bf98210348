"""Built-in py_trees behaviours and named trees (registered like any third-party plugin)."""

from __future__ import annotations

from terraprobe.hookspecs import hookimpl


@hookimpl
def terraprobe_behaviours():
    from terraprobe.behaviours.baselines import PeriodicProbePoint, RevealTruth
    from terraprobe.behaviours.conditions import ArmStowed, FootprintSafe, GoalReached, HasPath, RegionUnprobed
    from terraprobe.behaviours.motion import Approach, FollowPath, Pause, Resume, Stop
    from terraprobe.behaviours.perception import DetectQuestionable, Perceive
    from terraprobe.behaviours.planning import PlanPath, SelectProbePoint
    from terraprobe.behaviours.probing import AvoidRegion, EstimateCollapsibility, Probe, RetractArm, UpdateMap
    from terraprobe.behaviours.recovery import BackUp, NoProgress

    return {
        "perceive": Perceive,
        "detect-questionable": DetectQuestionable,
        "plan-path": PlanPath,
        "select-probe-point": SelectProbePoint,
        "approach": Approach,
        "pause": Pause,
        "probe": Probe,
        "estimate-collapsibility": EstimateCollapsibility,
        "update-map": UpdateMap,
        "retract-arm": RetractArm,
        "avoid-region": AvoidRegion,
        "resume": Resume,
        "follow-path": FollowPath,
        "stop": Stop,
        "no-progress": NoProgress,
        "back-up": BackUp,
        "goal-reached": GoalReached,
        "has-path": HasPath,
        "footprint-safe": FootprintSafe,
        "arm-stowed": ArmStowed,
        "region-unprobed": RegionUnprobed,
        "periodic-probe-point": PeriodicProbePoint,
        "reveal-truth": RevealTruth,
    }


@hookimpl
def terraprobe_trees():
    from terraprobe.behaviours.trees import TREES

    return dict(TREES)
