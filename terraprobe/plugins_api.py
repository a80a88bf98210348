"""What a plugin's factories receive and what the components they build must provide.

The abstract classes here are the protocol the core calls. Subclassing them is the easiest way
to satisfy it, but any object with the same methods works.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from pydantic import BaseModel

from terraprobe.types import ForceSample, Path, RGBDFrame, Segmentation

if TYPE_CHECKING:
    from terraprobe.rig import Rig
    from terraprobe.schema import Mission
    from terraprobe.terrain import Costmap


P = TypeVar("P", bound=BaseModel)


def as_params(model: type[P], params: P | Mapping[str, Any] | None) -> P:
    """``params`` as an instance of ``model``: a factory may be handed the validated model (the
    runner does so), a plain mapping (direct use from Python) or nothing (all defaults)."""
    if isinstance(params, model):
        return params
    return model.model_validate(dict(params or {}))


@dataclass
class PluginContext:
    """Everything a factory may need besides its own parameters.

    ``rng`` is seeded from the mission's seed, so every random choice a plugin makes is
    reproducible. ``rig`` is None while a mission is only validated. ``clock`` returns mission time
    (s). ``services`` holds the live mission components behaviours call (the terrain mapper,
    planners, sensor; see :class:`terraprobe.services.MissionServices`), None outside a run.
    """

    mission: "Mission"
    seed: int = 0
    rig: "Rig | None" = None
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    clock: Callable[[], float] = field(default=lambda: 0.0)
    services: Any = None
    base_dir: str | None = None  # the mission file's folder: relative file parameters resolve here
    #: The blackboard namespace of this mission's keys: each runner has its own, so several
    #: missions can live (and tick) in one process without seeing each other's keys.
    blackboard: str = "/mission"
    #: The plugin registry the mission was loaded with, so a plugin can build another by name
    #: (the ``faulty`` force sensor wraps any backend); None outside a run.
    registry: Any = None
    extras: dict[str, Any] = field(default_factory=dict)


class Segmenter(ABC):
    """Labels every pixel of a frame with a class index into ``classes``.

    ``classes`` (index 0 the "no class" ``none``) set on the factory (the class) as well lets
    the loader check a mission's class names (``terrain.semantic_traversability``,
    ``probing.questionable``) against it; a factory without it is checked against
    :data:`terraprobe.types.SEMANTIC_CLASSES`."""

    classes: tuple[str, ...]
    #: Hz: the most frames a second it is asked to segment (a network slower than the camera);
    #: ``perceive`` segments and maps one frame in each ``1 / rate_hz`` s slot of the mission
    #: clock and leaves the others out. ``None``: every frame the camera delivers.
    rate_hz: float | None = None

    @abstractmethod
    def segment(self, frame: RGBDFrame) -> Segmentation:
        """Return a label image of the frame's size (uint8 indices into ``self.classes``)."""


def rate_slot(segmenter: Any, stamp: float) -> int | None:
    """The ``1 / rate_hz`` s slot of the mission clock a frame stamped ``stamp`` (s) falls in
    for ``segmenter`` (:attr:`Segmenter.rate_hz`), or None when it takes every frame: of the
    frames in one slot, the first is segmented and mapped, the rest left out. A stamp within
    1 us below a slot's start counts in it (a 5 Hz camera's 0.6 s capture computed as 0.59999...)."""
    rate = getattr(segmenter, "rate_hz", None)
    return None if rate is None else int(np.floor(float(stamp) * float(rate) + 1e-6))


class PathPlanner(ABC):
    """Plans over a costmap; raises :class:`terraprobe.errors.NoPathError` when walled in."""

    @abstractmethod
    def plan(
        self, costmap: "Costmap", start: tuple[float, float], goal: tuple[float, float]
    ) -> Path:
        """A path from ``start`` to ``goal`` (map frame, m) that never enters a lethal cell."""


@dataclass(frozen=True)
class ProbeTarget:
    """Where to press the probe (``point``, map frame m) and where to stand to do it."""

    point: tuple[float, float]
    stand: tuple[float, float]  # m, base position from which ``point`` lies in reach
    distance: float  # m, from the robot's current position to ``stand``


class ProbePlanner(ABC):
    """Chooses a probe point for a questionable region (paper 5.3)."""

    @abstractmethod
    def plan(
        self,
        region_cells: np.ndarray,
        robot: tuple[float, float],
        reach: tuple[float, float],
        costmap: "Costmap",
    ) -> ProbeTarget:
        """``region_cells``: (N, 2) cell centres of the region (m). ``reach``: the arm's band of
        horizontal distances from the base (m). Raise NoProbePointError when none fits."""


class ForceSensor(ABC):
    """A stream of stamped normal-force samples from the probe tip."""

    @abstractmethod
    def start(self, now: float) -> None:
        """Begin a measurement at mission time ``now`` (s); forget earlier samples."""

    @abstractmethod
    def poll(self, now: float) -> list[ForceSample]:
        """The samples taken since the last poll, up to ``now`` (s)."""

    @abstractmethod
    def stop(self) -> None:
        """End the measurement."""
