"""The emitted C against MISRA C:2012, checked by cppcheck's MISRA addon (not by us): no finding
against a required or mandatory rule, and every advisory finding a documented deviation
(tools.misra.DEVIATIONS, docs/misra.md); about 10 s of cppcheck for a bicycle-sized file.

Every shipped model is checked as users get it by default (double); the float build, which differs
by its type and its literals' suffix, is checked on the benchmark bicycle and on the four-bar cart
(the loops' code) in `make test`, and on every model by `make misra`."""
from __future__ import annotations

from pathlib import Path

import pytest

from tools import misra

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.stem for p in (ROOT / "models").glob("*.yaml"))
# the rider with arms emits 7,600 lines of C made of the same constructs as the others (fourbar_cart
# covers the loops' code): cppcheck's MISRA addon takes 2.5 minutes a real type on it, so `make misra`
# checks it rather than every `make test` (docs/misra.md)
LARGE = {"bicycle_rider_arms"}

needs_cppcheck = pytest.mark.skipif(misra.cppcheck() is None, reason="cppcheck is not installed (make toolchain)")


FLOAT = {"bicycle_benchmark", "fourbar_cart"}
CASES = [(stem, "double") for stem in SHIPPED if stem not in LARGE] + [(stem, "float") for stem in sorted(FLOAT)]


@needs_cppcheck
@pytest.mark.parametrize("stem, real", CASES)
def test_no_required_rule_is_broken(stem, real, tmp_path):
    source = misra.emit(ROOT / "models" / f"{stem}.yaml", real, tmp_path)
    counts = misra.findings(source)
    assert misra.unexplained(counts) == {}, counts
    assert sum(counts.values()) > 0          # the addon ran and saw the file (15.1 at least is there)


@needs_cppcheck
@pytest.mark.parametrize("stem", ["rolling_disc"])
def test_the_jacobians_and_the_steps_derivatives_break_no_required_rule(stem, tmp_path):
    """With --jacobians: the forward-mode functions and the step Jacobians' kernel, on a disc of one
    contact and no inputs, where sizes of 1 and 0 tempt operations without effect (the bicycle's,
    twice as long for cppcheck, passes too: `python -m tools.misra` checks any model)."""
    source = misra.emit(ROOT / "models" / f"{stem}.yaml", "double", tmp_path, jacobians=True)
    assert "_rk4_step_jacobian" in source.read_text()
    counts = misra.findings(source)
    assert misra.unexplained(counts) == {}, counts


@needs_cppcheck
def test_two_models_in_one_firmware_break_no_required_rule(tmp_path):
    """Issue 36, item 14b: two models linked together (what --prefix is for) are checked as one
    program. Each .c declared `typedef <prefix>_real real_t;`, one typedef name in two translation
    units (rule 5.6, required); the C now uses the prefixed type itself."""
    sources = [misra.emit(ROOT / "models" / f"{stem}.yaml", "double", tmp_path / stem)
               for stem in ("rolling_disc", "chaplygin_sleigh")]
    counts = misra.findings(*sources)
    assert misra.unexplained(counts) == {}, counts


def test_deviations_are_advisory_and_explained():
    assert set(misra.DEVIATIONS) <= misra.ADVISORY
    assert all(len(reason) > 40 for reason in misra.DEVIATIONS.values())
    doc = (ROOT / "docs" / "misra.md").read_text()
    for rule in misra.DEVIATIONS:
        assert f"Rule {rule}" in doc


@needs_cppcheck
def test_the_checker_sees_a_required_rule(tmp_path):
    """A known violation of a required rule (10.4: an integer and a real operand) is found."""
    c = tmp_path / "bad.c"
    c.write_text("double f(double x);\ndouble f(double x)\n{\n    return x * 2;\n}\n")
    assert "10.4" in misra.unexplained(misra.findings(c))
