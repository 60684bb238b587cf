"""The Chaplygin sleigh (skate + two frictionless supports) against its closed-form solution:
with J = Izz + m a^2 and C = m u0^2 + J w0^2, u(t) = sqrt(C/m) tanh(k (t - t0)) and
w(t) = sqrt(C/J) sech(k (t - t0)), k = a sqrt(m C) / J (u along the blade, w the turning rate)."""
from __future__ import annotations

import math

import numpy as np
import pytest


from .agreement import assert_agrees_with_reference
from .conftest import compiled


@pytest.fixture(scope="module")
def sleigh():
    return compiled("chaplygin_sleigh")


def closed_form(par, u0, w0, t):
    m, a, Izz = par["m"], par["a"], par["Izz"]
    J = Izz + m * a * a
    C = m * u0 ** 2 + J * w0 ** 2
    A, B = math.sqrt(C / m), math.sqrt(C / J)
    k = a * math.sqrt(m * C) / J
    t0 = -math.atanh(u0 / A) / k
    return A * np.tanh(k * (t - t0)), B / np.cosh(k * (t - t0))


def test_closed_form_solution(sleigh):
    par = sleigh.model.defaults()
    u0, w0 = -0.4, 1.5
    run = sleigh.simulate(sleigh.initial_state({"V0x": u0, "Omega0z": w0}), 10.0, 1e-3, "rk4")
    u, w = closed_form(par, u0, w0, run["t"])
    # RK4 at 1 ms: global error ~1e-13 for these time scales; 1e-8 leaves room for rounding
    assert np.max(np.abs(run["V0x"] - u)) < 1e-8
    assert np.max(np.abs(run["Omega0z"] - w)) < 1e-8
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for name in sleigh.meta["holonomic"] + sleigh.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name      # heights, no sliding across the blade


def test_sleigh_c_agrees_with_reference(sleigh):
    rng = np.random.default_rng(3)
    states = [(sleigh.initial_state({"V0x": rng.normal(), "Omega0z": rng.normal() * 2, "yaw": rng.uniform(-3, 3),
                                     "x": rng.normal(), "y": rng.normal()}), np.zeros(sleigh.nin)) for _ in range(200)]
    assert_agrees_with_reference(sleigh, states, rhs=1e-12, multipliers=1e-10)
