"""Fixtures shared across the test folders."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "terraprobe-example"


@pytest.fixture(scope="session")
def example_installed() -> Path:
    """The third-party example package, pip-installed (editable, no dependencies) into this
    environment once per session, as a user would install it; skips where pip cannot."""
    if importlib.util.find_spec("pip") is None or importlib.util.find_spec("setuptools") is None:
        pytest.skip("pip and setuptools are needed to install the example package")
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-input", "-q", "-e", str(EXAMPLE)],
        capture_output=True, text=True, timeout=300,
    )
    if install.returncode != 0 and ("No matching distribution" in install.stderr or "network" in install.stderr.lower()):
        pytest.skip(f"pip could not install offline: {install.stderr[-300:]}")
    assert install.returncode == 0, install.stderr
    importlib.invalidate_caches()
    return EXAMPLE
