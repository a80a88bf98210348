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


def params_model(component: "Component") -> type[pydantic.BaseModel] | None:
    """The factory's ``Params`` model, if it declares one."""
    model = getattr(component.factory, "Params", None)
    if isinstance(model, type) and issubclass(model, pydantic.BaseModel):
        return model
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
