"""Loop closures (mmsgen.derivation.loops): a four-bar linkage on a cart (a spherical loop) and a load on a
gimbal held to a hinge (a hinge loop), each checked against something derived by hand — the
four-bar's closure by intersecting two circles, its statics by the moments about the pivots, the
gimbal's swing by cart4's formula with the rings' mass and inertia added — and against the
independent numeric reference, with energy and every loop residual held over a run."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from mmsgen.analysis import linear

from .agreement import assert_agrees_with_reference
from .conftest import MODELS, ROOT, compiled, mmsgen_info

FOURBAR = MODELS / "fourbar_cart.yaml"
GIMBAL = ROOT / "tests" / "models" / "gimbal_cart.yaml"


@pytest.fixture(scope="module")
def fourbar():
    return compiled("fourbar_cart")


@pytest.fixture(scope="module")
def gimbal():
    from mmsgen import api
    model = api.load(GIMBAL)
    return api.compile(api.generate(model), model)


def cross2(a, b) -> float:
    """The moment a x b about the joints' axis (the cart's -y) for vectors of the x-z plane."""
    return a[0] * b[1] - a[1] * b[0]


def linkage_points(par, th1):
    """A, B, C, D of the four-bar in the cart's x-z plane; C by intersecting the circles about B
    (radius l2) and D (radius l3), on the branch above the line BD (the model's nominal, elbow up)."""
    A, D = np.array([par["xa"], par["za"]]), np.array([par["xd"], par["zd"]])
    B = A + par["l1"] * np.array([math.cos(th1), math.sin(th1)])
    BD = D - B
    d = math.hypot(*BD)
    along = (par["l2"] ** 2 - par["l3"] ** 2 + d ** 2) / (2 * d)
    h = math.sqrt(par["l2"] ** 2 - along ** 2)
    e = BD / d
    C = B + along * e + h * np.array([-e[1], e[0]])
    return A, B, C, D


def pin_rows(cm, axes) -> list:
    """The indices of the pin's multipliers along the given axes of F0 (from their documentation)."""
    doc = cm.meta["lambda_doc"]
    return [doc.index(f"force of 'rocker' on 'coupler' at the loop 'pin_c', along the {k} axis of F0") for k in axes]


def test_info_lists_the_loop():
    out = mmsgen_info(FOURBAR)
    assert "loop closures (1):" in out
    assert "pin_c: spherical, point ['l2', '0', '0'] of coupler on ['l3', '0', '0'] of rocker, 3 rows, " \
           "closed through th2, th3" in out
    assert "dropped rows: rr_z, fr_y, fr_z, pin_c_y" in out          # the planar linkage's y row
    assert "13 velocities - 11 constraints = 2" in out
    out = mmsgen_info(GIMBAL)
    assert "hinge_p: hinge" in out and "5 rows, closed through a, c" in out


@pytest.mark.parametrize("th1", [1.5707963, 0.3, -2.0, 3.0])
def test_the_projection_closes_the_loop_where_the_circles_meet(fourbar, th1):
    par = fourbar.model.defaults()
    x = fourbar.initial_state({"th1": th1})
    names = fourbar.meta["states"]
    th2, th3 = x[names.index("th2")], x[names.index("th3")]
    A, B, C, D = linkage_points(par, th1)
    # the coupler's direction is th1 + th2, the rocker's th3 (both from the cart's x towards its z)
    assert np.allclose(B + par["l2"] * np.array([math.cos(th1 + th2), math.sin(th1 + th2)]), C, atol=1e-12)
    assert np.allclose(D + par["l3"] * np.array([math.cos(th3), math.sin(th3)]), C, atol=1e-12)
    assert np.max(np.abs(fourbar.residuals(x, fourbar.parameters())[0])) < 1e-14


def test_statics_by_the_moments_about_the_pivots(fourbar):
    """Cart at rest, crank up: the force F the rocker exerts on the coupler at C makes both the
    rocker (about D) and the coupler (about B) balance; the crank's torque then balances the
    crank about A. With that torque applied nothing accelerates and lambda at the pin is F."""
    par = fourbar.model.defaults()
    g, m1, m2, m3 = par["g"], par["m1"], par["m2"], par["m3"]
    th1 = 1.5707963
    A, B, C, D = linkage_points(par, th1)
    Ga, Gc, Gr = (A + B) / 2, (B + C) / 2, (C + D) / 2
    # rocker: cross2(C - D, -F) + cross2(Gr - D, (0, -m3 g)) = 0; coupler: cross2(C - B, F) + cross2(Gc - B, (0, -m2 g)) = 0
    M = np.array([[(C - D)[1], -(C - D)[0]],      # cross2(C - D, -F), linear in (Fx, Fz)
                  [-(C - B)[1], (C - B)[0]]])     # cross2(C - B, F)
    rhs = np.array([-cross2(Gr - D, (0, -m3 * g)), -cross2(Gc - B, (0, -m2 * g))])
    Fx, Fz = np.linalg.solve(M, rhs)
    on_crank = np.array([Fx, Fz - m2 * g])    # the coupler's pin force on the crank at B
    tau = -cross2(B - A, on_crank) - cross2(Ga - A, (0, -m1 * g))
    p = fourbar.parameters()
    x = fourbar.initial_state({"th1": th1}, p)
    u = np.zeros(fourbar.nin)
    u[fourbar.meta["inputs"].index("tau_th1")] = tau
    xd, lam = fourbar.dynamics(x, u, p)
    n = fourbar.model.n_joints
    assert np.max(np.abs(xd[7 + n:])) < 1e-10, xd[7 + n:]            # every velocity at rest
    got = lam[pin_rows(fourbar, "xyz")]
    assert np.allclose(got, [Fx, 0.0, Fz], rtol=0, atol=1e-9), (got, Fx, Fz)
    assert abs(Fx) > 0.1 and abs(Fz) > 1.0                              # a real load on the pin
    u[fourbar.meta["inputs"].index("tau_th1")] = 0.0                      # without it the crank falls
    assert abs(fourbar.dynamics(x, u, p)[0][7 + n + 1]) > 1.0


def test_energy_and_the_loop_held_over_a_run(fourbar):
    """5 s with the crank turning 2.4 times and the cart rolling: the loop's gap and velocity
    rows stay at rounding level, the energy to 1e-9 (RK4 at 0.5 ms; it is 16 times worse at 1 ms:
    truncation, not a leak)."""
    p = fourbar.parameters()
    run = fourbar.simulate(fourbar.initial_state({"V0x": 0.5, "th1dot": 3.0}, p), 5.0, 5e-4, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    assert np.ptp(run["th1"]) > 2 * np.pi                                # the crank goes round
    for name in ("gap_pin_c_x", "gap_pin_c_z", "cv_pin_c_x", "cv_pin_c_z"):
        assert np.max(np.abs(run[name])) < 1e-12, name
    assert np.ptp(run["V0x"]) > 0.01                                    # the linkage shakes the cart


@pytest.mark.parametrize("which", ["fourbar", "gimbal"])
def test_c_agrees_with_reference(which, request):
    cm = request.getfixturevalue(which)
    rng = np.random.default_rng(19)
    angle, rate = {"fourbar": ("th1", "th1dot"), "gimbal": ("b", "bdot")}[which]
    p = cm.parameters()
    states = [(cm.initial_state({"yaw": rng.uniform(-3, 3), angle: rng.uniform(-1.2, 1.2), "V0x": rng.normal(),
                                 rate: 2 * rng.normal()}, p), rng.normal(size=cm.nin)) for _ in range(100)]
    assert_agrees_with_reference(cm, states, multipliers=None, forces=1e-9, heights=1e-12, energy=1e-12)


def test_the_loop_multipliers_are_unique_and_agree(fourbar):
    """The pin's x and z rows are not redundant with the wheels', so their multipliers are unique."""
    from mmsgen.analysis.reference import Reference
    ref = Reference(fourbar.model, independent=fourbar.meta["independent"])
    p = fourbar.parameters()
    rows = pin_rows(fourbar, "xz")
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = fourbar.initial_state({"th1": rng.uniform(-3, 3), "V0x": rng.normal(), "th1dot": 3 * rng.normal()}, p)
        u = rng.normal(size=fourbar.nin)
        lam = fourbar.dynamics(x, u, p)[1]
        assert np.allclose(lam[rows], ref.accelerations(x, u)[2][rows], rtol=1e-9, atol=1e-9)


def test_gimbal_swings_as_a_hinge(gimbal):
    """The hinge loop keeps a and c at 0, so the load swings about the cart's y alone: small swings
    at omega^2 = mp g L / (J - (mp L)^2 / a) with J = Ip + Ig + mp L^2 (the inner ring turns with
    the swing) and a = mc + mp + mg1 + mg2 + 4 mw + 4 Iwa / r^2; p_x = a xdot - mp L cos(b) bdot
    is conserved over a large swing."""
    par = gimbal.model.defaults()
    a = par["mc"] + par["mp"] + par["mg1"] + par["mg2"] + 4 * par["mw"] + 4 * par["Iwa"] / par["r"] ** 2
    mL = par["mp"] * par["L"]
    omega = math.sqrt(mL * par["g"] / (par["Ip"] + par["Ig"] + mL * par["L"] - mL ** 2 / a))
    ev = linear.eigenvalues(gimbal, 0.0, gimbal.parameters())
    assert len(ev) == 2 and np.max(np.abs(ev.real)) < 1e-8
    assert np.allclose(np.sort(ev.imag), [-omega, omega], rtol=1e-8, atol=0)
    p = gimbal.parameters()
    run = gimbal.simulate(gimbal.initial_state({"V0x": 1.0, "b": 0.6, "bdot": -0.5}, p), 5.0, 5e-4, "rk4")
    px = a * run["V0x"] - mL * np.cos(run["b"]) * run["bdot"]
    assert np.max(np.abs(px - px[0])) < 1e-9 * abs(px[0])
    assert np.max(np.abs(run["a"])) < 1e-12 and np.max(np.abs(run["c"])) < 1e-12
    assert np.max(np.abs(run["energy"] - run["energy"][0])) < 1e-9 * abs(run["energy"][0])
    for name in ("psi_hinge_p_1", "psi_hinge_p_2"):
        assert np.max(np.abs(run[name])) < 1e-12, name


# -- bad loops: one located line, exit 2 -----------------------------------------------------------
BAD = [
    ("unknown body", "    body: coupler\n", "    body: coupling\n", "loops[0].body", ["unknown body 'coupling'"]),
    ("one body", "    other: rocker\n", "    other: coupler\n", "loops[0].other", ["joins two bodies"]),
    ("unknown coordinate", "solve_for: [th2, th3]", "solve_for: [th2, th9]", "loops[0].solve_for", ["th9"]),
    ("off the chain", "solve_for: [th2, th3]", "solve_for: [th2, rRL]", "loops[0].solve_for", ["rRL"]),
    ("too few", "solve_for: [th2, th3]", "solve_for: [th2]", "loops[0].solve_for", ["needs 2 of the coordinates"]),
    ("too many", "solve_for: [th2, th3]", "solve_for: [th1, th2, th3]", "loops[0].solve_for", ["fixes 2 coordinates"]),
    ("listed twice", "solve_for: [th2, th3]", "solve_for: [th2, th2]", "loops[0].solve_for[1]", ["listed twice"]),
    ("over-constrained", "    body: coupler\n    point: [l2, 0, 0]\n    other: rocker\n    other_point: [l3, 0, 0]\n"
     "    solve_for: [th2, th3]\n", "    body: crank\n    point: [l1, 0, 0]\n    other: rocker\n    other_point: [l3, 0, 0]\n",
     "loops[0]", ["over-constrained", "th1, th3"]),
    ("cannot close", "  xd:  {value: 0.6,", "  xd:  {value: 1.2,", "loops[0]", ["close"]),
]


def mmsgen(*args):
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                         cwd=ROOT)
    return res.returncode, res.stdout, res.stderr


@pytest.mark.parametrize("what, old, new, field, words", BAD, ids=[b[0] for b in BAD])
def test_bad_loops_get_one_located_line(tmp_path, what, old, new, field, words):
    text = FOURBAR.read_text()
    assert old in text, old
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new, 1))
    code, _, err = mmsgen("info", path)
    assert code == 2 and "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert f"{path}:" in lines[0] and field in lines[0], lines[0]
    for w in words:
        assert w in lines[0], lines[0]


