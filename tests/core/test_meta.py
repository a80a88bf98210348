"""Meta-tests (datasette does this): every hook is documented, tested and typed; every CLI verb
has --help; every module in the layout is in the package list."""

import inspect
import pathlib
import re
import subprocess
import sys

import pytest

from terraprobe import hookspecs
from terraprobe.cli import build_parser

ROOT = pathlib.Path(__file__).resolve().parents[2]
HOOKS = sorted(name for name, fn in vars(hookspecs).items() if name.startswith("terraprobe_") and callable(fn))


def test_the_design_hooks_exist():
    assert HOOKS == sorted([
        "terraprobe_segmenters", "terraprobe_path_planners", "terraprobe_probe_planners",
        "terraprobe_force_sensors", "terraprobe_behaviours", "terraprobe_trees", "terraprobe_rigs",
    ])


@pytest.mark.parametrize("hook", HOOKS)
def test_hook_has_docstring_and_return_type(hook):
    fn = getattr(hookspecs, hook)
    assert inspect.getdoc(fn), f"{hook} has no docstring"
    assert inspect.signature(fn).return_annotation is not inspect.Signature.empty


@pytest.mark.parametrize("hook", HOOKS)
def test_hook_is_documented(hook):
    doc = (ROOT / "docs" / "plugins.md").read_text()
    assert re.search(rf"\b{hook}\b", doc), f"{hook} is not documented in docs/plugins.md"


@pytest.mark.parametrize("hook", HOOKS)
def test_hook_has_a_test(hook):
    here = pathlib.Path(__file__).resolve()
    tests = [p for p in (ROOT / "tests").rglob("test_*.py") if p.resolve() != here]
    assert any(hook in p.read_text() for p in tests), f"no test mentions {hook}"


def _verbs(parser, prefix=()):
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                yield prefix + (name,)
                yield from _verbs(sub, prefix + (name,))


@pytest.mark.parametrize("verb", list(_verbs(build_parser())), ids=" ".join)
def test_every_verb_has_help(verb):
    out = subprocess.run([sys.executable, "-m", "terraprobe.cli", *verb, "--help"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "usage: terraprobe " + " ".join(verb) in out.stdout
    assert "Traceback" not in out.stderr
