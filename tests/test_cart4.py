"""The four-wheeled cart on rigid axles (12 contact rows of rank 9) with a swinging load: the
redundancy reported, energy and every row held over 10 s, two invariants derived by hand, and the
C against the numeric reference.

With x the cart's forward position and theta the load's swing (about the cart's left axis, so its
mass centre is at x - L sin(theta)), the wheels turning by x/r, the reduced Lagrangian is

    T = 1/2 a xdot^2 - mp L cos(theta) xdot thetadot + 1/2 (Ip + mp L^2) thetadot^2,
    a = mc + mp + 4 mw + 4 Iwa / r^2,   V = -mp g L cos(theta) + const.

x is cyclic, so p_x = a xdot - mp L cos(theta) thetadot is conserved; small swings have
omega^2 = mp g L / (Ip + mp L^2 - (mp L)^2 / a)."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from mmsgen.analysis import linear

from .agreement import assert_agrees_with_reference
from .conftest import MODELS, ROOT, compiled, mmsgen_info


@pytest.fixture(scope="module")
def cart():
    return compiled("cart4")


def test_info_reports_the_redundancy():
    out = mmsgen_info(MODELS / "cart4.yaml")
    assert "constraints: 12 rows, rank 9" in out and "redundant: 3" in out
    assert "dropped rows: rr_z, fr_y, fr_z" in out and "not unique" in out
    assert "11 velocities - 9 constraints = 2" in out


def test_energy_momentum_and_constraints_over_10_s(cart):
    par = cart.model.defaults()
    p = cart.parameters()
    run = cart.simulate(cart.initial_state({"V0x": 1.0, "rp": 0.6, "rpdot": -0.5}, p), 10.0, 1e-3, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    a = par["mc"] + par["mp"] + 4 * par["mw"] + 4 * par["Iwa"] / par["r"] ** 2
    px = a * run["V0x"] - par["mp"] * par["L"] * np.cos(run["rp"]) * run["rpdot"]
    assert np.max(np.abs(px - px[0])) < 1e-9 * abs(px[0])
    assert np.ptp(run["V0x"]) > 0.3                             # the load really drives the cart
    for name in cart.meta["holonomic"] + cart.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name         # dropped rows hold as well
    assert np.max(np.abs(run["pitch"])) < 1e-12 and np.max(np.abs(run["roll"])) < 1e-12


def test_small_swing_frequency(cart):
    """Eigenvalues +-i omega of the linearisation at rest; 8th-order differences, 1e-8 relative."""
    par = cart.model.defaults()
    a = par["mc"] + par["mp"] + 4 * par["mw"] + 4 * par["Iwa"] / par["r"] ** 2
    mL = par["mp"] * par["L"]
    omega = np.sqrt(mL * par["g"] / (par["Ip"] + mL * par["L"] - mL ** 2 / a))
    ev = linear.eigenvalues(cart, 0.0, cart.parameters())
    assert len(ev) == 2 and np.max(np.abs(ev.real)) < 1e-8
    assert np.allclose(np.sort(ev.imag), [-omega, omega], rtol=1e-8, atol=0)


def test_c_agrees_with_reference(cart):
    """At random states; the generalised constraint force C^T lambda is unique, lambda is not."""
    p = cart.parameters()
    rng = np.random.default_rng(5)
    states = [(cart.initial_state({"yaw": rng.uniform(-3, 3), "rp": rng.uniform(-2, 2), "V0x": 2 * rng.normal(),
                                   "rpdot": rng.normal(), **{c: rng.normal() for c in ("rRL", "rRR", "rFL", "rFR")}},
                                  p), rng.normal(size=cart.nin)) for _ in range(100)]
    assert_agrees_with_reference(cart, states, multipliers=None, forces=1e-9)


def test_on_an_incline(cart):
    """Gravity leaning by alpha towards +x: x stays cyclic in the kinetic energy, and gravity's
    generalised force on it is M g sin(alpha) (M every mass), so p_x grows as M g sin(alpha) t
    exactly; energy (with the incline's potential) is conserved; the C agrees with the reference."""
    par = cart.model.defaults()
    alpha = 0.1
    p = cart.parameters({"slope": alpha})
    run = cart.simulate(cart.initial_state({"V0x": 1.0, "rp": 0.6, "rpdot": -0.5}, p), 10.0, 1e-3, "rk4", p=p)
    a = par["mc"] + par["mp"] + 4 * par["mw"] + 4 * par["Iwa"] / par["r"] ** 2
    M = par["mc"] + par["mp"] + 4 * par["mw"]
    px = a * run["V0x"] - par["mp"] * par["L"] * np.cos(run["rp"]) * run["rpdot"]
    expected = px[0] + M * par["g"] * np.sin(alpha) * run["t"]
    assert np.max(np.abs(px - expected)) < 1e-9 * np.max(np.abs(expected))
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) < 1e-9 * np.max(np.abs(run["kinetic"]))
    assert run["V0x"][-1] > 9.0                                  # it really rolled downhill
    x = cart.initial_state({"V0x": 1.0, "rp": 0.6, "rpdot": -0.5, "yaw": 0.7}, p)
    assert_agrees_with_reference(cart, [(x, np.zeros(cart.nin))], params={"slope": alpha}, rhs=1e-12,
                                 multipliers=None, forces=1e-9, energy=1e-11)


