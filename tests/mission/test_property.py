"""Property: whatever a mission file holds, the loader accepts it or raises MissionError whose
every problem says where (a non-empty source, a line >= 0) and formats as ``SOURCE:LINE: ...``;
never any other exception.

Mutations work on the parsed data of valid missions (the bundled ones and the base one in
``conftest.py``): delete a key, replace a value by a random YAML value of another type, insert an
unknown key, perturb a number, wrap a value in a list, duplicate or drop list items; the result is
dumped with ``yaml.safe_dump`` and loaded again, with the fake registry (so plugin parameters and
trees are checked too) and sometimes with a ``--set``. A second property cuts and splices the raw
text, which yields broken YAML as well.
"""

import copy
import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from terraprobe.errors import MissionError
from terraprobe.loader import Problem, bundled_missions, load_mission_text

BUDGET = settings(
    max_examples=250,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

scalars = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**70), max_value=2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=12)
    | st.sampled_from(["hard", "pit", "plants", "water", "default", "sequence", "os.system", "", "-", "0.1"])
)
yaml_values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.text(max_size=8) | st.integers(-3, 3) | st.sampled_from(["box", "children", "use", "with"]), inner, max_size=4),
    max_leaves=10,
)
unknown_keys = st.text(min_size=1, max_size=10) | st.sampled_from(["sede", "modle", "grund", "childs", "wth", "<<"])


def _bundled_texts() -> list[str]:
    return [path.read_text(encoding="utf-8") for path in bundled_missions().values()]


@pytest.fixture(scope="module")
def originals(base_text) -> list[dict]:
    return [yaml.safe_load(text) for text in [base_text, *_bundled_texts()]]


def _containers(data, path=()):
    """Every (path, container) in the data, the root included."""
    yield path, data
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        if isinstance(value, (dict, list)):
            yield from _containers(value, path + (key,))


def mutate(data, draw):
    """One random mutation of ``data`` in place."""
    containers = list(_containers(data))
    _, target = draw(st.sampled_from(containers))
    keys = list(target.keys()) if isinstance(target, dict) else list(range(len(target)))
    op = draw(st.sampled_from(["delete", "replace", "insert", "perturb", "wrap", "duplicate", "unwrap", "swap-type"]))
    if op == "insert" and isinstance(target, dict):
        target[draw(unknown_keys)] = draw(yaml_values)
        return op
    if not keys:
        target_value = draw(yaml_values)
        if isinstance(target, dict):
            target[draw(unknown_keys)] = target_value
        else:
            target.append(target_value)
        return op
    key = draw(st.sampled_from(keys))
    value = target[key]
    if op == "delete":
        del target[key]
    elif op == "replace":
        target[key] = draw(yaml_values)
    elif op == "perturb" and isinstance(value, (int, float)) and not isinstance(value, bool):
        target[key] = value * draw(st.sampled_from([-1, 0, 0.5, 2, 1e6, 1e-9])) + draw(st.integers(-3, 3))
    elif op == "wrap":
        target[key] = [value]
    elif op == "duplicate" and isinstance(value, list) and value:
        value.append(copy.deepcopy(draw(st.sampled_from(value))))
    elif op == "unwrap" and isinstance(value, (list, dict)) and value:
        target[key] = value[0] if isinstance(value, list) else next(iter(value.values()))
    elif op == "swap-type":
        target[key] = {"str": 1, "int": "1", "float": [value], "bool": 1.0, "list": {"x": value}, "dict": [value]}.get(
            type(value).__name__, str(value)
        )
    else:
        target[key] = draw(yaml_values)
    return op


def check(text: str, registry, overrides=()) -> None:
    """The loader's contract on any text: accept, or every problem is located and well formed."""
    try:
        load_mission_text(text, "mutant.yaml", overrides, registry)
    except MissionError as exc:
        assert exc.problems, "a MissionError must carry at least one problem"
        for problem in exc.problems:
            assert isinstance(problem, Problem)
            assert problem.source, problem
            assert isinstance(problem.line, int) and problem.line >= 0, problem
            assert str(problem).startswith(f"{problem.source}:{problem.line}: "), str(problem)
            assert problem.message, problem


@BUDGET
@given(data=st.data())
def test_mutated_missions_are_accepted_or_located(data, originals, registry):
    mission = copy.deepcopy(data.draw(st.sampled_from(originals)))
    for _ in range(data.draw(st.integers(1, 4))):
        mutate(mission, data.draw)
    text = yaml.safe_dump(mission, sort_keys=False, allow_unicode=data.draw(st.booleans()))
    overrides = data.draw(st.sampled_from([(), (), ("terrain.resolution=0.1",), ("robot.speed=x",), ("world.patches.0.name=a b",), ("tree=default",)]))
    check(text, registry, overrides)


@BUDGET
@given(data=st.data())
def test_cut_and_spliced_text_is_accepted_or_located(data, base_text, registry):
    text = data.draw(st.sampled_from([base_text, *_bundled_texts()]))
    lines = text.splitlines(keepends=True)
    op = data.draw(st.sampled_from(["truncate", "drop-line", "repeat-line", "indent", "insert"]))
    i = data.draw(st.integers(0, len(lines) - 1))
    if op == "truncate":
        text = text[: data.draw(st.integers(0, len(text)))]
    elif op == "drop-line":
        text = "".join(lines[:i] + lines[i + 1:])
    elif op == "repeat-line":
        text = "".join(lines[: i + 1] + lines[i:])
    elif op == "indent":
        text = "".join(lines[:i] + [" " * data.draw(st.integers(1, 3)) + lines[i]] + lines[i + 1:])
    else:
        junk = data.draw(st.sampled_from(["{", "]", "&a", "*a", "!!python/none", ": :", "- x", "\t", "'", "? k", "%YAML 1.1", "---", "..."]))
        text = "".join(lines[:i] + [junk + "\n"] + lines[i:])
    check(text, registry)


def test_originals_are_valid_before_mutation(originals, registry):
    # the property starts from missions that pass (the bundled ones against the schema only:
    # their plugin names belong to the real built-ins, which the fake registry need not hold)
    load_mission_text(yaml.safe_dump(originals[0], sort_keys=False), "base.yaml", registry=registry)
    for mission in originals[1:]:
        load_mission_text(yaml.safe_dump(mission, sort_keys=False), "bundled.yaml")
    assert not any(isinstance(v, float) and math.isnan(v) for v in originals[0].values())
