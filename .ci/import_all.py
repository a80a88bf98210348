"""Import every module the source tree holds from the installed wheel (guards the package list)."""

import importlib
import pathlib
import sys
import sysconfig
import tomllib

root = pathlib.Path(sys.argv[1])
site = pathlib.Path(sysconfig.get_paths()["purelib"]).resolve()  # where the wheel installed
config = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
mapping = config["package-dir"]
packages = set(config["packages"])
names = []
for package in sorted(packages):
    # a package's folder: its own mapping, else its parent's folder plus its last name
    parts = package.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in mapping:
            folder = root / mapping[".".join(parts[:n])] / "/".join(parts[n:])
            break
    if not (folder / "__init__.py").exists():
        sys.exit(f"package {package} has no {folder / '__init__.py'}")
    for path in sorted(folder.glob("*.py")):
        names.append(package if path.stem == "__init__" else f"{package}.{path.stem}")
    for sub in sorted(p for p in folder.iterdir() if p.is_dir() and (p / "__init__.py").exists()):
        if f"{package}.{sub.name}" not in packages:
            sys.exit(f"package folder {sub} is not in pyproject's package list")
failed = []
for name in names:
    try:
        module = importlib.import_module(name)
    except Exception as exc:  # report every failure, not just the first
        failed.append(f"{name}: {type(exc).__name__}: {exc}")
        continue
    where = pathlib.Path(getattr(module, "__file__", "") or "").resolve()
    if site not in where.parents:
        failed.append(f"{name}: imported from {where}, not from the wheel in {site}")
if failed:
    sys.exit("wheel import check failed:\n" + "\n".join(failed))
print(f"wheel import check: {len(names)} modules imported from the wheel")