def test_a_solved_coordinate_is_not_an_initial_value():
    code, _, err = mmsgen("simulate", FOURBAR, "--duration", "0.1", "--dt", "0.01", "-i", "th2=1", "-o", "/dev/null", "-q")
    assert code == 2 and err.strip() == ("mmsgen: error: 'th2' closes the loop 'pin_c': it is solved from the "
                                         "other joint angles, so it cannot be given"), err


def _massless_rocker(tmp_path, keep_loop=True):
    text = (MODELS / "fourbar_cart.yaml").read_text()
    start = text.index("  - name: rocker")
    end = text.index("contacts:", start)
    rocker = text[start:end].replace("mass: m3", "mass: 0").replace(
        "inertia: [[Ia, 0, 0], [0, I3, 0], [0, 0, I3]]", "inertia: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]")
    assert "mass: 0" in rocker and "[[0, 0, 0]" in rocker
    text = text[:start] + rocker + text[end:]
    if not keep_loop:           # the rocker carries nothing then: no loop, and the crank's rate alone
        text = text[:text.index("loops:")] + text[text.index("independent_velocities"):]
        text = text.replace("independent_velocities: [V0x, th1dot]", "independent_velocities: [V0x, th1dot, th3dot]")
    path = tmp_path / ("rocker.yaml" if keep_loop else "loose.yaml")
    path.write_text(text)
    return path


def test_a_massless_body_that_carries_a_loop_point_is_a_carrier(tmp_path):
    """Issue 36, item 25: a massless rocker whose only role is to carry the pin the coupler holds (as
    SymBRiM's massless cranks carry the pedals) loads, and its run conserves energy and holds the
    loop; without the loop it moves nothing and is refused, as before."""
    from mmsgen import api
    model = api.load(_massless_rocker(tmp_path))
    cm = api.compile(api.generate(model), model)
    p = cm.parameters()
    run = cm.simulate(cm.initial_state({"V0x": 1.0, "th1dot": 2.0}), 2.0, 1e-3, p=p)
    E = run["energy"]
    assert np.ptp(E) < 1e-8 * abs(E[0])
    assert max(np.abs(run[k]).max() for k in run if k.startswith("gap_")) < 1e-12
    code = subprocess.run([sys.executable, "-m", "mmsgen.cli", "info", str(_massless_rocker(tmp_path, False))],
                          capture_output=True, text=True, cwd=ROOT)
    assert code.returncode == 2 and "mass must be positive, got 0" in code.stderr, code.stderr
