"""The toroidal tyre (models/bicycle_toroidal.yaml): with crown radii 0 it is the knife-edge
benchmark bicycle; with crowns, the contact point sits where the torus geometry puts it, the C
agrees with the numeric reference, and energy and constraints hold over 10 s."""
from __future__ import annotations

import numpy as np
import pytest

from mmsgen.analysis import linear

from .agreement import assert_agrees_with_reference
from .conftest import compiled
from .test_reference import random_states


@pytest.fixture(scope="module")
def tyre():
    return compiled("bicycle_toroidal")


def test_zero_crown_is_the_knife_edge_bicycle(tyre, bike, meijaard):
    """Same state layout, same parameters otherwise: rhs and multipliers agree to 1e-12 relative
    at random states, and so do the published weave and capsize speeds."""
    p0, pb = tyre.parameters({"crR": 0.0, "crF": 0.0}), bike.parameters()
    rng = np.random.default_rng(7)
    for x, u in random_states(bike, rng, 200):
        (xd, lam), (xd_b, lam_b) = tyre.dynamics(x, u, p0), bike.dynamics(x, u, pb)
        assert np.max(np.abs(xd - xd_b)) < 1e-12 * max(1.0, np.max(np.abs(xd_b)))
        assert np.max(np.abs(lam - lam_b)) < 1e-12 * max(1.0, np.max(np.abs(lam_b)))
    _, bounds, _, _ = linear.stability(tyre, [4.0, 4.5, 6.5], p0)
    vw = meijaard["speeds_published"]["weave_speed_vw"]["value"]
    vc = meijaard["speeds_published"]["capsize_speed_vc"]["value"]
    assert abs(bounds[0]["speed"] - vw) < 1e-9 and abs(bounds[1]["speed"] - vc) < 1e-9


@pytest.mark.parametrize("roll", [0.1, 0.3, -0.5])
def test_contact_point_moves_across_the_crown(tyre, roll):
    """Leaning by phi, the rear hub stands (rR - crR) cos(phi) + crR above the ground and the
    contact point lies (rR - crR) sin(phi) to the side of it (a knife edge: rR cos, rR sin)."""
    p = tyre.parameters()
    par = tyre.model.defaults()
    x = tyre.initial_state({"roll": roll}, p)
    y = dict(zip(tyre.outputs, tyre.named_outputs(x, p)))
    rim = par["rR"] - par["crR"]
    assert abs(x[4] - (rim * np.cos(roll) + par["crR"])) < 1e-12          # ground up is x
    assert abs((y["rear_y"] - y["y"]) - rim * np.sin(roll)) < 1e-12
    assert abs(y["rear_x"] - y["x"]) < 1e-12


def test_c_agrees_with_reference(tyre):
    assert_agrees_with_reference(tyre, random_states(tyre, np.random.default_rng(8), 300))


def test_energy_and_constraints_over_10_s(tyre):
    p = tyre.parameters()
    run = tyre.simulate(tyre.initial_state({"V0y": 4.6, "Omega0y": 0.5}, p), 10.0, 1e-3, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for name in tyre.meta["holonomic"] + tyre.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name
    assert np.ptp(run["roll"]) > 0.05                          # it leans, so the contact point moves
