"""The free bicycle of the paper's §7.3 (after Meijaard et al. 2007): V0y = 4.6 m/s, Omega0y = 0.5
rad/s, no torques. Inside the self-stable range the weave decays, the speed settles, energy is
conserved and the contacts stay on the ground."""
from __future__ import annotations

import numpy as np
import pytest

FREE = {"V0y": 4.6, "Omega0y": 0.5}


def window(run, name, a, b):
    t = run["t"]
    return np.abs(run[name][(t >= a) & (t <= b)]).max()


def drift(cm, run):
    p = cm.parameters()
    E = np.array([cm.energy(x, p)[2] for x in run["x"]])
    return np.max(np.abs(E - E[0])) / abs(E[0])


@pytest.fixture(scope="module")
def runs(bike):
    x0 = bike.initial_state(FREE)
    return {"rk4": bike.simulate(x0, 10.0, 1e-3, "rk4"), "abm": bike.simulate(x0, 10.0, 5e-3, "abm")}


@pytest.mark.parametrize("stepper", ["rk4", "abm"])
def test_weave_decays_and_speed_settles(runs, stepper):
    run = runs[stepper]
    for name in ("Omega0y", "r1dot"):
        early, middle, late = window(run, name, 0, 2), window(run, name, 4, 6), window(run, name, 8, 10)
        assert early > 3 * middle > 9 * late, name
        assert late < 0.06 * early
    t, V = run["t"], run["V0y"]
    tail = V[t >= 8]
    assert tail.max() - tail.min() < 2e-4
    assert tail.mean() > 4.6        # the energy of the weave goes into forward motion


@pytest.mark.parametrize("stepper", ["rk4", "abm"])
def test_energy_and_contacts(runs, stepper):
    run = runs[stepper]
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-9
    for name in ("height_front", "height_rear"):
        assert np.max(np.abs(run[name])) < 1e-10
    for name in ("cv_front_x", "cv_front_y", "cv_front_z", "cv_rear_x", "cv_rear_y", "cv_rear_z"):
        assert np.max(np.abs(run[name])) < 1e-10


@pytest.mark.parametrize("stepper, order", [("rk4", 4), ("abm", 5)])
def test_energy_drift_converges_at_the_steppers_order(bike, stepper, order):
    x0 = bike.initial_state(FREE)
    drifts = [drift(bike, bike.simulate(x0, 10.0, dt, stepper, record=False)) for dt in (4e-3, 2e-3, 1e-3)]
    rates = np.log2(np.array(drifts[:-1]) / np.array(drifts[1:]))
    assert np.all(np.abs(rates - order) < 0.5), (drifts, rates)
    if stepper == "rk4":
        assert drifts[-1] < 1e-9


def test_contact_angles_at_standing(runs, bike):
    """The contact points sit below the hubs when the bicycle stands: psi2 = pi + lambda, psi3 = pi
    (paper §7.3), and they return there as the weave dies out."""
    lam = bike.parameters()[bike.param_names.index("lambda")]
    run = runs["rk4"]
    assert abs(run["psi2"][0] - (np.pi + lam)) < 1e-12 and abs(run["psi3"][0] - np.pi) < 1e-12
    assert abs(run["psi2"][-1] - (np.pi + lam)) < 1e-3 and abs(run["psi3"][-1] - np.pi) < 1e-3
    assert window({"t": run["t"], "d": run["psi2"] - np.pi - lam}, "d", 0, 3) > 1e-3


@pytest.mark.parametrize("stepper", ["rk4", "abm"])
def test_integrate_in_chunks_is_the_step_by_step_stepper(bike, stepper):
    """<prefix>_integrate in two calls (the predictor-corrector's history carried over) gives the
    same states, to the bit, as <prefix>_rk4_step / _abm_step called once per step."""
    x0 = bike.initial_state(FREE)
    ffi, lib, pre = bike.ffi, bike.lib, bike.prefix
    u, pw = np.zeros(bike.nin), bike.workspace(bike.parameters())
    abm = ffi.new(f"{pre}_abm_state *")
    getattr(lib, f"{pre}_abm_init")(abm)
    xs = [x0]
    for _ in range(300):
        x, x_next = np.array(xs[-1]), np.zeros(bike.nx)
        args = [ffi.from_buffer("double[]", a) for a in (x, u, pw)] + [5e-3, ffi.from_buffer("double[]", x_next)]
        st = getattr(lib, f"{pre}_rk4_step")(*args) if stepper == "rk4" else getattr(lib, f"{pre}_abm_step")(abm, *args)
        assert st == 0
        xs.append(x_next)
    run = bike.integrator(stepper)
    a, st_a = run(x0, 120, 5e-3)
    b, st_b = run(a[-1], 180, 5e-3)
    assert st_a == st_b == 0
    np.testing.assert_array_equal(np.vstack([a, b[1:]]), np.array(xs))


def test_integrate_stops_at_a_singular_state(bike):
    """A state whose quaternion is far from unit norm: no step is taken, the status says why."""
    from mmsgen.api import StatusError
    x0 = bike.initial_state(FREE)
    x0[:4] *= 3.0
    states, status = bike.integrator("rk4")(x0, 10, 1e-3)
    assert status == 6 and len(states) == 1           # MMS_ERR_STATE, before the first step
    with pytest.raises(StatusError, match="from t = 0 s") as err:
        bike.simulate(x0, 0.01, 1e-3)
    assert len(err.value.t) == 1 and np.array_equal(err.value.xs[0], x0)    # the run so far: its start
