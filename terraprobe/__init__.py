"""terraprobe: safe legged-robot navigation over terrain that vision cannot judge.

Probe questionable ground with a force-sensing arm, turn the force into collapsibility
(Haddeler et al. 2022, Eq. 5), fuse it with geometry and semantics into traversability
grid maps, and plan around what would collapse.
"""

__version__ = "0.1.0"

#: Version of the plugin API (hook names and factory protocol, see docs/plugins.md).
PLUGIN_API_VERSION = 1
