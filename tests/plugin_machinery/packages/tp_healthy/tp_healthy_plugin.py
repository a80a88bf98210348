"""A well-behaved third-party plugin: one segmenter with parameters, a path planner, a behaviour."""

from typing import Annotated

import py_trees
from pydantic import BaseModel, ConfigDict, Field

from terraprobe.hookspecs import hookimpl


class HealthySegmenter:
    class Params(BaseModel):
        model_config = ConfigDict(extra="forbid", strict=True)
        gain: Annotated[float, Field(gt=0, le=2)] = 1.0

    def __init__(self, params, context):
        self.params = params


class StraightPlanner:
    def __init__(self, params, context):
        pass


def wave(name, params, context):
    return py_trees.behaviours.Success(name=name)


@hookimpl
def terraprobe_segmenters():
    return {"tp-healthy-seg": HealthySegmenter}


@hookimpl
def terraprobe_path_planners():
    return {"tp-straight": StraightPlanner}


@hookimpl
def terraprobe_behaviours():
    return {"tp-wave": wave}
