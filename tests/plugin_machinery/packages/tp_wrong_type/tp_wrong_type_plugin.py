"""A plugin whose hooks return the wrong types."""

from pydantic import BaseModel

from terraprobe.hookspecs import hookimpl


class BadParamsSensor:
    class Params(BaseModel):
        sensitivity: "UndefinedType"  # noqa: F821 - never defined: the model cannot validate

    def __init__(self, params, context):
        pass


@hookimpl
def terraprobe_segmenters():
    return ["not", "a", "mapping"]


@hookimpl
def terraprobe_probe_planners():
    return {"tp-not-callable": 42, 7: lambda params, context: object()}


@hookimpl
def terraprobe_force_sensors():
    return {"tp-bad-params": BadParamsSensor}
