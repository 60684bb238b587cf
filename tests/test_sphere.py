"""The sphere contact (tests/models/rolling_ball.yaml): a uniform ball on an incline. Whatever it
spins about, its centre moves like a particle of acceleration 5/7 g sin(slope) down the slope
(m a = m g_t + f and (2/5) m R^2 omegadot = -R n x f with v = omega x R n give a = 5/7 g_t), and
the C agrees with the numeric reference."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mmsgen import api

from .agreement import assert_agrees_with_reference

BALL = Path(__file__).parent / "models" / "rolling_ball.yaml"


@pytest.fixture(scope="module")
def ball():
    model = api.load(BALL)
    return api.compile(api.generate(model), model)


@pytest.mark.parametrize("spin", [(0.0, 5.0, 0.0), (-3.0, 5.0, 20.0)])
def test_centre_accelerates_at_five_sevenths_g_sin_slope(ball, spin):
    """Over 3 s the ball reaches 80 rad/s, so RK4's error is visible: it falls 16-fold per halved
    step (4th order) and is below 2e-9 m at 0.5 ms; heights and energy hold to rounding."""
    par = ball.model.defaults()
    p = ball.parameters()
    wx, wy, wz = spin
    x0 = ball.initial_state({"Omega0x": wx, "Omega0y": wy, "Omega0z": wz}, p)
    a = 5 / 7 * par["g"] * np.sin(par["slope"])
    errors = []
    for h in (1e-3, 5e-4):
        run = ball.simulate(x0, 3.0, h, "rk4", record=False)
        t, xs = run["t"], run["x"]
        # at the identity attitude the body axes are the ground's: v = omega x (R up)
        x_ref = par["R"] * wy * t + 0.5 * a * t ** 2
        y_ref = -par["R"] * wx * t
        errors.append(max(np.max(np.abs(xs[:, 4] - x_ref)), np.max(np.abs(xs[:, 5] - y_ref)), 1e-14))
    assert errors[1] < 2e-9 and (errors[1] < 1e-12 or 10 < errors[0] / errors[1] < 22), errors
    run = ball.simulate(x0, 1.0, 5e-4, "rk4")
    assert np.max(np.abs(run["height_foot"])) < 1e-12 and abs(run["pos_z"][-1] - par["R"]) < 1e-12
    assert np.ptp(run["energy"]) < 1e-9 * np.max(np.abs(run["kinetic"]))


def test_c_agrees_with_reference(ball):
    p = ball.parameters()
    rng = np.random.default_rng(4)
    states = [(ball.initial_state({"yaw": rng.uniform(-3, 3), "roll": rng.uniform(-3, 3), "pitch": rng.uniform(-1.5, 1.5),
                                   "Omega0x": rng.normal(), "Omega0y": rng.normal(), "Omega0z": rng.normal()}, p),
               np.zeros(ball.nin)) for _ in range(100)]
    assert_agrees_with_reference(ball, states, rhs=1e-11)
