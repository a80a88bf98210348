"""A second plugin with a hook terraprobe does not define: both must be reported."""

from terraprobe.hookspecs import hookimpl


@hookimpl
def terraprobe_rig():
    return {"tp-misspelt-rig": lambda params, context: object()}
