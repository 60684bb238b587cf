"""Property-based: no mutation of a shipped model crashes the loader or hangs it. Each mutated file
either loads, or raises ModelError, which the CLI prints as one line naming file, line and field."""
from __future__ import annotations

import copy
import signal

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mmsgen.model.loader import ModelError, load_model

from .conftest import MODELS

BASES = {p.stem: yaml.safe_load(p.read_text()) for p in sorted(MODELS.glob("*.yaml"))}
NASTY_TEXT = ["", " ", "1/0", "0**-1", "__import__('os').system('true')", "().__class__", "lambda: 1", "x" * 3000,
              "((((((((", "sin(", "pi**1e9", "10**400", "exp(1000)", "sqrt(-1)", "nan", "inf", "w[0]", "w.real",
              "'text'", "[1, 2]", "{1: 2}", "1 if w else 2", "w == c", "not w", "sin(lambda)*1e308*1e308",
              "Abs(", "-" * 100 + "1", "+".join(["w"] * 500), "\x00", "λ", "c;import os", "log(0)"]
LEAVES = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-10**40, max_value=10**40),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(NASTY_TEXT), st.text(max_size=40),
    st.just([]), st.just({}), st.just([[[[[[[[[[1]]]]]]]]]]), st.just({"value": 1, "unit": "m"}),
    st.lists(st.floats(allow_nan=True), max_size=4),
)


def paths(node, prefix=()):
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += paths(v, prefix + (i,))
    return out


def get(node, path):
    for p in path:
        node = node[p]
    return node


@st.composite
def mutated(draw):
    base = copy.deepcopy(BASES[draw(st.sampled_from(sorted(BASES)))])
    for _ in range(draw(st.integers(min_value=1, max_value=3))):
        all_paths = [p for p in paths(base) if p]
        if not all_paths:
            break
        path = draw(st.sampled_from(all_paths))
        parent, key = get(base, path[:-1]), path[-1]
        action = draw(st.sampled_from(["replace", "replace", "delete", "duplicate", "rename", "cycle"]))
        if action == "delete":
            del parent[key]
        elif action == "duplicate" and isinstance(parent, list):
            parent.insert(key, copy.deepcopy(parent[key]))
        elif action == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["name", "parent", "mass", "joint", "colour", "w", "r1"]))] = parent.pop(key)
        elif action == "cycle" and base.get("bodies") and isinstance(base["bodies"], list):
            bodies = [b for b in base["bodies"] if isinstance(b, dict)]
            if len(bodies) >= 2:
                bodies[0]["parent"] = bodies[-1].get("name")
        else:
            parent[key] = copy.deepcopy(draw(LEAVES))   # st.just values are shared objects
    return base


class Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise Timeout()


@pytest.mark.filterwarnings("ignore::mmsgen.core.errors.ModelWarning")   # a mutated inertia may only warn
@settings(max_examples=2000, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=mutated())
def test_mutated_models_load_or_fail_cleanly(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("fuzz") / "model.yaml"
    try:
        text = yaml.safe_dump(data, allow_unicode=True)
    except (yaml.YAMLError, ValueError):
        return
    path.write_text(text)
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(10)
    try:
        load_model(path)
    except ModelError as exc:
        msg = str(exc)
        assert "\n" not in msg.strip(), msg
        assert msg.startswith(str(path)), msg
        assert exc.field or "YAML" in exc.message or "empty" in exc.message, msg
    except Timeout:
        pytest.fail(f"the loader hung on:\n{text[:2000]}")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
