"""A plugin whose import fails (a missing dependency)."""

raise ImportError("tp_broken_import needs the package 'no-such-dependency'")
