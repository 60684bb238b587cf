"""Parameters checked at run time as the loader checks them: <prefix>_prepare returns
MMS_ERR_PARAMETER for a parameter set that is not physical, and `-p` gets the loader's own
located one-line message with exit status 2. The verdict on inertias is checked against an
independent computation: numpy's eigenvalues of each body's inertia tensor."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

from mmsgen import api
from mmsgen.core.interface import STATUS

from .conftest import MODELS, ROOT

PARAMETER = STATUS["MMS_ERR_PARAMETER"]
BAD = {"mR": -2.1, "rR": -0.3, "IRyy": -0.12, "g": -9.81, "mB": 0.0, "IBxz": 20.0}


@pytest.fixture(scope="module")
def strict_bike(tmp_path_factory):
    """The benchmark with ``strict_inertia: true``: the triangle inequality refused, not warned."""
    path = tmp_path_factory.mktemp("strict") / "strict_bike.yaml"
    path.write_text((MODELS / "bicycle_benchmark.yaml").read_text() + "\nstrict_inertia: true\n")
    model = api.load(path)
    return api.compile(api.generate(model), model)


def prepare_status(cm, p) -> int:
    pw = np.zeros(cm.meta["sizes"]["NPW"])
    return cm._call_raw("prepare", [p], pw, check=False)


def test_the_defaults_pass(bike):
    assert prepare_status(bike, bike.parameters()) == 0


@pytest.mark.parametrize("name,value", sorted(BAD.items()))
def test_prepare_refuses_what_the_loader_refuses(bike, name, value):
    """A negative mass, radius or inertia, negative gravity, a zero mass and a product of inertia that
    leaves the tensor indefinite (IBxz = 20)."""
    assert prepare_status(bike, bike.parameters({name: value})) == PARAMETER
    with pytest.raises(api.ModelError) as err:
        api.check_parameters(bike.model, {name: value})
    assert f"with {name}={value:g}" in str(err.value)


def test_the_triangle_inequality_warns_unless_strict(bike, strict_bike):
    """Issue 36, item 12: a moment larger than the other two together (IBzz = 30, positive definite)
    is a located warning and runs (measured data break it by a few per cent); with strict_inertia
    the loader and <prefix>_prepare refuse it."""
    with pytest.warns(api.ModelWarning, match="triangle inequality"):
        api.check_parameters(bike.model, {"IBzz": 30.0})
    assert prepare_status(bike, bike.parameters({"IBzz": 30.0})) == 0
    assert prepare_status(strict_bike, strict_bike.parameters({"IBzz": 30.0})) == PARAMETER
    with pytest.raises(api.ModelError, match="triangle inequality"):
        api.check_parameters(strict_bike.model, {"IBzz": 30.0})


def _inertias(model, values):
    subs = model.substitutions(values)     # the parameters, then the derived quantities in order
    for b in model.bodies:
        yield np.array([[float(sp.sympify(c).xreplace(subs)) for c in row] for row in b.inertia]), \
            float(sp.sympify(b.mass).xreplace(subs))


def physical(model, values, strict) -> bool:
    """Independently: positive masses, and inertias whose eigenvalues are positive and, if
    ``strict``, satisfy I1 + I2 >= I3 (with the loader's relative tolerance)."""
    for I, m in _inertias(model, values):
        w = np.linalg.eigvalsh(I)
        if not (m > 0 and w[0] > 0 and (not strict or w[0] + w[1] >= w[2] - 1e-12 * w[2])):
            return False
    return True


@pytest.mark.parametrize("strict", [False, True], ids=["default", "strict_inertia"])
def test_inertia_verdicts_agree_with_eigenvalues(bike, strict_bike, strict):
    """1,000 random rear-frame and fork inertias around the benchmark's, about half of them not
    physical: prepare's verdict (principal minors) equals the eigenvalues' (positive definite, and
    with strict_inertia the triangle inequality)."""
    bike = strict_bike if strict else bike
    rng = np.random.default_rng(42)
    base = bike.model.defaults()
    names = ["IBxx", "IByy", "IBzz", "IBxz", "IHxx", "IHyy", "IHzz", "IHxz"]
    agree = bad = 0
    for _ in range(1000):
        values = dict(base)
        for n in names:     # the fork's moments are 10% from the triangle inequality's bound: perturbed less
            spread = 0.4 if n.startswith("IB") else 0.06
            xz = 2 if strict else 4     # without the triangle inequality only definiteness fails: wider products
            values[n] = base[n] * (rng.uniform(1 - spread, 1 + spread) if not n.endswith("xz") else rng.uniform(-xz, xz))
        expected = physical(bike.model, values, strict)
        got = prepare_status(bike, bike.parameters({n: values[n] for n in names}))
        assert got in (0, PARAMETER)
        agree += (got == 0) == expected
        bad += not expected
    assert agree == 1000 and 200 < bad < 800, (agree, bad)


def mmsgen(*args):
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                         cwd=ROOT)
    return res.returncode, res.stdout, res.stderr


