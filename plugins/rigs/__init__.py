"""Built-in rig wrappers (``faulty``), registered through the same hook a third-party rig uses."""

from __future__ import annotations

from terraprobe.hookspecs import hookimpl
from terraprobe.plugins.rigs.faulty import FaultyRig, FaultyRigParams

__all__ = ["FaultyRig", "FaultyRigParams"]


@hookimpl
def terraprobe_rigs():
    return {"faulty": FaultyRig}
