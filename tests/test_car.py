"""The car with Ackermann steering: a coupling (the steering linkage) closes the tree, and the
answers below are derived by hand, not by mmsgen.

Geometry (wheel base wb, half track d, left steer angle dL > 0 turning left): Ackermann's
condition puts every axle through one centre on the rear axle line, a distance

    R = wb / tan(dL) + d

to the left of the rear axle's middle O0; the right steer angle then satisfies
cot(dR) - cot(dL) = 2 d / wb. With no slip, O0 moves at V0x on a circle of radius R, the chassis
turns at Omega = V0x / R, and the rear wheels spin at (V0x -+ Omega d) / r.

Steady turn: with no steering torque, a constant speed and steer angle are an exact motion. Every
body's mass centre lies on its kingpin or in the chassis, so the ground's forces have no moment
about the kingpins; the total ground force is then (M = mc + 4 mw + 2 mk, G the mass centre)

    sum lambda = M (-Omega^2 (G - C)) + M g up,     C = (0, R, 0) in the chassis' axes,

the centripetal force of the whole car, a check on the multipliers of a redundant set (each is
not unique, their sum is).
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from mmsgen.core.errors import ValidityWarning
from mmsgen.analysis import linear
from mmsgen.analysis.reference import Reference

from .agreement import assert_agrees_with_reference
from .conftest import MODELS, ROOT, compiled, mmsgen_info


@pytest.fixture(scope="module")
def car():
    return compiled("car_ackermann")


def test_info_reports_the_coupling_and_the_rank():
    out = mmsgen_info(MODELS / "car_ackermann.yaml")
    assert "couplings (1):" in out and "ackermann:" in out and "follower dFR" in out
    assert "constraints: 13 rows, rank 10" in out and "not unique" in out
    assert "12 velocities - 10 constraints = 2" in out
    # the car's body is levelled on its four wheels and the linkage closed by its follower
    assert "the projection on the holonomic constraints solves: height, pitch, roll, dFR" in out


def test_steady_turn_follows_ackermann_geometry(car):
    """10 s at 5 m/s and dL = 0.3 rad, RK4 at 1 ms: the circle of radius R to 1e-12 m, the yaw
    rate, the wheel spins and the right steer angle to rounding; the RK4 error of a uniform
    rotation at Omega h = 5e-4 rad a step is below 1e-13 here."""
    par = car.model.defaults()
    wb, d, r = par["wb"], par["d"], par["r"]
    v, dL = 5.0, 0.3
    run = car.simulate(car.initial_state({"V0x": v, "dFL": dL}), 10.0, 1e-3, "rk4")
    R = wb / np.tan(dL) + d
    omega = v / R
    assert np.max(np.abs(1 / np.tan(run["dFR"]) - 1 / np.tan(run["dFL"]) - 2 * d / wb)) < 1e-12
    assert np.max(np.abs(np.hypot(run["x"], run["y"] - R) - R)) < 1e-12 * R
    assert np.max(np.abs(run["V0x"] - v)) < 1e-12 and np.max(np.abs(run["dFL"] - dL)) < 1e-12
    assert np.max(np.abs(run["Omega0z"] - omega)) < 1e-12
    assert np.max(np.abs(run["rRLdot"] - (v - omega * d) / r)) < 1e-10
    assert np.max(np.abs(run["rRRdot"] - (v + omega * d) / r)) < 1e-10
    assert np.max(np.abs(run["V0y"])) < 1e-12
    heading = np.unwrap(np.arctan2(run["rl_hy"], run["rl_hx"]))
    assert np.max(np.abs(heading - omega * run["t"])) < 1e-9


def test_steady_turn_ground_forces(car):
    par = car.model.defaults()
    p = car.parameters()
    v, dL = 5.0, 0.3
    x = car.initial_state({"V0x": v, "dFL": dL}, p)
    xdot, lam = car.dynamics(x, np.zeros(car.nin), p)
    M = par["mc"] + 4 * par["mw"] + 2 * par["mk"]
    G = (par["mc"] * np.array([par["xc"], 0, par["zc"]])
         + 2 * (par["mw"] + par["mk"]) * np.array([par["wb"], 0, 0])) / M
    R = par["wb"] / np.tan(dL) + par["d"]
    omega = v / R
    expected = M * (-omega ** 2 * (G - np.array([0, R, 0])) * np.array([1, 1, 0]) + np.array([0, 0, par["g"]]))
    total = lam[:12].reshape(4, 3).sum(axis=0)
    assert np.max(np.abs(total - expected)) < 1e-9 * M * par["g"]
    assert abs(lam[12]) < 1e-9                 # the linkage carries no torque in a steady turn
    assert np.max(np.abs(xdot[car.states.index("V0x")])) < 1e-12


def test_energy_and_every_constraint_over_10_s(car):
    """A centring spring on the left kingpin makes the steering swing (and the path snake): energy,
    with the spring's, is conserved to 1e-9 (RK4's error: 2.6e-10 at 1 ms, 16 times less at 0.5 ms)
    and every row, the coupling's too, holds to 1e-10."""
    p = car.parameters({"ks": 500.0})
    with pytest.warns(ValidityWarning, match='lift-off'):   # the steer rate's start lifts a wheel for 45 ms: said, and the equations still hold
        run = car.simulate(car.initial_state({"V0x": 5.0, "dFL": 0.3, "dFLdot": -0.5}, p), 10.0, 1e-3, "rk4", p=p)
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    assert np.min(run["dFL"]) < -0.2 and np.ptp(run["V0x"]) > 1e-3        # it really steers
    for name in car.meta["holonomic"] + car.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name
    par = car.model.defaults()
    cot = 1 / np.tan(run["dFR"]) - 1 / np.tan(run["dFL"])
    away = np.abs(run["dFL"]) > 0.05                 # the cotangents are finite away from straight
    assert np.max(np.abs(cot[away] - 2 * par["d"] / par["wb"])) < 1e-9


