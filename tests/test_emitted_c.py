"""The emitted C holds each computation once (issue 34, item 3): no two function bodies of a shipped
model repeat each other; the rhs is the dynamics with its multipliers left out, one call and no
body of its own; and it computes exactly what the rhs computed before it became a wrapper (the
pre-change C of the benchmark bicycle is kept in bench/baseline/, and both agree to the bit)."""
from __future__ import annotations

import collections
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from mmsgen import api
from mmsgen.codegen import emit
from mmsgen.codegen.generate import Generated
from mmsgen.runtime.compiled import CompiledModel
from mmsgen.runtime.build import build

from .conftest import compiled

ROOT = Path(__file__).resolve().parents[1]
GENERATED = sorted((ROOT / "generated").glob("*/*.c"))
SIGNATURE = re.compile(r"^(?:static )?(?:inline )?(?:int|void|\w+_real) ([A-Za-z_0-9]+)\(")
ALIAS = re.compile(r"^const \w+_real \w+ = (x|u|pw|p)\[[A-Z0-9_]+\];$")


def function_bodies(text: str) -> dict:
    """name -> the lines of each function defined in a C file (its body between the braces in column 0)."""
    lines, out, i = text.splitlines(), {}, 0
    while i < len(lines):
        m = SIGNATURE.match(lines[i])
        if m and not lines[i].rstrip().endswith(";"):
            j = lines.index("{", i)
            k = lines.index("}", j)
            out[m.group(1)] = lines[j + 1:k]
            i = k
        i += 1
    return out


def significant(body: list) -> list:
    """A body's statements, without comments, braces and the reads of the input arrays (every
    function reads the state the same way)."""
    out = []
    for line in (x.strip() for x in body):
        if line and not line.startswith(("/*", "*")) and line not in ("{", "}") and not ALIAS.match(line):
            out.append(line)
    return out


def shared(a: list, b: list) -> float:
    """The part of the shorter body's statements that the other also has (as a multiset)."""
    return sum((collections.Counter(a) & collections.Counter(b)).values()) / min(len(a), len(b))


@pytest.mark.parametrize("path", GENERATED, ids=lambda p: p.stem)
def test_no_function_body_repeats_another(path):
    bodies = {name: significant(body) for name, body in function_bodies(path.read_text()).items()}
    big = sorted(name for name, body in bodies.items() if len(body) >= 40)
    repeats = [(a, b, round(shared(bodies[a], bodies[b]), 2)) for i, a in enumerate(big) for b in big[i + 1:]
               if shared(bodies[a], bodies[b]) >= 0.85]
    assert not repeats, f"{path.name}: bodies that repeat each other: {repeats}"


def test_the_check_sees_the_old_duplicate():
    """Before the rhs became a wrapper, its chart body was nine tenths of the dynamics' one."""
    bodies = {n: significant(b) for n, b in
              function_bodies((ROOT / "bench" / "baseline" / "bicycle_benchmark.c").read_text()).items()}
    assert shared(bodies["bicycle_benchmark_rhs_chart"], bodies["bicycle_benchmark_dynamics_chart"]) >= 0.85


@pytest.mark.parametrize("path", GENERATED, ids=lambda p: p.stem)
def test_the_rhs_is_the_dynamics_without_the_multipliers(path):
    prefix = path.stem
    bodies = function_bodies(path.read_text())
    assert [x.strip() for x in bodies[f"{prefix}_rhs"]] == [f"return {prefix}_dynamics(x, u, pw, xdot, NULL);"]
    assert f"{prefix}_rhs_chart" not in bodies


def test_the_rhs_computes_what_it_computed_before():
    """The benchmark bicycle's rhs against the pre-change C (bench/baseline/, its own rhs body): the
    same statements, so the same numbers to the bit, at random states; and the dynamics' state
    derivative is the rhs's."""
    bike = compiled("bicycle_benchmark")
    old = CompiledModel(Generated(ROOT / "bench" / "baseline", "bicycle_benchmark", bike.meta),
                        build(ROOT / "bench" / "baseline", bike.meta), bike.model)
    rng = np.random.default_rng(34)
    p = bike.parameters()
    x0 = bike.initial_state({"V0y": 4.6, "Omega0y": 0.3, "roll": 0.1})
    for _ in range(20):
        x = x0 + 0.05 * rng.standard_normal(bike.nx)
        u = rng.standard_normal(bike.nin)
        new_rhs = bike.rhs(x, u, p)
        assert np.array_equal(new_rhs, old.rhs(x, u, p))
        xd, lam = bike.dynamics(x, u, p)
        assert np.array_equal(xd, new_rhs)
        assert np.allclose(lam, old.dynamics(x, u, p)[1], rtol=1e-11, atol=1e-11)
    assert bike.interface.ops["rhs"] == 884 == old.interface.ops["rhs"]


