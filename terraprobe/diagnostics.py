"""Where a problem is and what it is: :class:`Problem` (``FILE:LINE: key.path: message``),
:class:`Locator` (key path -> file and line, or the ``--set`` argument that wrote it), and the
translation of pydantic's errors into problems. The loader, the plugin parameters and the tree
syntax all report through these, so none of them imports another for its error type.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import pydantic

from terraprobe.yaml_safe import Loc


@dataclass(frozen=True)
class Problem:
    """One validation problem: where (source file or ``--set`` argument, line, key path), what."""

    source: str
    line: int
    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.source}:{self.line}: {self.path or '(document)'}: {self.message}"


@dataclass
class Locator:
    """Maps key paths to ``(source, line)``: the mission file's lines and the ``--set`` arguments."""

    source: str
    lines: dict[Loc, int] = field(default_factory=dict)
    overrides: dict[Loc, str] = field(default_factory=dict)

    def where(self, loc: Sequence[str | int]) -> tuple[str, int]:
        loc = tuple(loc)
        for n in range(len(loc), -1, -1):
            if loc[:n] in self.overrides:
                return self.overrides[loc[:n]], 1
        for n in range(len(loc), -1, -1):
            if loc[:n] in self.lines:
                return self.source, self.lines[loc[:n]]
        return self.source, 1

    def problem(self, loc: Sequence[str | int], message: str) -> Problem:
        source, line = self.where(loc)
        return Problem(source, line, dotted(loc), message)


def dotted(loc: Sequence[str | int]) -> str:
    """('world', 'patches', 0, 'name') -> 'world.patches[0].name'."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _known_keys(model: type[pydantic.BaseModel] | None) -> list[str]:
    if model is None:
        return []
    return [f.alias or name for name, f in model.model_fields.items()]


def model_at(loc: Sequence[str | int], root: type[pydantic.BaseModel]) -> type[pydantic.BaseModel] | None:
    """The pydantic model that validates the mapping at ``loc`` below ``root`` (for 'did you mean')."""
    model: Any = root
    for part in loc:
        if isinstance(part, int) or model is None:
            continue
        fields = {f.alias or n: f for n, f in model.model_fields.items()}
        if part not in fields:
            return None
        model = _unwrap_model(fields[part].annotation)
    return model if isinstance(model, type) and issubclass(model, pydantic.BaseModel) else None


def _unwrap_model(annotation: Any) -> Any:
    if isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _unwrap_model(arg)
        if found is not None:
            return found
    metadata_origin = getattr(annotation, "__origin__", None)
    if metadata_origin is not None:
        return _unwrap_model(metadata_origin)
    return None


def pydantic_problems(
    exc: pydantic.ValidationError,
    locator: Locator,
    prefix: Loc = (),
    model: type[pydantic.BaseModel] | None = None,
    root_keys: Sequence[str] = (),
) -> list[Problem]:
    """Translate a pydantic error into problems 'key.path: expected ..., found ...'; ``model``
    (the one validated) lets an unknown key name the keys that would have been known, and
    ``root_keys`` the keys known at ``prefix`` besides the model's (a rig's own sections)."""
    problems: list[Problem] = []
    seen: set[tuple[Loc, str]] = set()
    for err in exc.errors(include_url=False):
        # pydantic adds union member names (e.g. 'str', 'dict[str,any]') into the loc; drop them
        loc = tuple(p for p in err["loc"] if isinstance(p, int) or not _is_type_tag(p))
        key_error = bool(loc) and loc[-1] == "[key]"
        if key_error:
            loc = loc[:-1]
        kind = err["type"]
        if kind == "extra_forbidden":
            key = loc[-1] if loc else "?"
            parent = loc[:-1]
            known = _known_keys(model_at(parent, model) if model is not None else None)
            if not parent:
                known += [k for k in root_keys if k not in known]
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            message = f"unknown key {str(key)!r}{hint}; expected one of: {', '.join(known) or '(no keys)'}"
        elif kind == "missing":
            message = "required key is missing"
        else:
            msg = err["msg"]
            if msg.startswith("Value error, "):
                msg = msg[len("Value error, "):]
                message = f"{msg}"
            elif msg.startswith("Input should be "):
                message = f"expected {msg[len('Input should be '):]}, found {describe(err.get('input'))}"
            else:
                message = f"expected: {msg[0].lower() + msg[1:]}; found {describe(err.get('input'))}"
        if key_error:
            message = f"invalid key: {message}"
        full = prefix + loc
        if (full, message) in seen:
            continue
        seen.add((full, message))
        problems.append(locator.problem(full, message))
    return problems


def _is_type_tag(part: Any) -> bool:
    return isinstance(part, str) and (
        part in ("str", "int", "float", "bool", "list", "dict", "none")
        or part.startswith(("dict[", "list[", "function-", "literal[", "constrained-", "tuple["))
    )