@pytest.mark.parametrize("ground, message", [
    ("{up: z, forward: x, incline: 2}", "ground.incline: the incline must lie strictly between"),
    ("{up: z, forward: x, slant: 0.1}", "ground.slant"),
])
def test_incline_errors(tmp_path, ground, message):
    text = (MODELS / "cart4.yaml").read_text().replace("ground: {up: z, forward: x, incline: slope}", f"ground: {ground}")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "info", path], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and message in res.stderr, res.stderr


def test_spring_and_damper_at_the_pivot(cart):
    """A torsion spring k adds to gravity's stiffness: omega^2 = (mp g L + k) / (Ip + mp L^2 -
    (mp L)^2 / a); with it alone the energy (with 1/2 k theta^2) is conserved; a damper c removes
    exactly the integral of c thetadot^2 (Simpson's rule on the 1 ms samples, error ~1e-12)."""
    import scipy.integrate
    par = cart.model.defaults()
    k, c = 30.0, 2.0
    a = par["mc"] + par["mp"] + 4 * par["mw"] + 4 * par["Iwa"] / par["r"] ** 2
    mL = par["mp"] * par["L"]
    omega = np.sqrt((mL * par["g"] + k) / (par["Ip"] + mL * par["L"] - mL ** 2 / a))
    p = cart.parameters({"kp": k})
    ev = linear.eigenvalues(cart, 0.0, p)
    assert np.allclose(np.sort(ev.imag), [-omega, omega], rtol=1e-8, atol=0)
    run = cart.simulate(cart.initial_state({"V0x": 1.0, "rp": 0.6}, p), 10.0, 1e-3, "rk4", p=p)
    assert np.ptp(run["energy"]) < 1e-9 * np.max(np.abs(run["energy"]))
    p = cart.parameters({"kp": k, "cp": c})
    run = cart.simulate(cart.initial_state({"V0x": 1.0, "rp": 0.6}, p), 10.0, 1e-3, "rk4", p=p)
    dissipated = scipy.integrate.simpson(c * run["rpdot"] ** 2, x=run["t"])
    drop = run["energy"][0] - run["energy"][-1]
    assert drop > 5.0 and abs(drop - dissipated) < 1e-8 * dissipated
    x = cart.initial_state({"V0x": 1.0, "rp": 0.6, "rpdot": -0.5, "yaw": 0.7}, p)
    assert_agrees_with_reference(cart, [(x, np.zeros(cart.nin))], params={"kp": k, "cp": c}, rhs=1e-12,
                                 multipliers=None, forces=1e-9, energy=1e-11)
