import json
import subprocess
import sys

import pytest
from pydantic import ValidationError

from terraprobe.plugins import segmenters


def test_hook_registers_three_segmenters():
    reg = segmenters.terraprobe_segmenters()
    assert set(reg) == {"oracle", "hsv", "learned"}
    for factory in reg.values():
        assert hasattr(factory, "Params")


def test_registry_lists_them():
    from terraprobe.plugin_manager import load_registry

    names = load_registry(autoload=False).names("segmenter")
    assert {"oracle", "hsv", "learned"} <= set(names)


def test_import_pulls_in_neither_torch_nor_cv2():
    code = (
        "import sys, json, terraprobe.plugins.segmenters as s; s.terraprobe_segmenters();"
        "print(json.dumps(['torch' in sys.modules, 'cv2' in sys.modules]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == [False, False]


@pytest.mark.parametrize("name", ["oracle", "hsv", "learned"])
def test_params_forbid_unknown_keys(name):
    factory = segmenters.terraprobe_segmenters()[name]
    with pytest.raises(ValidationError):
        factory.Params(no_such_key=1)


def test_hsv_params_validate_ranges():
    with pytest.raises(ValidationError):
        segmenters.HsvParams(plants_min_saturation=1.5)
    with pytest.raises(ValidationError):
        segmenters.HsvParams(texture_window=4)  # must be odd
