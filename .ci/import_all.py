"""Import every module the source tree holds from the installed wheel (guards the package list)."""

import importlib
import pathlib
import sys
import tomllib

root = pathlib.Path(sys.argv[1])
config = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
mapping = config["package-dir"]
names = []
for package, folder in mapping.items():
    for path in sorted((root / folder).glob("*.py")):
        names.append(package if path.stem == "__init__" else f"{package}.{path.stem}")
    for sub in sorted(p for p in (root / folder).iterdir() if p.is_dir() and (p / "__init__.py").exists()):
        dotted = f"{package}.{sub.name}"
        if dotted not in mapping:
            sys.exit(f"package folder {sub} is not in pyproject's package list")
failed = []
for name in names:
    try:
        module = importlib.import_module(name)
    except Exception as exc:  # report every failure, not just the first
        failed.append(f"{name}: {type(exc).__name__}: {exc}")
        continue
    if str(root) in str(getattr(module, "__file__", "")):
        failed.append(f"{name}: imported from the source tree, not the wheel")
if failed:
    sys.exit("wheel import check failed:\n" + "\n".join(failed))
print(f"wheel import check: {len(names)} modules imported from the wheel")
