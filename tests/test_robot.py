"""The two-wheeled robot (a body on a common wheel axle): a redundant set of contact rows, its
pitch-plane linearisation against the inverted pendulum on wheels derived by hand below, energy and
constraints over 10 s, and the C against the numeric reference.

Hand derivation (planar, x the axle's forward position, theta the body's rotation about the axle,
top moving forward; each wheel turns by x/r absolutely, by x/r - theta relative to the body):

    T = 1/2 a xdot^2 + b cos(theta) xdot thetadot + 1/2 c thetadot^2,   V = mb g l cos(theta)
    a = mb + 2 mw + 2 Iwa / r^2,   b = mb l,   c = Iby + mb l^2

and a torque tau on a wheel does the work tau (dx/r - dtheta). About theta = 0:

    [a b; b c] [xddot; thetaddot] = [0; mb g l theta] + (tau_L + tau_R) [1/r; -1].

Meijaard's pitch (nose up) is -theta, so in (pitch, pitch rate) the state matrix is
[[0, 1], [k, 0]] with k = a mb g l / (a c - b^2), and each torque's column is -(0, e) with e the
theta row of [a b; b c]^-1 [1/r; -1]."""
from __future__ import annotations


import numpy as np
import pytest

from mmsgen.analysis import linear

from .agreement import assert_agrees_with_reference
from .conftest import MODELS, compiled, mmsgen_info


@pytest.fixture(scope="module")
def robot():
    return compiled("two_wheeled_robot")


def pendulum_on_wheels(par):
    a = par["mb"] + 2 * par["mw"] + 2 * par["Iwa"] / par["r"] ** 2
    b, c = par["mb"] * par["l"], par["Iby"] + par["mb"] * par["l"] ** 2
    k = a * par["mb"] * par["g"] * par["l"] / (a * c - b * b)
    e = np.linalg.solve([[a, b], [b, c]], [1 / par["r"], -1.0])[1]
    return np.array([[0.0, 1.0], [k, 0.0]]), np.array([[0.0, 0.0], [-e, -e]])


@pytest.mark.parametrize("overrides", [{}, {"l": 0.7, "mw": 3.0, "r": 0.25, "Iwa": 0.09, "Iwd": 0.05}])
def test_pitch_linearisation_is_the_hand_derived_pendulum(robot, overrides):
    """8th-order differences of the C: truncation below 1e-12 here, rounding about 1e-13 of the
    entries (|k| ~ 40); 1e-8 relative leaves four orders of margin."""
    p = robot.parameters(overrides)
    par = {**robot.model.defaults(), **overrides}
    A, B, names, inputs = linear.restricted_state_space(robot, 0.0, p, ("pitch",))
    A_ref, B_ref = pendulum_on_wheels(par)
    assert names == ["pitch", "pitch_rate"] and inputs == ["tau_rL", "tau_rR"]
    assert np.max(np.abs(A - A_ref)) < 1e-8 * np.max(np.abs(A_ref))
    assert np.max(np.abs(B - B_ref)) < 1e-8 * np.max(np.abs(B_ref))
    # the pendulum's time constant: eigenvalues +-sqrt(k)
    ev = np.sort(np.linalg.eigvals(A).real)
    assert np.allclose(ev, [-np.sqrt(A_ref[1, 0]), np.sqrt(A_ref[1, 0])], rtol=1e-9)


def test_energy_and_constraints_over_10_s(robot):
    """The body hangs below its axle (it passes through the floor: nothing else touches the
    ground) and swings by 0.5 rad while the robot turns and rolls: RK4 at 1 ms."""
    p = robot.parameters()
    x0 = robot.initial_state({"pitch": np.pi - 0.5, "rLdot": 2.0, "rRdot": -1.0, "Omega0y": 0.3}, p)
    run = robot.simulate(x0, 10.0, 1e-3, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    assert np.ptp(run["Omega0y"]) > 2.0 and np.ptp(run["yaw"]) > 1.0    # it swings, and it turns
    for name in robot.meta["holonomic"] + robot.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name         # the dropped row holds too


def test_c_agrees_with_reference(robot):
    """rhs, energy and heights at random states; the multipliers of the redundant set are not
    unique, so the test compares what is: the generalised constraint force C^T lambda."""
    p = robot.parameters()
    rng = np.random.default_rng(11)
    states = [(robot.initial_state({"yaw": rng.uniform(-3, 3), "pitch": rng.uniform(-1.5, 1.5), "rL": rng.normal(),
                                    "rR": rng.normal(), "Omega0y": rng.normal(), "rLdot": 3 * rng.normal(),
                                    "rRdot": 3 * rng.normal()}, p), rng.normal(size=robot.nin)) for _ in range(200)]
    assert_agrees_with_reference(robot, states, multipliers=None, forces=1e-9, energy=1e-11)


def test_info_names_the_redundant_row():
    out = mmsgen_info(MODELS / "two_wheeled_robot.yaml")
    assert "constraints: 6 rows, rank 5" in out and "dropped rows: right_z" in out
    assert "not unique" in out and "8 velocities - 5 constraints = 3" in out
