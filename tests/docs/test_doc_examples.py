"""Every example in docs/*.md runs.

* Each fenced block tagged ```python is run as a script, in a subprocess with the venv's Python,
  in a fresh temporary folder (so files it writes land there), with a timeout. A block whose
  first line is ``# not run`` is skipped: keep that marker for blocks that need the network or a
  GPU, or take minutes.
* In each ```console / ```bash block, every line starting ``$ terraprobe validate``,
  ``$ terraprobe tree``, ``$ terraprobe plugins`` or ``$ terraprobe bench generate`` is run with bash (``pipefail`` on, the venv's
  ``bin`` first on ``PATH``) in a fresh temporary folder that links the repository's
  ``missions/`` and ``examples/`` (so ``missions/...`` paths and bundled names both work, and a
  redirect like ``> tree.dot`` writes nothing into the checkout); it must exit 0. Other lines are
  not run.

Test ids are ``<doc file>:<block number>``, counting every fenced block of the file from 0, and
for commands also the line: ``cli.md:12:$ terraprobe tree ...``.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
_VENV_PYTHON = ROOT / ".venv" / "bin" / "python"
#: The venv's interpreter (not resolved: a venv's python is a symlink that must stay one).
PYTHON = str(_VENV_PYTHON) if _VENV_PYTHON.exists() else sys.executable
BIN = str(Path(PYTHON).parent)

PYTHON_TIMEOUT_S = 60  # each runnable block is meant to finish in < 20 s; this is the hard stop
COMMAND_TIMEOUT_S = 60
SKIP_MARKER = "# not run"
RUN_COMMANDS = ("terraprobe validate", "terraprobe tree", "terraprobe plugins", "terraprobe bench generate")
#: A block that mentions one of these drives the pybullet rig: marked ``sim``, skipped without pybullet.
SIM_WORDS = ("terraprobe.sim", "MissionRunner", "render_frames", "training import train")

_FENCE = re.compile(r"^(?P<fence>`{3,})(?P<info>[^\n`]*)\n(?P<body>.*?)^(?P=fence)[ \t]*$", re.S | re.M)


def _blocks(path: Path) -> list[tuple[int, str, str]]:
    """(block number, language, body) of every fenced block of a Markdown file, in order."""
    text = path.read_text(encoding="utf-8")
    out = []
    for n, m in enumerate(_FENCE.finditer(text)):
        info = m.group("info").strip()
        lang = info.split()[0].lower() if info else ""
        out.append((n, lang, m.group("body")))
    return out


def _collect():
    python, commands = [], []
    for path in sorted(DOCS.glob("*.md")):
        for n, lang, body in _blocks(path):
            block_id = f"{path.name}:{n}"
            if lang == "python":
                first = body.lstrip("\n").splitlines()[0].strip() if body.strip() else ""
                marks = [pytest.mark.skip(reason=f"{block_id} is marked '{SKIP_MARKER}'")] if first.startswith(SKIP_MARKER) else []
                if any(word in body for word in SIM_WORDS):
                    marks.append(pytest.mark.sim)  # the project's marker for real pybullet physics
                    if importlib.util.find_spec("pybullet") is None:
                        marks.append(pytest.mark.skip(reason=f"{block_id} needs pybullet (pip install 'terraprobe[sim]')"))
                python.append(pytest.param(path, n, body, id=block_id, marks=marks))
            elif lang in ("console", "bash", "shell", "sh"):
                for line in body.splitlines():
                    stripped = line.strip()
                    if stripped.startswith("$ ") and stripped[2:].lstrip().startswith(RUN_COMMANDS):
                        command = stripped[2:].strip()
                        commands.append(pytest.param(path, n, command, id=f"{block_id}:$ {command}"))
    return python, commands


PYTHON_BLOCKS, COMMANDS = _collect()


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = BIN + os.pathsep + env.get("PATH", "")
    env.setdefault("MPLBACKEND", "Agg")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def _report(what: str, result: subprocess.CompletedProcess) -> str:
    return (f"{what} exited {result.returncode}\n--- stdout ---\n{result.stdout[-4000:]}"
            f"\n--- stderr ---\n{result.stderr[-6000:]}")


def test_docs_have_examples():
    assert DOCS.is_dir(), f"{DOCS} is missing"
    assert PYTHON_BLOCKS, "no ```python block found in docs/*.md"


@pytest.mark.parametrize(("doc", "number", "code"), PYTHON_BLOCKS)
def test_python_block_runs(doc: Path, number: int, code: str, tmp_path: Path, request):
    if "terraprobe_example" in code:
        request.getfixturevalue("example_installed")
    script = tmp_path / f"{doc.stem}_block{number}.py"
    script.write_text(code, encoding="utf-8")
    work = tmp_path / "cwd"
    work.mkdir()
    try:
        result = subprocess.run([PYTHON, str(script)], cwd=work, env=_env(), capture_output=True, text=True,
                                timeout=PYTHON_TIMEOUT_S)
    except subprocess.TimeoutExpired as exc:  # run() has killed the child
        out = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        pytest.fail(f"{doc.name} block {number} ran longer than {PYTHON_TIMEOUT_S} s "
                    f"(mark it '{SKIP_MARKER}' or make it shorter)\n--- stdout ---\n{out[-4000:]}")
    assert result.returncode == 0, _report(f"{doc.name} block {number}", result)


#: Repository folders a documented command may name by a relative path.
LINKED = ("missions", "examples")


@pytest.mark.parametrize(("doc", "number", "command"), COMMANDS)
def test_command_exits_zero(doc: Path, number: int, command: str, tmp_path: Path, request):
    if "example" in command:
        request.getfixturevalue("example_installed")
    bash = shutil.which("bash")
    if bash is None:
        pytest.skip("bash is not available")
    for name in LINKED:
        if (ROOT / name).exists():
            (tmp_path / name).symlink_to(ROOT / name, target_is_directory=True)
    try:
        result = subprocess.run([bash, "-o", "pipefail", "-c", command], cwd=tmp_path, env=_env(),
                                capture_output=True, text=True, timeout=COMMAND_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{doc.name} block {number}: `{command}` ran longer than {COMMAND_TIMEOUT_S} s")
    assert result.returncode == 0, _report(f"{doc.name} block {number}: `{command}`", result)
