"""The rolling disc (models/rolling_disc.yaml), a uniform thin disc of radius r: polar inertia
A = m r^2 / 2, diametral B = m r^2 / 4. Linearised about upright rolling at v = r w (Routh): the lean
phi and the heading rate obey

    (B + m r^2) phi'' + (A + m r^2) w psi' - m g r phi = 0,     B psi'' - A w phi' = 0,

so besides a zero eigenvalue (the heading) there is a pair +-lambda with
lambda^2 = (m g r - (A + m r^2) A w^2 / B) / (B + m r^2) = (4/5) (g/r - 3 v^2/r^2): unstable below
the critical speed v_c = sqrt(g r / 3), oscillating above it. The disc is B0 itself, written in a
non-spinning frame, so steady rolling is a steady state of the chart; its forward speed is
declared as r Omega0z (the spin w = Omega0z = v / r)."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import scipy.optimize

from mmsgen.analysis import linear
from mmsgen.analysis.reference import Reference, quat_to_R

from .conftest import MODELS, ROOT, compiled


@pytest.fixture(scope="module")
def disc():
    return compiled("rolling_disc")


def lambda2(cm, v, p):
    """lambda^2 from the reduced block: its eigenvalues are {lambda, -lambda, 0}, so trace(A^2) = 2 lambda^2."""
    A = linear.analyse(cm, v, p).reduced
    assert A.shape == (3, 3)
    return float(np.trace(A @ A)) / 2


def test_non_spinning_frame(disc):
    assert disc.meta["spin_free"] == ["disc"]


@pytest.mark.parametrize("overrides", [{}, {"r": 0.3, "m": 2.0}])
def test_linearisation_and_critical_speed(disc, overrides):
    """8th-order differences: lambda^2 to 1e-8 relative of g/r, and the root of lambda^2(w) at
    sqrt(g / (3 r)), i.e. v_c = sqrt(g r / 3), to 1e-8 relative."""
    par = {**disc.model.defaults(), **overrides}
    p = disc.parameters(overrides)
    g, r = par["g"], par["r"]
    for w in (1.0, 3.0, 6.0, 10.0, 20.0):
        assert abs(lambda2(disc, r * w, p) - 0.8 * (g / r - 3 * w * w)) < 1e-8 * g / r, w
    vc = scipy.optimize.brentq(lambda v: lambda2(disc, v, p), 0.05, 3.0, xtol=1e-14)
    assert abs(vc - np.sqrt(g * r / 3)) < 1e-8 * np.sqrt(g * r / 3)


@pytest.mark.parametrize("overrides", [{}, {"r": 0.3, "m": 2.0}])
def test_mmsgen_eig_finds_the_critical_speed(overrides):
    """`mmsgen eig` on the forward speed r Omega0z: one boundary, at v_c = sqrt(g r / 3) to 1e-8,
    unstable below (a real pair, so the boundary's kind is 'real') and neutral above (an imaginary
    pair: the disc is conservative)."""
    args = [a for k, v in overrides.items() for a in ("-p", f"{k}={v}")]
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "eig", MODELS / "rolling_disc.yaml",
                          "--speed", "0.2:2:0.2", "--json", *args], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    r, g = overrides.get("r", 0.1), 9.81
    vc = np.sqrt(g * r / 3)
    assert [(b["above"], b["kind"]) for b in out["stability_boundaries"]] == [("neutral", "real")]
    assert abs(out["stability_boundaries"][0]["speed"] - vc) < 1e-8 * vc
    assert out["stable_ranges"] == [] and out["neutral_ranges"][0][1] == pytest.approx(2.0)


def test_energy_and_constraints_over_10_s(disc):
    """Rolling at 1 m/s (spin 10 rad/s) with a small lean and wobble: above v_c it keeps rolling."""
    p = disc.parameters()
    run = disc.simulate(disc.initial_state({"Omega0z": 10.0, "roll": 0.05, "Omega0x": 0.2}, p), 10.0, 1e-3, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for name in disc.meta["holonomic"] + disc.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name
    assert np.max(np.abs(run["roll"])) < 0.2 and np.ptp(run["yaw"]) > 0.05


def test_c_agrees_with_reference(disc):
    """The reference turns its frames with the disc: at a state its frame equals the non-spinning
    one, and component rates differ by the spin w a: d/dt|frame = d/dt|body + (w a) x."""
    ref = Reference(disc.model, independent=disc.meta["independent"])
    p = disc.parameters()
    rng = np.random.default_rng(6)
    names = list(disc.model.velocity_names)
    for _ in range(100):
        x = disc.initial_state({"yaw": rng.uniform(-3, 3), "roll": rng.uniform(-1, 1), "Omega0z": 20 * rng.normal(),
                                "Omega0x": rng.normal(), "Omega0y": rng.normal()}, p)
        u = np.zeros(disc.nin)
        xd = disc.rhs(x, u, p)
        v, a, _ = ref.accelerations(x, u)
        spin = np.array([0.0, 0.0, v[5]])
        a_frame = a.copy()
        a_frame[:3] += np.cross(spin, v[:3])
        a_frame[3:6] += np.cross(spin, v[3:6])
        expected = [a_frame[names.index(nm)] for nm in disc.meta["independent"]]
        assert np.max(np.abs(xd[disc.independent_slice] - expected)) < 1e-10 * max(1.0, np.max(np.abs(expected)))
        assert np.max(np.abs(xd[4:7] - quat_to_R(x[:4]) @ v[:3])) < 1e-12 * max(1.0, np.max(np.abs(v)))


def steady_yaw_rate(par, lean, v):
    """Steady rolling on a circle at lean phi (towards the centre) and centre speed v: in the frame
    turning with the yaw rate W, the angular momentum about G, L = B W z + (A q + B W sin phi) n with
    q = -v/r its component on the axle n, turns at W z, and equals the moment of the contact force
    F = m g z - m W v x (centripetal) about G:
        B W^2 sin(phi) cos(phi) - (A/r + m r) W v cos(phi) - m g r sin(phi) = 0.
    The root of small magnitude (W -> -(2/3) g tan(phi)/v for a wide circle) is the rolling one."""
    m, r, g = par["m"], par["r"], par["g"]
    A, B = m * r * r / 2, m * r * r / 4
    a, b, c = B * np.sin(lean) * np.cos(lean), -(A / r + m * r) * v * np.cos(lean), -m * g * r * np.sin(lean)
    roots = np.roots([a, b, c])
    return float(roots[np.argmin(np.abs(roots))])


@pytest.mark.parametrize("lean, v", [(0.3, 1.0), (0.6, 2.0)])
def test_steady_precession_held_for_10_s(disc, lean, v):
    """Started on the steady circle (roll = lean, Omega0x = W cos(lean), Omega0y = 0 and the
    axle's spin Omega0z = v / r), the disc keeps rolling on it for 10 s of RK4 at 1 ms: its centre
    stays at the height r cos(lean) (1e-9 m), moves at v (the speed from second-order differences
    of the position, 1e-6) while its heading turns at W (1e-6), and the energy holds (1e-9)."""
    par = disc.model.defaults()
    W = steady_yaw_rate(par, lean, v)
    p = disc.parameters()
    x0 = disc.initial_state({"roll": lean, "Omega0x": W * np.cos(lean), "Omega0y": 0.0, "Omega0z": v / par["r"]}, p)
    run = disc.simulate(x0, 10.0, 1e-3, "rk4")
    t = run["t"]
    assert np.max(np.abs(run["pos_z"] - par["r"] * np.cos(lean))) < 1e-9
    heading = np.unwrap(np.arctan2(run["rim_hy"], run["rim_hx"]))
    assert np.max(np.abs(np.gradient(heading, t)[2:-2] - W)) < 1e-6 * abs(W)
    speed = np.hypot(np.gradient(run["x"], t), np.gradient(run["y"], t))
    assert np.max(np.abs(speed[2:-2] - v)) < 1e-6 * v
    assert np.ptp(run["energy"]) < 1e-9 * abs(run["energy"][0])