def test_damper_dissipates_what_it_should(car):
    """The energy lost is the integral of c dFLdot^2 (Simpson's rule on the samples): to 2e-8 at
    0.5 ms, the error falling 16-fold per halving of the step (RK4's), so 1e-7 is the bound."""
    import scipy.integrate
    c = 20.0
    p = car.parameters({"ks": 500.0, "cs": c})
    run = car.simulate(car.initial_state({"V0x": 5.0, "dFL": 0.3}, p), 5.0, 5e-4, "rk4", p=p)
    dissipated = scipy.integrate.simpson(c * run["dFLdot"] ** 2, x=run["t"])
    drop = run["energy"][0] - run["energy"][-1]
    assert drop > 10.0 and abs(drop - dissipated) < 1e-7 * dissipated


def test_the_follower_cannot_be_given(car):
    from mmsgen.api import UsageError
    assert "dFR" not in car.initial_names() and "dFL" in car.initial_names()
    with pytest.raises(UsageError, match="'dFR' follows a coupling"):
        car.initial_state({"dFR": 0.2})


def test_projection_restores_the_linkage(car):
    """The projection moves the follower (dFR) only: a 1e-4 rad error is removed to rounding."""
    p = car.parameters()
    x = car.initial_state({"V0x": 5.0, "dFL": 0.3}, p)
    k = car.states.index("dFR")
    bad = x.copy()
    bad[k] += 1e-4
    fixed = car.project(bad, p)
    assert np.max(np.abs(fixed - x)) < 1e-14
    assert abs(car.residuals(fixed, p)[0][-1]) < 1e-15


def test_c_agrees_with_reference(car):
    """At random states; the generalised constraint force C^T lambda is unique, lambda is not."""
    ref = Reference(car.model, independent=car.meta["independent"])
    p = car.parameters()
    rng = np.random.default_rng(7)

    def states():
        for _ in range(50):
            x = car.initial_state({"yaw": rng.uniform(-3, 3), "dFL": rng.uniform(-0.6, 0.6), "V0x": 3 * rng.normal(),
                                   "dFLdot": rng.normal(), **{c: rng.normal() for c in ("rRL", "rRR", "rFL", "rFR")}},
                                  p)
            assert np.max(np.abs(ref.heights(x))) < 1e-13           # on the manifold, by the reference too
            yield x, rng.normal(size=car.nin)
    assert_agrees_with_reference(car, states(), multipliers=None, forces=1e-9, energy=1e-9)


CAR = (MODELS / "car_ackermann.yaml").read_text()


