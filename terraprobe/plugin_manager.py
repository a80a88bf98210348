"""Loading plugins and collecting what they register.

Built-in plugins are listed in :data:`DEFAULT_PLUGINS` by module name and load through exactly
the same function as third-party entry points (pytest's ``default_plugins``). There is no
module-global manager: call :func:`load_registry` (or :func:`make_plugin_manager`) when needed.
A plugin that fails to import, raises in a hook or returns the wrong type is recorded in
``Registry.problems`` by name; the others still load.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import pluggy

from terraprobe import hookspecs
from terraprobe.errors import PluginError

#: Built-in plugin modules, registered like third-party ones.
DEFAULT_PLUGINS: tuple[str, ...] = (
    "terraprobe.plugins.segmenters",
    "terraprobe.plugins.planners",
    "terraprobe.plugins.sensors",
    "terraprobe.plugins.rigs",
    "terraprobe.behaviours",
    "terraprobe.sim.plugin",
)

#: Entry-point group third-party distributions register under.
ENTRY_POINT_GROUP = "terraprobe"

#: Set to 1 to load only the built-ins.
DISABLE_AUTOLOAD_ENV = "TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD"

#: Component kind -> the hook that registers it.
KINDS: dict[str, str] = {
    "segmenter": "terraprobe_segmenters",
    "path_planner": "terraprobe_path_planners",
    "probe_planner": "terraprobe_probe_planners",
    "force_sensor": "terraprobe_force_sensors",
    "behaviour": "terraprobe_behaviours",
    "tree": "terraprobe_trees",
    "rig": "terraprobe_rigs",
}


@dataclass(frozen=True)
class Component:
    """One registered factory: its kind, name, the plugin and distribution that provide it."""

    kind: str
    name: str
    factory: Callable[..., Any]
    plugin: str
    distribution: str


@dataclass(frozen=True)
class LoadProblem:
    """A plugin that could not be loaded or whose hook failed."""

    plugin: str
    distribution: str
    call: str
    message: str

    def __str__(self) -> str:
        return f"plugin {self.plugin!r} ({self.distribution}) failed in {self.call}: {self.message}"


@dataclass
class Registry:
    """Every component by kind and name, plus the problems met while loading."""

    components: dict[str, dict[str, Component]] = field(
        default_factory=lambda: {kind: {} for kind in KINDS}
    )
    problems: list[LoadProblem] = field(default_factory=list)

    def names(self, kind: str) -> list[str]:
        """Registered names of one kind, sorted."""
        return sorted(self.components[kind])

    def get(self, kind: str, name: str) -> Component:
        """The component, or a :class:`PluginError` that lists the names there are."""
        try:
            return self.components[kind][name]
        except KeyError:
            raise PluginError(name, f"lookup of {kind}", unknown_name_message(name, self.names(kind))) from None

    def all(self) -> list[Component]:
        """Every component, ordered by kind then name."""
        return [self.components[k][n] for k in KINDS for n in self.names(k)]


def unknown_name_message(name: str, known: list[str]) -> str:
    """'expected one of ..., found NAME (did you mean X?)'."""
    close = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    listed = ", ".join(known) if known else "(none registered)"
    return f"expected one of: {listed}; found {name!r}{hint}"


#: The distribution reported for a plugin handed to :func:`load_registry` directly.
NOT_INSTALLED = "(not installed)"


def make_plugin_manager(
    autoload: bool | None = None, plugins: Sequence[Any] = ()
) -> tuple[pluggy.PluginManager, list[LoadProblem], dict[str, str]]:
    """A fresh manager with the built-ins, then ``plugins`` (modules or objects with hook
    implementations, registered under their ``__name__``: a test registers the plugin it tests
    without installing it), then (unless disabled) the entry-point plugins. An entry point that
    loads an object already registered is skipped.

    Returns the manager, the problems met while importing, and plugin name -> distribution.
    """
    if autoload is None:
        autoload = os.environ.get(DISABLE_AUTOLOAD_ENV, "") not in ("1", "true", "yes")
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    problems: list[LoadProblem] = []
    dists: dict[str, str] = {}
    loaders: list[tuple[str, str, Callable[[], Any]]] = [
        (module, "terraprobe", lambda m=module: importlib.import_module(m)) for module in DEFAULT_PLUGINS
    ]
    for plugin in plugins:
        name = getattr(plugin, "__name__", None) or type(plugin).__name__
        loaders.append((name, NOT_INSTALLED, lambda p=plugin: p))
    if autoload:
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            dist = ep.dist.name if ep.dist is not None else "unknown"
            loaders.append((ep.name, dist, ep.load))
    for name, dist, load in loaders:
        if pm.has_plugin(name):
            continue
        try:
            plugin = load()
            if pm.is_registered(plugin):  # handed in directly and installed too: once is enough
                continue
            pm.register(plugin, name=name)
        except Exception as exc:  # a broken plugin must not take the others down
            problems.append(LoadProblem(name, dist, "import", f"{type(exc).__name__}: {exc}"))
            continue
        dists[name] = dist
    while True:  # check_pending names one bad plugin at a time: drop each, check the rest again
        try:
            pm.check_pending()
        except pluggy.PluginValidationError as exc:
            plugin_name = pm.get_name(exc.plugin) or "?"
            problems.append(LoadProblem(plugin_name, dists.get(plugin_name, "?"), "check_pending", str(exc)))
            pm.unregister(exc.plugin)
            continue
        break
    return pm, problems, dists


def load_registry(autoload: bool | None = None, plugins: Sequence[Any] = ()) -> Registry:
    """Load every plugin and call every hook, one implementation at a time (``plugins``: see
    :func:`make_plugin_manager`)."""
    pm, problems, dists = make_plugin_manager(autoload, plugins)
    registry = Registry(problems=list(problems))
    for kind, hook_name in KINDS.items():
        hook = getattr(pm.hook, hook_name)
        # pluggy calls the last registered first; walk in registration order so built-ins win.
        for impl in reversed(hook.get_hookimpls()):
            plugin_name = impl.plugin_name
            dist = dists.get(plugin_name, "?")
            try:
                result = impl.function()
            except Exception as exc:
                registry.problems.append(LoadProblem(plugin_name, dist, hook_name, f"{type(exc).__name__}: {exc}"))
                continue
            if result is None:
                continue
            if not isinstance(result, Mapping):
                registry.problems.append(
                    LoadProblem(plugin_name, dist, hook_name, f"returned {type(result).__name__}, expected a mapping of name -> factory")
                )
                continue
            for name, factory in result.items():
                if not isinstance(name, str) or not callable(factory):
                    registry.problems.append(
                        LoadProblem(plugin_name, dist, hook_name, f"entry {name!r} is not a name -> callable factory")
                    )
                    continue
                existing = registry.components[kind].get(name)
                if existing is not None:
                    registry.problems.append(
                        LoadProblem(plugin_name, dist, hook_name, f"{kind} {name!r} is already registered by {existing.plugin!r}; ignored")
                    )
                    continue
                registry.components[kind][name] = Component(kind, name, factory, plugin_name, dist)
    return registry
