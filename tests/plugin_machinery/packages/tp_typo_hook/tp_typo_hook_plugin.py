"""A plugin that implements a hook terraprobe does not define (a typo)."""

from terraprobe.hookspecs import hookimpl


@hookimpl
def terraprobe_segmentrs():
    return {"tp-typo-seg": lambda params, context: object()}
