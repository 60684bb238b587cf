"""The Lagrange multipliers of (9) checked against mechanics, not against themselves."""
from __future__ import annotations

import numpy as np
import pytest

from mmsgen.analysis.reference import Reference, quat_to_R


def weight_split(meijaard):
    b = {k: v["value"] for k, v in meijaard["parameters"].items()}
    m = b["mR"] + b["mB"] + b["mH"] + b["mF"]
    xg = (b["mB"] * b["xB"] + b["mH"] * b["xH"] + b["mF"] * b["w"]) / m
    front = m * b["g"] * xg / b["w"]
    return m, m * b["g"] - front, front


@pytest.mark.parametrize("speed", [0.0, 3.0, 5.0])
def test_normal_forces_follow_the_moment_balance(bike, meijaard, speed):
    """Upright, straight, steady (rest or constant speed): the ground carries the weight, split as
    the moment balance about the contact points says; tangential forces vanish."""
    x = bike.initial_state({"V0y": speed})
    xd, lam = bike.dynamics(x, np.zeros(3), bike.parameters())
    m, rear, front = weight_split(meijaard)
    # lambda1..3: front wheel along s0 (up), n0, a0; lambda4..6: rear wheel (paper, Fig. 8)
    assert abs(lam[0] - front) < 1e-9 * m * 9.81 and abs(lam[3] - rear) < 1e-9 * m * 9.81
    assert np.max(np.abs(lam[[1, 2, 4, 5]])) < 1e-9
    assert np.max(np.abs(xd[10:])) < 1e-12            # steady: no acceleration


def mass_centre(ref, x):
    q, pos, r, _ = ref.split_state(x)
    R = quat_to_R(np.asarray(q, float))
    poses = ref.poses(r)
    total = sum(b["mass"] for b in ref.bodies)
    G = sum(b["mass"] * (Rj @ b["com"] + Pj) for b, (Rj, Pj) in zip(ref.bodies, poses)) / total
    return pos + R @ G, total


def test_momentum_balance_along_the_free_bicycle(bike):
    """At every sample of the free-bicycle run, the contact forces in the ground frame satisfy
    sum(lambda) + m g = m a_G, a_G from the mass centre's motion (4th-order differences of the
    independent reference's mass-centre position over the RK4 trajectory)."""
    ref = Reference(bike.model, independent=bike.meta["independent"])
    dt = 1e-3
    x0 = bike.initial_state({"V0y": 4.6, "Omega0y": 0.5})
    run = bike.simulate(x0, 3.0, dt, "rk4", record=False)
    xs = run["x"]
    G = np.array([mass_centre(ref, x)[0] for x in xs])
    m = mass_centre(ref, xs[0])[1]
    up = np.array(bike.meta["ground_up"])
    p = bike.parameters()
    worst = 0.0
    for k in range(2, len(xs) - 2, 25):
        aG = (-G[k + 2] + 16 * G[k + 1] - 30 * G[k] + 16 * G[k - 1] - G[k - 2]) / (12 * dt * dt)
        R = quat_to_R(xs[k][:4])
        lam = bike.dynamics(xs[k], np.zeros(3), p)[1]
        force = R @ lam[:3] + R @ lam[3:]       # both wheels' forces, F0 axes -> ground axes
        residual = force - m * 9.81 * up - m * aG
        worst = max(worst, np.max(np.abs(residual)))
    print(f"momentum balance residual {worst:.2e} N (weight {m * 9.81:.0f} N)")
    assert worst < 1e-6 * m * 9.81, worst       # the differences' accuracy (dt^4 and rounding / dt^2)