def test_a_function_compiled_part_by_part_keeps_its_optional_outputs(monkeypatch, tmp_path):
    """A very long dynamics is compiled part by part (emit.in_workspace), its multipliers' block
    reading the parts' intermediates: with the limits lowered, the rolling disc's parts agree with
    its plain build."""
    plain = compiled("rolling_disc")
    monkeypatch.setattr(emit, "LONG_FUNCTION", 20)
    monkeypatch.setattr(emit, "PART", 7)
    model = api.load(ROOT / "models" / "rolling_disc.yaml")
    gen = api.generate(model, use_cache=False, out_dir=tmp_path / "c")
    text = gen.source.read_text()
    assert "rolling_disc_dynamics_part1(" in text and "if (lambda != NULL)" in text
    parted = api.compile(gen, model)
    p = plain.parameters()
    x = plain.initial_state({"Omega0z": 8.0, "roll": 0.2, "Omega0x": 0.3})
    u = np.zeros(plain.nin)
    assert np.allclose(parted.rhs(x, u, p), plain.rhs(x, u, p), rtol=1e-13, atol=1e-13)
    for a, b in zip(parted.dynamics(x, u, p), plain.dynamics(x, u, p)):
        assert np.allclose(a, b, rtol=1e-13, atol=1e-13)
    shutil.rmtree(tmp_path / "c")


def test_a_step_that_is_not_finite_is_an_argument_error():
    """rk4_step and abm_step refuse h = inf or NaN as ERR_ARGUMENT (docs/c-api.md), writing
    nothing; a negative h steps back (issue 36, item 13)."""
    import math

    import numpy as np

    from mmsgen.core.interface import STATUS

    from .conftest import compiled
    cm = compiled("bicycle_benchmark")
    p = cm.parameters()
    x = cm.initial_state({"V0y": 4.0}, p)
    pw, u = cm.workspace(p), np.zeros(cm.nin)
    lib, ptr = cm.lib, cm._ptr
    for h in (math.inf, -math.inf, math.nan):
        xn = np.full(cm.nx, 7.0)
        assert getattr(lib, f"{cm.prefix}_rk4_step")(ptr(x), ptr(u), ptr(pw), h, ptr(xn)) == STATUS["MMS_ERR_ARGUMENT"]
        s = cm.abm_history()
        assert getattr(lib, f"{cm.prefix}_abm_step")(s, ptr(x), ptr(u), ptr(pw), h, ptr(xn)) == STATUS["MMS_ERR_ARGUMENT"]
        assert np.all(xn == 7.0) and s.count == 0
    back, ahead = np.zeros(cm.nx), np.zeros(cm.nx)
    assert getattr(lib, f"{cm.prefix}_rk4_step")(ptr(x), ptr(u), ptr(pw), 0.01, ptr(ahead)) == 0
    assert getattr(lib, f"{cm.prefix}_rk4_step")(ptr(ahead), ptr(u), ptr(pw), -0.01, ptr(back)) == 0
    assert np.abs(back - x).max() < 1e-9


def test_the_c_says_each_status_in_words():
    """<prefix>_status_text (issue 36, item 14): the words of the header's table for every code, and
    'unknown status' beyond it, as static strings."""
    from mmsgen.core.interface import STATUS, STATUS_DOC

    from .conftest import compiled
    cm = compiled("rolling_disc")
    text = getattr(cm.lib, f"{cm.prefix}_status_text")
    for name, code in STATUS.items():
        assert cm.ffi.string(text(code)).decode() == STATUS_DOC[name]
    for code in (-1, max(STATUS.values()) + 1, 1 << 20):
        assert cm.ffi.string(text(code)).decode() == "unknown status"
