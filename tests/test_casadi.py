"""The CasADi export (issue 35, item 3): the same expressions as the emitted C, as CasADi functions.

Checked against what nobody in the export wrote: the compiled C at random consistent states (every
function, every shipped model, with the parameters as an input) to 1e-12, and CasADi's own
automatic derivatives of the exported rhs against the exact Jacobians the C emits (a different
computation: SymPy's forward mode through the derivation's definitions) to 1e-10."""
from __future__ import annotations

import ast
import subprocess
import sys

import numpy as np
import pytest

from mmsgen import api

from .conftest import MODELS, compiled
from .test_structure import STEMS, states

ca = pytest.importorskip("casadi")

_modules: dict = {}


def exported(stem):
    """The model's exported module, imported (one per session)."""
    if stem not in _modules:
        import tempfile
        from pathlib import Path
        model = api.load(MODELS / f"{stem}.yaml")
        path = Path(tempfile.mkdtemp(prefix="mmsgen-casadi-")) / f"{stem}_casadi.py"
        api.export_casadi(model, path)
        _modules[stem] = api.load_casadi(path)
    return _modules[stem]


def close(a, b, tol):
    a, b = np.asarray(a, dtype=float).reshape(np.shape(b)), np.asarray(b, dtype=float)
    return a.size == 0 or np.abs(a - b).max() <= tol * (1.0 + np.abs(b).max())


@pytest.mark.parametrize("stem", STEMS)
def test_the_export_agrees_with_the_c(stem):
    cm, mod = compiled(stem), exported(stem)
    F = mod.FUNCTIONS
    p0, xs, rng = states(cm)
    assert (mod.NX, mod.NIN, mod.NP) == (cm.nx, cm.nin, len(p0)) and list(mod.STATES) == list(cm.states)
    for k, x in enumerate(xs):
        p = p0 * (1.0 + 0.01 * k)        # the parameters are an input: other values than the defaults
        u = rng.standard_normal(cm.nin)
        assert close(F["rhs"](x, u, p), cm.rhs(x, u, p), 1e-12)
        xdot, lam = F["dynamics"](x, u, p)
        xdot_c, lam_c = cm.dynamics(x, u, p)
        assert close(xdot, xdot_c, 1e-12) and close(lam, lam_c, 1e-12)
        assert close(F["mass_matrix"](x, p), cm.mass_matrix(x, p), 1e-12)
        assert close(F["bias"](x, p), cm.bias(x, p), 1e-12)
        assert close(F["input_map"](x, p), cm.input_map(x, p), 1e-12)
        hol, vel = F["residuals"](x, p)
        hol_c, vel_c = cm.residuals(x, p)
        assert close(hol, hol_c, 1e-12) and close(vel, vel_c, 1e-12)
        assert close(F["energy"](x, p), cm.energy(x, p), 1e-12)
        assert close(F["outputs"](x, p), cm.named_outputs(x, p), 1e-12)
        c = F["conditions"](*([x, u, p] if F["conditions"].n_in() == 3 else [x, p]))
        assert bool(np.all(np.asarray(c, dtype=float) > 0))      # the C returned OK: every check holds


@pytest.mark.parametrize("stem", ["bicycle_benchmark", "two_wheeled_robot", "snakeboard"])
def test_casadi_derivatives_agree_with_the_exact_jacobians(stem):
    model = api.load(MODELS / f"{stem}.yaml")
    cj = api.compile(api.generate(model, jacobians=True), model)
    mod = exported(stem)
    x_, u_, p_ = ca.SX.sym("x", mod.NX), ca.SX.sym("u", mod.NIN), ca.SX.sym("p", mod.NP)
    f = mod.FUNCTIONS["rhs"](x_, u_, p_)
    jac = ca.Function("rhs_jacobians", [x_, u_, p_], [ca.jacobian(f, x_), ca.jacobian(f, u_)])
    p, xs, rng = states(cj)
    for x in xs:
        u = rng.standard_normal(cj.nin)
        A, B = cj.jacobian(x, u, p)
        A_ad, B_ad = jac(x, u, p)
        assert close(A_ad, A, 1e-10) and close(B_ad, B, 1e-10)


