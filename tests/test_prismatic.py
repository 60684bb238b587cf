"""Prismatic joints: the cart of models/cart4.yaml whose load slides fore and aft on a spring
instead of swinging (the model is written from cart4.yaml here). With the wheels rolling, the
cart's side has the inertia a = mc + 4 mw + 4 Iwa / r^2, so the slider and the cart form a
two-mass oscillator: omega^2 = k (a + mp) / (a mp). Energy (with the spring's) is conserved, the
centre of mass of the whole moves at constant generalised momentum, and the C agrees with the
numeric reference."""
from __future__ import annotations

import numpy as np
import pytest

from mmsgen import api
from mmsgen.analysis import linear

from .agreement import assert_agrees_with_reference
from .conftest import MODELS

PIVOT = "    joint: {type: revolute, coordinate: rp, origin: [xp, 0, zp], rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]], axis: z,"
SLIDER = "    joint: {type: prismatic, coordinate: rp, origin: [xp, 0, zp], axis: x,"


@pytest.fixture(scope="module")
def slider(tmp_path_factory):
    text = (MODELS / "cart4.yaml").read_text()
    assert PIVOT in text
    text = text.replace("name: cart4", "name: cart_slider").replace(PIVOT, SLIDER)
    path = tmp_path_factory.mktemp("slider") / "cart_slider.yaml"
    path.write_text(text)
    model = api.load(path)
    assert model.bodies[5].joint.type == "prismatic"
    return api.compile(api.generate(model), model)


def test_two_mass_oscillator(slider):
    par = slider.model.defaults()
    k = 400.0
    a = par["mc"] + 4 * par["mw"] + 4 * par["Iwa"] / par["r"] ** 2
    omega = np.sqrt(k * (a + par["mp"]) / (a * par["mp"]))
    ev = linear.eigenvalues(slider, 0.0, slider.parameters({"kp": k}))
    assert len(ev) == 2 and np.allclose(np.sort(ev.imag), [-omega, omega], rtol=1e-8, atol=0)


def test_energy_momentum_and_reference(slider):
    par = slider.model.defaults()
    k = 400.0
    p = slider.parameters({"kp": k})
    x0 = slider.initial_state({"V0x": 1.0, "rp": 0.05, "rpdot": -0.3}, p)
    run = slider.simulate(x0, 10.0, 1e-3, "rk4", p=p)
    assert np.ptp(run["energy"]) < 1e-9 * np.max(np.abs(run["energy"]))
    a = par["mc"] + 4 * par["mw"] + 4 * par["Iwa"] / par["r"] ** 2
    px = (a + par["mp"]) * run["V0x"] + par["mp"] * run["rpdot"]      # x is cyclic
    assert np.ptp(px) < 1e-10 * abs(px[0]) and np.ptp(run["rp"]) > 0.05
    for name in slider.meta["holonomic"] + slider.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name
    rng = np.random.default_rng(9)
    states = [(slider.initial_state({"yaw": rng.uniform(-3, 3), "rp": 0.2 * rng.normal(), "V0x": rng.normal(),
                                     "rpdot": rng.normal()}, p), rng.normal(size=slider.nin)) for _ in range(50)]
    assert_agrees_with_reference(slider, states, params={"kp": k}, rhs=1e-11, multipliers=None, forces=1e-9,
                                 energy=1e-11)
