"""The mission benchmark's policies: each a registered tree plus documented ``--set`` overrides,
so ``terraprobe run MISSION --set ...`` reproduces any single run of a batch.

=============== ==================================================================================
``default``     the paper's method: probe questionable regions, plan around what would collapse
``vision-only`` the paper's "without probing": plants and water are trusted at their semantic score
``geometry-only`` no semantics and no probing: slope and roughness only (no class has a score or
                is questionable, so plants and water read as the ground their depth shows)
``periodic``    prior work: probe every 2 m along the path whatever the camera sees, trust vision
                in between
``oracle``      true labels and every region's true collapsibility as soon as it is mapped: the
                best path a robot with this camera could walk
=============== ==================================================================================
"""

from __future__ import annotations

#: Overrides every batch run gets: the camera renders in the run's own process (a pool or Dask
#: worker is one process a run; Dask workers are daemonic and cannot fork a renderer). The
#: frames are the same either way, so the overrides below reproduce a run without it too.
BATCH_OVERRIDES: tuple[str, ...] = ("plugins.rig.with.camera_processes=0",)

POLICIES: dict[str, tuple[str, ...]] = {
    "default": ("tree=default",),
    "vision-only": ("tree=vision-only",),
    "geometry-only": ("tree=vision-only", "terrain.semantic_traversability={}", "probing.questionable=[]"),
    "periodic": ("tree=periodic",),
    "oracle": ("tree=oracle", "plugins.segmenter.use=oracle"),
}


def policy_overrides(name: str) -> tuple[str, ...]:
    """The ``--set`` overrides of policy ``name`` (``tree=...`` included)."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; expected one of {', '.join(POLICIES)}")
    return POLICIES[name]


def reproduce_command(mission_path: str, policy: str, out_dir: str) -> str:
    """The ``terraprobe run`` command line that repeats one batch run."""
    sets = " ".join(f"--set '{o}'" for o in (*policy_overrides(policy), *BATCH_OVERRIDES))
    return f"terraprobe run {mission_path} {sets} --out {out_dir}"
