"""Exact discrete-time Jacobians of one fixed step (issue 35, item 2): <prefix>_rk4_step_jacobian and
<prefix>_abm_step_jacobian, through the Python API and `mmsgen linearize --discrete`.

Checked against what the code under test does not compute: central differences of the emitted
steppers themselves (the projection on the contacts included), and, about steady running of the
benchmark bicycle, Meijaard et al.'s published eigenvalues: one step of h maps each of the four
modes by exp(lambda h), to RK4's own error (lambda h)^5 / 120."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from mmsgen import api
from mmsgen.core.errors import UsageError

from .conftest import MODELS, REFERENCE, compiled
from .test_structure import states

_with_jacobians: dict = {}
EPS = 1e-6


def jacobian_model(stem):
    if stem not in _with_jacobians:
        model = api.load(MODELS / f"{stem}.yaml")
        _with_jacobians[stem] = api.compile(api.generate(model, jacobians=True), model)
    return _with_jacobians[stem]


def central(step, x, u, n_x, n_u):
    """d step / d x and d step / d u by central differences of EPS."""
    A = np.zeros((len(x), n_x))
    B = np.zeros((len(x), n_u))
    for j in range(n_x):
        e = np.zeros(n_x)
        e[j] = EPS
        A[:, j] = (step(x + e, u) - step(x - e, u)) / (2 * EPS)
    for j in range(n_u):
        e = np.zeros(n_u)
        e[j] = EPS
        B[:, j] = (step(x, u + e) - step(x, u - e)) / (2 * EPS)
    return A, B


def rk4_step(cm, x, u, p, h):
    """One step of the emitted <prefix>_rk4_step (not the Jacobian's own)."""
    xn = np.zeros(cm.nx)
    uu = np.asarray(u, float) if cm.nin else np.zeros(1)
    st = getattr(cm.lib, f"{cm.prefix}_rk4_step")(cm._ptr(np.asarray(x, float)), cm._ptr(uu),
                                                   cm._ptr(cm.workspace(p)), h, cm._ptr(xn))
    assert st == 0
    return xn


@pytest.mark.parametrize("stem", ["bicycle_benchmark", "fourbar_cart", "rolling_disc", "two_wheeled_robot",
                                  "car_ackermann"])
def test_the_rk4_step_jacobian_is_the_steppers_derivative(stem):
    cm = jacobian_model(stem)
    p, xs, rng = states(cm, n=2)
    h = 0.01
    for x in xs:
        u = 0.3 * rng.standard_normal(cm.nin)
        xn, Ad, Bd = cm.step_jacobian(x, u, p, h)
        assert np.array_equal(xn, rk4_step(cm, x, u, p, h))        # the step it is the derivative of
        A_fd, B_fd = central(lambda x_, u_: rk4_step(cm, x_, u_, p, h), x, u, cm.nx, cm.nin)
        assert np.abs(Ad - A_fd).max() < 1e-7 * max(1.0, np.abs(Ad).max())
        assert cm.nin == 0 or np.abs(Bd - B_fd).max() < 1e-7 * max(1.0, np.abs(Bd).max())


def test_the_predictor_correctors_step_jacobian_holds_its_history_fixed():
    cm = jacobian_model("bicycle_benchmark")
    p, xs, rng = states(cm, n=1)
    h, u = 0.01, np.array([0.2, 0.0, 0.1])
    history = cm.abm_history()
    x = xs[0]
    for k in range(4):               # three RK4 start-up steps, then one of the predictor-corrector
        if k == 3:
            xn, Ad, Bd = cm.step_jacobian(x, u, p, h, "abm", history)
            size = cm.ffi.sizeof(f"{cm.prefix}_abm_state")
            count = history.count

            def step(x_, u_):
                copy = cm.ffi.new(f"{cm.prefix}_abm_state *")
                cm.ffi.memmove(copy, history, size)
                return cm.abm_step(copy, x_, u_, p, h)
            assert history.count == count and np.array_equal(xn, step(x, u))   # read, not changed
            A_fd, B_fd = central(step, x, u, cm.nx, cm.nin)
            assert np.abs(Ad - A_fd).max() < 1e-7 * max(1.0, np.abs(Ad).max())
            assert np.abs(Bd - B_fd).max() < 1e-7 * max(1.0, np.abs(Bd).max())
            # the predictor-corrector's is not RK4's (it reads the history)
            assert np.abs(Ad - cm.step_jacobian(x, u, p, h)[1]).max() > 1e-9
        x = cm.abm_step(history, x, u, p, h)


def test_one_step_maps_meijaards_modes_by_exp_lambda_h():
    """About steady running at 3 m/s and 5 m/s, the eigenvalues of Ad include exp(lambda h) of the
    four published eigenvalues (the other eigenvalues: 1 for the deflated coordinates, 0 for
    what the projection removes)."""
    from mmsgen.analysis import linear
    cm = jacobian_model("bicycle_benchmark")
    table = {row["v"]: row for row in json.loads(REFERENCE.read_text())["eigenvalue_table"]}
    h = 0.01
    for v in (3.0, 5.0):
        published = np.array([complex(re, im) for re, im in table[v]["eigenvalues_published"]])
        _, Ad, _ = linear.discrete_step(cm, v, h)
        mu = np.linalg.eigvals(Ad)
        for lam in published:
            assert np.abs(mu - np.exp(lam * h)).min() < 1e-9 + abs(lam * h) ** 5 / 120


def test_linearize_discrete_prints_the_steps_derivative():
    cm = jacobian_model("bicycle_benchmark")
    from mmsgen.analysis import linear
    args = [sys.executable, "-m", "mmsgen.cli", "linearize", str(MODELS / "bicycle_benchmark.yaml"), "--speed", "5",
            "--discrete", "0.01", "--json"]
    done = subprocess.run(args, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    block = json.loads(done.stdout)["discrete"]
    x0, Ad, Bd = linear.discrete_step(cm, 5.0, 0.01)
    assert block["states"] == list(cm.states) and block["stepper"] == "rk4"
    assert np.array_equal(np.array(block["A"]), Ad) and np.array_equal(np.array(block["B"]), Bd)
    bad = subprocess.run(args[:-2] + ["-0.01"], capture_output=True, text=True)
    assert bad.returncode == 2 and "positive" in bad.stderr and "Traceback" not in bad.stderr


def test_a_model_generated_without_jacobians_says_how_to_get_them():
    cm = compiled("bicycle_benchmark")
    p = cm.parameters()
    with pytest.raises(UsageError, match="--jacobians"):
        cm.step_jacobian(cm.initial_state({}, p), np.zeros(cm.nin), p, 0.01)
    with pytest.raises(UsageError, match="history"):
        jacobian_model("bicycle_benchmark").step_jacobian(cm.initial_state({}, p), np.zeros(cm.nin), p, 0.01, "abm")
