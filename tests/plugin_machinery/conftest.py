"""Fixtures that make the test plugin packages under ``packages/`` visible as installed
distributions: a ``*.dist-info`` folder (METADATA + entry_points.txt built from each package's
``pyproject.toml``) on a temporary ``sys.path`` entry, so ``importlib.metadata`` finds their
``terraprobe`` entry points; nothing is pip-installed and nothing outlives the test.
"""

import importlib
import sys
import tomllib
from pathlib import Path

import pytest

PACKAGES = Path(__file__).parent / "packages"


def _dist_info(site: Path, package: Path) -> dict:
    project = tomllib.loads((package / "pyproject.toml").read_text())["project"]
    name, version = project["name"], project["version"]
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    eps = project["entry-points"]
    lines = []
    for group, entries in eps.items():
        lines.append(f"[{group}]")
        lines += [f"{ep} = {target}" for ep, target in entries.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")
    (info / "top_level.txt").write_text("\n".join(m for m in project.get("py-modules", [])) + "\n")
    return project


@pytest.fixture
def install(tmp_path, monkeypatch):
    """``install("tp_healthy", ...)``: make those test distributions importable and discoverable."""
    modules: list[str] = []

    def _install(*names: str) -> None:
        site = tmp_path / "site"
        for name in names:
            package = PACKAGES / name
            _dist_info(site, package)
            monkeypatch.syspath_prepend(str(package))
            modules.append(f"{name}_plugin")
        monkeypatch.syspath_prepend(str(site))
        importlib.invalidate_caches()

    monkeypatch.delenv("TERRAPROBE_DISABLE_PLUGIN_AUTOLOAD", raising=False)
    yield _install
    for module in modules:
        sys.modules.pop(module, None)
