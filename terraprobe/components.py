"""Turning a registered name plus ``with:`` parameters into a live component.

This is the one place plugin calls are wrapped: a factory that raises, or returns nothing, becomes
a :class:`PluginError` naming the plugin and the call.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import pydantic

from terraprobe.errors import PluginError

from terraprobe.diagnostics import Locator, Problem, pydantic_problems

if TYPE_CHECKING:
    from terraprobe.plugin_manager import Component, Registry
    from terraprobe.plugins_api import PluginContext
    from terraprobe.schema import RigSections


def params_model(component: "Component") -> type[pydantic.BaseModel] | None:
    """The factory's ``Params`` model, if it declares one."""
    model = getattr(component.factory, "Params", None)
    if isinstance(model, type) and issubclass(model, pydantic.BaseModel):
        return model
    return None


def rig_sections(component: "Component", params: Mapping[str, Any] | None, registry: "Registry") -> "type[RigSections] | None":
    """The model of the mission keys a rig owns (:class:`terraprobe.schema.RigSections`), or
    None for a rig that owns none (a real robot).

    The rig's factory declares it as ``mission_sections``: the model itself, or a callable
    ``(params, registry) -> model | None`` for a rig whose keys depend on its ``with:`` mapping
    (``params``, unvalidated), such as a wrapper that runs in the world of the rig it wraps.
    Raises TypeError when the declaration is not such a model."""
    from terraprobe.schema import RigSections

    declared = getattr(component.factory, "mission_sections", None)
    if declared is None:
        return None
    if not (isinstance(declared, type) and issubclass(declared, pydantic.BaseModel)):
        if not callable(declared):
            raise TypeError(f"mission_sections is {type(declared).__name__}, expected a RigSections model or a callable")
        declared = declared(dict(params or {}), registry)
        if declared is None:
            return None
    if not (isinstance(declared, type) and issubclass(declared, RigSections)):
        raise TypeError(f"mission_sections gave {declared!r}, expected a subclass of terraprobe.schema.RigSections")
    return declared


def segmenter_classes(component: "Component") -> tuple[str, ...] | None:
    """The class names a segmenter labels (its factory's ``classes``, index 0 the "no class"
    ``none``), or None when it declares none."""
    declared = getattr(component.factory, "classes", None)
    if isinstance(declared, (tuple, list)) and declared and all(isinstance(c, str) for c in declared):
        return tuple(declared)
    return None


def validate_params(
    component: "Component",
    raw: Mapping[str, Any] | None,
    locator: "Locator | None" = None,
    loc: Sequence[str | int] = (),
    base_dir: str | None = None,
) -> tuple[Any, list["Problem"]]:
    """Validate ``with:`` against the component's ``Params``; return (params, problems).

    ``base_dir`` (the mission file's folder) reaches the model as pydantic validation context,
    so parameters that name files resolve next to the mission.
    """

    locator = locator or Locator(f"{component.kind} {component.name!r}")
    raw = dict(raw or {})
    model = params_model(component)
    if model is None:
        if raw:
            key = next(iter(raw))
            return None, [locator.problem(tuple(loc) + (key,), f"{component.kind} {component.name!r} takes no parameters, found {key!r}")]
        return {}, []
    try:
        return model.model_validate(raw, context={"base_dir": base_dir}), []
    except pydantic.ValidationError as exc:
        return None, pydantic_problems(exc, locator, tuple(loc), model)
    except Exception as exc:  # a broken Params model is the plugin's fault: name it, no traceback
        return None, [locator.problem(tuple(loc), f"plugin {component.plugin!r} ({component.distribution}): {component.kind} {component.name!r} failed to validate its parameters: {type(exc).__name__}: {exc}")]


def create(
    registry: "Registry",
    kind: str,
    name: str,
    raw_params: Mapping[str, Any] | None,
    context: "PluginContext",
    *args: Any,
) -> Any:
    """Build component ``name`` of ``kind``; every failure is a PluginError naming the plugin."""
    from terraprobe.errors import MissionError

    component = registry.get(kind, name)
    params, problems = validate_params(component, raw_params, base_dir=context.base_dir)
    if problems:
        raise MissionError(problems)
    label = f"{component.plugin}:{kind} {name!r}"
    try:
        made = component.factory(*args, params, context)
    except PluginError:
        raise
    except Exception as exc:
        raise PluginError(label, "its factory", f"{type(exc).__name__}: {exc}") from exc
    if made is None:
        raise PluginError(label, "its factory", "returned None")
    return made
