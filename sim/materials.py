"""Ground-truth ground materials of the simulated world (DESIGN section 4 and 7).

A material is a contact compliance (pybullet ``contactStiffness`` N/m and ``contactDamping``
N s/m; ``None`` = pybullet's rigid contact) and a bearing capacity (N): the low-pass-filtered
load a crust tile of ``collapsible`` ground carries before it gives way. Capacity is enforced
only for ``collapsible`` ground (the crust); for the others it is informational.

How the defaults give the probe readings (paper Eq. 5, ``C = max(F_hard - F, 0) / F_hard``): the
arm presses ``PRESS_TRAVEL`` (0.03 m) past first contact, or until its force limit
(``1.1 * f_hard``) on rigid ground. Hence

* ``hard``: rigid, the motor limit is reached, F ~ 1.1 f_hard, C = 0 (far or sideways targets
  get a lower limit that keeps the robot's far feet down, see ``terraprobe.sim.arm``);
* ``soft``: F = k * 0.03 = 60 N with k = 2000 N/m, C ~ 0.4 (a foot at ~110 N sinks ~5 cm);
* ``collapsible``: rigid 0.2 m crust tiles over a 0.6 m void; a tile gives way at 50 N (below
  both the probe's press and a foot's stance load of ~100-130 N), so the probe reads a rise, a
  collapse and then nothing: C ~ 1;
* ``pit``: a hole with its floor at the patch ``depth`` (default 1.0 m): nothing within probe
  travel, C = 1.

A mission's ``materials:`` overrides any of the three numbers per material.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

#: Depth of the void under a collapsible crust (m) and the crust's thickness (m).
VOID_DEPTH = 0.6
CRUST_THICKNESS = 0.03
#: Crust tile side (m).
TILE_SIZE = 0.1
#: Side of one tile of the collapsible crust (m): two ground cells. Every tile is a pybullet body
#: that costs time on every physics step; at 0.1 m a 2 m x 7 m bush took six times the physics
#: time of the rest of the world, at 0.2 m a quarter of that.
CRUST_TILE_SIZE = 0.2
#: Default pit depth when a pit patch gives none (m).
PIT_DEPTH = 1.0


@dataclass(frozen=True)
class MaterialSpec:
    """Contact stiffness (N/m, None = rigid), damping (N s/m), bearing capacity (N)."""

    stiffness: float | None
    damping: float | None
    capacity: float


DEFAULT_MATERIALS: dict[str, MaterialSpec] = {
    "hard": MaterialSpec(None, None, math.inf),
    "soft": MaterialSpec(2000.0, 400.0, 400.0),
    "collapsible": MaterialSpec(None, None, 50.0),
    "pit": MaterialSpec(None, None, 0.0),
}


def resolve_materials(overrides: dict | None) -> dict[str, MaterialSpec]:
    """The default table with the mission's ``materials`` (name ->
    :class:`terraprobe.sim.mission_schema.MaterialParams`) laid over it."""
    table = dict(DEFAULT_MATERIALS)
    for name, params in (overrides or {}).items():
        base = table[name]
        given = {k: v for k, v in params.model_dump().items() if v is not None}
        spec = replace(base, **given)
        if spec.stiffness is not None and spec.damping is None:
            # pybullet needs both; a lightly damped spring for a 25 kg robot
            spec = replace(spec, damping=0.2 * spec.stiffness)
        table[name] = spec
    return table
