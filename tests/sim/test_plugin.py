"""The plugin registers without importing pybullet and validates its parameters."""

from __future__ import annotations

import subprocess
import sys

import pydantic
import pytest


def test_plugin_module_is_import_light():
    code = ("import sys, terraprobe.sim, terraprobe.sim.plugin as p; "
            "assert 'pybullet' not in sys.modules, 'pybullet imported'; "
            "print(sorted(p.terraprobe_rigs()))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "pybullet" in out.stdout


def test_params_forbid_unknown_keys():
    from terraprobe.sim.plugin import PybulletRigFactory

    assert PybulletRigFactory.Params().camera_width == 320
    with pytest.raises(pydantic.ValidationError):
        PybulletRigFactory.Params(camera_widht=10)


@pytest.mark.sim
def test_registered_through_the_plugin_manager():
    from terraprobe.plugin_manager import load_registry

    reg = load_registry()
    assert "pybullet" in reg.names("rig")
