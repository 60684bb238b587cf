"""The error-controlled integrator (<prefix>_adaptive: Dormand-Prince 5(4), step-size control,
dense output, projection on the contacts) against things nobody here wrote: the Chaplygin sleigh's
closed-form solution, SciPy's DOP853 integrating the same state derivative at a far tighter
tolerance, and the bicycle's energy. Its error follows the tolerance asked for."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

from .conftest import compiled
from .test_sleigh import closed_form


@pytest.fixture(scope="module")
def sleigh():
    return compiled("chaplygin_sleigh")


@pytest.mark.parametrize("rtol,bound", [(1e-6, 1e-5), (1e-9, 1e-8), (1e-12, 1e-10)])
def test_sleigh_closed_form_at_the_tolerance_asked(sleigh, rtol, bound):
    """The error of every output (dense output included: 0.01 s apart, far closer than the steps)
    stays near the tolerance asked, and a tighter tolerance takes more steps."""
    par = sleigh.model.defaults()
    u0, w0 = -0.4, 1.5
    x0 = sleigh.initial_state({"V0x": u0, "Omega0z": w0})
    xs, st, (accepted, rejected, evals) = sleigh.adaptive(x0, 10.0, 0.01, rtol)
    assert st == 0 and len(xs) == 1001
    t = np.arange(1001) * 0.01
    u, w = closed_form(par, u0, w0, t)
    err = max(np.max(np.abs(xs[:, sleigh.states.index("V0x")] - u)),
              np.max(np.abs(xs[:, sleigh.states.index("Omega0z")] - w)))
    assert err < bound, (rtol, err)
    assert evals == 7 * accepted + 6 * rejected    # 6 stages a step, and f at each projected start
    if rtol == 1e-6:
        assert accepted < 200                   # a loose tolerance takes long steps


def test_bicycle_against_scipy_dop853(bike):
    """5 s of the benchmark bicycle at rtol 1e-10 against SciPy's DOP853 on the same rhs at rtol
    1e-13: the states agree to 1e-8 (the rhs keeps the state on the contact manifold up to the
    projection's 1e-14), and the energy is kept to 1e-10."""
    p = bike.parameters()
    x0 = bike.initial_state({"V0y": 4.6, "Omega0y": 0.5, "r1": 0.1}, p)
    xs, st, stats = bike.adaptive(x0, 5.0, 0.05, 1e-10, p=p)
    assert st == 0
    u = np.zeros(bike.nin)
    ref = scipy.integrate.solve_ivp(lambda t, x: bike.rhs(x, u, p), (0, 5.0), x0, method="DOP853", rtol=1e-13,
                                    atol=1e-13, t_eval=np.arange(101) * 0.05)
    assert ref.success
    q = slice(0, 4)
    qs = ref.y.T.copy()
    qs[:, q] /= np.linalg.norm(qs[:, q], axis=1, keepdims=True)
    assert np.max(np.abs(xs - qs)) < 1e-8, np.max(np.abs(xs - qs))
    E = np.array([bike.energy(x, p)[2] for x in xs])
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-10


def test_arguments_and_the_step_floor(bike):
    """Tolerances outside their range are refused (MMS_ERR_ARGUMENT); a tolerance no step can meet
    in the real type ends in MMS_ERR_STEPSIZE with the outputs written so far, never a wrong number
    with an OK status."""
    x0 = bike.initial_state({"V0y": 4.6})
    for rtol in (0.0, -1.0, float("nan")):
        _, st, _ = bike.adaptive(x0, 1.0, 0.1, rtol)
        assert st == 7
    xs, st, _ = bike.adaptive(x0, 1.0, 0.1, 1e-30, atol=0.0)
    assert st == 9 and len(xs) >= 1


def test_cli_rtol(tmp_path):
    import subprocess
    import sys
    from .conftest import MODELS, ROOT
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "simulate", str(MODELS / "bicycle_benchmark.yaml"),
                          "--duration", "2", "--dt", "0.01", "-i", "V0y=4.6", "-i", "Omega0y=0.5", "--rtol", "1e-9",
                          "-o", str(tmp_path / "a.csv")], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert "adaptive steps" in res.stderr and "rtol 1e-09" in res.stderr
    rows = (tmp_path / "a.csv").read_text().splitlines()
    assert len(rows) == 202 and abs(float(rows[-1].split(",")[0]) - 2.0) < 1e-12


def test_no_sliver_step_at_the_end(sleigh):
    """A step that ends within the step floor of t-end takes the run to t-end: a first step of
    dt - 1e-16 used to leave a 1e-16 step that finished the run and then reported
    MMS_ERR_STEPSIZE with every output written."""
    x0 = sleigh.initial_state({"V0x": 0.0, "Omega0z": 0.0})      # at rest: the controller grows the step
    xs, st, (accepted, _, _) = sleigh.adaptive(x0, 0.1, 0.1, 1e-8, h0=0.1 - 1e-16)
    assert st == 0 and len(xs) == 2 and accepted == 1