@pytest.mark.parametrize("old, new, field, words", [
    ("follower: dFR", "follower: dFX", "couplings[0].follower", "unknown joint coordinate 'dFX'"),
    ("follower: dFR", "follower: rFL", "couplings[0].follower", "does not vary with 'rFL'"),
    ("follower: dFR", "", "couplings[0].follower", "missing required field"),
    ("constraint: wb*sin(dFL - dFR) - 2*d*sin(dFL)*sin(dFR)", "constraint: wb*sin(dFL - dFR) - __import__('os')",
     "couplings[0].constraint", ""),
    ("constraint: wb*sin(dFL - dFR) - 2*d*sin(dFL)*sin(dFR)", "constraint: wb + d", "couplings[0].constraint",
     "must depend on joint coordinates"),
    ("constraint: wb*sin(dFL - dFR) - 2*d*sin(dFL)*sin(dFR)", "constraint: log(dFR - dFL)", "couplings[0].constraint",
     "at the nominal joint angles"),
    ("constraint: wb*sin(dFL - dFR) - 2*d*sin(dFL)*sin(dFR)", "constraint: sqrt(0.05 - dFL) - dFR - sqrt(0.05)",
     "couplings[0].constraint", "not defined at the generic configuration"),
    ("  - name: ackermann", "  - name: fr", "couplings[0].name", "already used"),
    ("    description: Ackermann", "    colour: red\n    description: Ackermann", "couplings[0].colour", "unknown field"),
])
def test_coupling_errors(tmp_path, old, new, field, words):
    """Each bad coupling: one line naming the file and field, exit status 2."""
    assert old in CAR
    path = tmp_path / "bad.yaml"
    path.write_text(CAR.replace(old, new))
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "info", path], capture_output=True, text=True, cwd=ROOT)
    msg = res.stderr.strip()
    assert res.returncode == 2 and len(msg.splitlines()) == 1 and "Traceback" not in msg, msg
    assert msg.startswith(f"mmsgen: {path}:") and field in msg and words in msg, msg


def test_locked_differential_carries_half_the_torque_difference(tmp_path):
    """The two-wheeled robot with its wheels locked together by the coupling rR - rL = 0. By
    symmetry the lock must equalise the wheels' net torques (no yaw: equal longitudinal ground
    forces, since lateral ones act along the axle), so its multiplier is (tau_L - tau_R) / 2 (the
    row is (-1, +1) on (rL, rR)); the yaw stays constant; the C agrees with the reference."""
    from mmsgen import api
    text = (MODELS / "two_wheeled_robot.yaml").read_text().replace(
        "independent_velocities: [Omega0y, rLdot, rRdot]",
        "independent_velocities: [Omega0y, rLdot]\ncouplings:\n  - {name: lock, follower: rR, constraint: rR - rL}")
    path = tmp_path / "robot_locked.yaml"
    path.write_text(text)
    model = api.load(path)
    cm = api.compile(api.generate(model), model)
    p = cm.parameters()
    rng = np.random.default_rng(3)
    states = []
    for _ in range(10):
        x = cm.initial_state({"rL": rng.normal(), "Omega0y": rng.normal(), "rLdot": 3 * rng.normal(),
                              "yaw": rng.uniform(-3, 3), "pitch": 0.3 * rng.normal()}, p)
        u = rng.normal(size=2)
        assert abs(cm.dynamics(x, u, p)[1][-1] - (u[0] - u[1]) / 2) < 1e-12
        states.append((x, u))
    assert_agrees_with_reference(cm, states, multipliers=None, forces=1e-9)
    run = cm.simulate(cm.initial_state({"Omega0y": 0.4, "rLdot": 2.0, "yaw": 0.5}, p), 2.0, 1e-3, "rk4",
                      u=np.array([0.5, -0.2]))
    assert np.ptp(run["yaw"]) < 1e-12 and np.max(np.abs(run["phi_lock"])) < 1e-12


@pytest.mark.parametrize("overrides", [{"ks": 500.0}, {"ks": 80.0, "wb": 2.0, "Ik": 0.3, "mc": 900.0, "Icz": 1200.0}])
def test_steering_linearisation(car, overrides):
    """Each knuckle with its wheel has its mass centre on its kingpin, through which the ground's
    forces pass, so only the spring (and the linkage) turn it: I (delta'' + psi'') = torque, with
    I = Ik + Iwd about the kingpin and the chassis yawing at psi' = v delta / wb to first order. The
    linkage makes both steer angles equal at first order, so its torques cancel in the sum:

        delta'' = -(ks / (2 I)) delta - (v / wb) delta' + tau_dFL / (2 I),

    whatever the chassis' mass and inertia. 8th-order differences: 1e-8 relative."""
    par = {**car.model.defaults(), **overrides}
    p = car.parameters(overrides)
    inertia = par["Ik"] + par["Iwd"]
    for v in (0.5, 2.0, 5.0, 10.0):
        A, B, names, inputs = linear.state_space(car, v, p)
        assert names == ["dFL", "dFLdot"]
        expected = np.array([[0.0, 1.0], [-par["ks"] / (2 * inertia), -v / par["wb"]]])
        assert np.max(np.abs(A - expected)) < 1e-8 * np.max(np.abs(expected)), (v, A)
        assert abs(B[1, inputs.index("tau_dFL")] - 1 / (2 * inertia)) < 1e-8 / inertia
