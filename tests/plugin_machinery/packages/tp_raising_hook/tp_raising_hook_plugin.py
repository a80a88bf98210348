"""A plugin whose segmenter hook raises; its path-planner hook still works."""

from terraprobe.hookspecs import hookimpl


def _planner(params, context):
    return object()


@hookimpl
def terraprobe_segmenters():
    raise RuntimeError("segmenter hook exploded")


@hookimpl
def terraprobe_path_planners():
    return {"tp-raising-ok": _planner}
