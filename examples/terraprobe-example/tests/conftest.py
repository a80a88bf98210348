"""What the example's tests share: a registry with this plugin in it, installed or not."""

from __future__ import annotations

from pathlib import Path

import pytest

from terraprobe.plugin_manager import load_registry
from terraprobe_example import plugin

#: The example's missions (not packaged: they are the tests' and the docs').
MISSIONS = Path(__file__).resolve().parents[1] / "missions"


@pytest.fixture(scope="session")
def registry():
    """The built-ins plus this plugin, handed in directly (no entry points, so whatever else is
    installed does not matter)."""
    return load_registry(autoload=False, plugins=[plugin])


@pytest.fixture(scope="session")
def missions() -> Path:
    return MISSIONS
