"""The base of every built-in behaviour: params, declared blackboard keys, thin service calls."""

from __future__ import annotations

from typing import Any, ClassVar

import py_trees
from pydantic import BaseModel, ConfigDict

from terraprobe.plugins_api import PluginContext, as_params
from terraprobe.calls import PluginCallError
from terraprobe.services import MissionServices

Status = py_trees.common.Status
READ = py_trees.common.Access.READ
WRITE = py_trees.common.Access.WRITE

#: Blackboard namespace of a mission built without a runner (``PluginContext.blackboard`` names
#: each runner's own); every key a behaviour declares lives under it.
NAMESPACE = "/mission"


class NoParams(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class InputsMemo:
    """One remembered answer and what it was computed from: the services' map ``version``, the
    robot state and an object by identity (a path). Behaviours ticked again before any of those
    changed repeat the answer instead of recomputing it."""

    def __init__(self) -> None:
        self._key: tuple | None = None
        self._obj: Any = None
        self.value: Any = None

    def holds(self, services: MissionServices, state: Any, obj: Any, *extra: Any) -> bool:
        """Whether the remembered answer was computed from exactly these inputs."""
        return self._key == (services.maps.version, id(obj), state, *extra) and self._obj is obj

    def remember(self, services: MissionServices, state: Any, obj: Any, value: Any, *extra: Any) -> None:
        self._key, self._obj, self.value = (services.maps.version, id(obj), state, *extra), obj, value

    def forget(self) -> None:
        self._key, self._obj, self.value = None, None, None


class MissionBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour that calls :class:`MissionServices` and declares its blackboard keys.

    Subclasses list the keys they read and write in ``reads`` / ``writes`` and implement
    ``update``. Runtime misses end in FAILURE with a ``feedback_message``; a plugin that raises
    or hangs aborts the mission (``services.abort``) with the plugin named.
    """

    Params: ClassVar[type[BaseModel]] = NoParams
    reads: ClassVar[tuple[str, ...]] = ()
    writes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str, params: BaseModel | dict | None, context: PluginContext):
        super().__init__(name=name)
        self.params: Any = as_params(self.Params, params)
        self.context = context
        self.bb = self.attach_blackboard_client(name=name, namespace=getattr(context, "blackboard", NAMESPACE))
        for key in self.reads:
            self.bb.register_key(key=key, access=READ)
        for key in self.writes:
            self.bb.register_key(key=key, access=WRITE)

    @property
    def services(self) -> MissionServices:
        return self.context.services

    def setup(self, **kwargs: Any) -> None:
        if self.context.services is None:
            raise RuntimeError(f"behaviour {self.name!r} needs a running mission (no services in its context); "
                               "a unit test gives it some with terraprobe.testing.make_context(make_services())")

    def fail(self, message: str) -> Status:
        self.feedback_message = message
        return Status.FAILURE

    def plugin_failed(self, exc: PluginCallError) -> Status:
        self.services.abort(str(exc))
        return self.fail(str(exc))

    def current_region(self) -> int | None:
        """The blackboard's ``region`` under its current id (regions merge as they grow); falls
        back to the region under the probe target (a behaviour that reads or writes it: a region
        re-seen from a new angle can come back under a new id); None when it is gone."""
        regions = self.services.mapper.regions
        rid = self.get("region")
        if rid is not None:
            resolved = regions.resolve(rid)
            if resolved is not None:
                return resolved
        target = self.get("target") if "target" in self.reads + self.writes else None
        if target is not None:
            found = int(regions.at(target.point))
            return found or None
        return None

    def get(self, key: str, default: Any = None) -> Any:
        """A blackboard value, or ``default`` when the key was never written."""
        try:
            return getattr(self.bb, key)
        except KeyError:
            return default