def test_the_conditions_fail_where_the_c_refuses_the_state():
    """A rolling disc turned a quarter about each body axis: where the C says by its status that
    the disc lies flat, the export's conditions go non-positive; where it computes, they hold."""
    cm, mod = compiled("rolling_disc"), exported("rolling_disc")
    F = mod.FUNCTIONS["conditions"]
    p = cm.parameters()
    x0 = cm.initial_state({}, p)
    u = np.zeros(cm.nin)
    refused = 0
    for axis in range(3):
        x = x0.copy()
        x[:4] = [np.cos(np.pi / 4)] + [np.sin(np.pi / 4) * (k == axis) for k in range(3)]
        st = cm._call("rhs", [x, u, p], np.zeros(cm.nx), check=False)
        c = np.asarray(F(*([x, u, p] if F.n_in() == 3 else [x, p])), dtype=float)
        assert bool(np.all(c > 0)) == (st == 0), (axis, st, c)     # a NaN fails, as in the C
        refused += st != 0
    assert refused >= 1


def test_the_cli_writes_the_module_and_keeps_a_foreign_file(tmp_path):
    out = tmp_path / "bike.py"
    run = [sys.executable, "-m", "mmsgen.cli", "casadi", str(MODELS / "bicycle_benchmark.yaml"), "-o", str(out), "-q"]
    done = subprocess.run(run, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    module = ast.parse(out.read_text())
    names = {t.id for node in module.body if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)}
    assert {"bicycle_benchmark_rhs", "bicycle_benchmark_mass_matrix", "bicycle_benchmark_conditions", "FUNCTIONS"} <= names
    assert subprocess.run(run, capture_output=True, text=True).returncode == 0     # its own file: rewritten
    foreign = tmp_path / "mine.py"
    foreign.write_text("# mine\n")
    again = subprocess.run(run[:-3] + ["-o", str(foreign), "-q"], capture_output=True, text=True)
    assert again.returncode == 2 and foreign.read_text() == "# mine\n"
    assert "Traceback" not in again.stderr


def test_user_text_reaches_the_module_only_escaped(tmp_path):
    """A model file whose name is Python: the module holds it in a comment, on one line, and running
    the module defines the functions and nothing else."""
    hostile = tmp_path / 'x\nimport os\nos.system("touch pwned")\n#.yaml'
    hostile.write_text((MODELS / "rolling_disc.yaml").read_text())
    out = tmp_path / "disc.py"
    api.export_casadi(api.load(hostile), out)
    tree = ast.parse(out.read_text())
    imports = [node for node in tree.body if isinstance(node, (ast.Import, ast.ImportFrom))]
    assert [alias.name for node in imports for alias in node.names] == ["casadi"]
    assert not any(isinstance(node, ast.Expr) and isinstance(node.value, ast.Call) for node in tree.body)
    api.load_casadi(out)
    assert not (tmp_path / "pwned").exists()


@pytest.mark.parametrize("stem", ["bicycle_benchmark", "fourbar_cart", "two_wheeled_robot", "chaplygin_sleigh"])
def test_the_exported_step_and_its_derivatives_are_the_cs(stem):
    """The export's rk4_step (stages completed, Newton unrolled, as <prefix>_rk4_step) is the C's
    step to 1e-12; CasADi's derivatives of it are <prefix>_rk4_step_jacobian's to 1e-10 (two
    computations: automatic differentiation of the unrolled iteration, against the chain rule
    through the exact Jacobians with the projection at its limit)."""
    from .test_discrete import jacobian_model
    cm, mod = jacobian_model(stem), exported(stem)
    x_, u_, p_, h_ = ca.SX.sym("x", mod.NX), ca.SX.sym("u", mod.NIN), ca.SX.sym("p", mod.NP), ca.SX.sym("h")
    y = mod.FUNCTIONS["rk4_step"](x_, u_, p_, h_)
    step = ca.Function("steps_jacobians", [x_, u_, p_, h_], [y, ca.jacobian(y, x_), ca.jacobian(y, u_)])
    p, xs, rng = states(cm, n=2)
    for x in xs:
        u = 0.3 * rng.standard_normal(cm.nin)
        xn, Ad, Bd = cm.step_jacobian(x, u, p, 0.01)
        y_ad, A_ad, B_ad = step(x, u, p, 0.01)
        assert close(y_ad, xn, 1e-12)
        assert close(A_ad, Ad, 1e-10) and close(B_ad, Bd, 1e-10)