def test_minus_p_gets_the_loaders_message(tmp_path):
    path = MODELS / "bicycle_benchmark.yaml"
    code, _, err = mmsgen("simulate", path, "--duration", "0.01", "--dt", "0.001", "-p", "mR=-2.1", "-o",
                          tmp_path / "o.csv", "-q")
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "bicycle_benchmark.yaml:" in err and ".mass" in err and "mass must be positive" in err
    assert "with mR=-2.1" in err
    assert not (tmp_path / "o.csv").exists()
    code, _, err = mmsgen("eig", path, "--speed", "0:1:1", "-p", "IBzz=30", "-q")
    assert code == 0 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith("mmsgen: warning: ") and "bicycle_benchmark.yaml:" in err and "triangle inequality" in err
    code, _, err = mmsgen("eig", path, "--speed", "0:1:1", "-p", "g=-9.81", "-q")
    assert code == 2 and "gravity" in err


def test_a_parameter_expression_is_its_double_value_and_the_c_holds_exactly_that(tmp_path):
    """Issue 33, item 9: 'sin(1e300)' came out 0.985 (SymPy reduced the argument in 17 digits),
    neither the double -0.8179 nor the exact 0.884, and that value was emitted. Numbers written
    with a decimal point or an exponent are computed in double precision operation by operation
    (docs/models.md), and the C's default is that double to the last bit."""
    import math
    import re as _re
    from mmsgen.model.expr import float_value, parse_expr
    assert float_value(parse_expr("sin(1e300)", {}), {}) == math.sin(1e300)
    assert float_value(parse_expr("0.1 + 0.2", {}), {}) == 0.1 + 0.2
    assert float_value(parse_expr("exp(0.5) * 3.7 / 1.1", {}), {}) == math.exp(0.5) * 3.7 / 1.1
    text = (MODELS / "rolling_disc.yaml").read_text().replace(
        "  r: {value: 0.1, unit: m, description: radius}", "  r: {value: 'abs(sin(1e300)) / 8', unit: m}")
    (tmp_path / "rolling_disc.yaml").write_text(text)
    model = api.load(tmp_path / "rolling_disc.yaml")
    expected = abs(math.sin(1e300)) / 8
    assert model.defaults()["r"] == expected
    gen = api.generate(model, out_dir=tmp_path / "c")
    literal = _re.search(r"p\[ROLLING_DISC_P_R\] = ([^;]+);", gen.source.read_text()).group(1)
    assert float(literal) == expected


@pytest.mark.parametrize("stem", sorted(p.stem for p in MODELS.glob("*.yaml")))
def test_the_defaults_meet_every_condition_prepare_tests_in_double(stem):
    """validity.failing is what -p values are held to after the loader (issue 33, item 8): the
    shipped defaults meet all of it, and a mass of 1e-300 does not (its inertia's minors underflow)."""
    from mmsgen.model.loader import load_model
    from mmsgen.model.validity import failing
    model = load_model(MODELS / f"{stem}.yaml")
    assert failing(model, model.values()) == []
    if stem == "rolling_disc":
        tiny = load_model(MODELS / f"{stem}.yaml", parameters={"m": 1e-300})
        assert failing(tiny, tiny.values())
