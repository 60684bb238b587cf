"""The bicycle-rider models (a rider leaning on the seat; with arms holding the handlebar; a
suspended fork) against SymBRiM's own derivation of the same components (Kane's
method on sympy.physics.mechanics, in Moore's coordinates; tests/symbrim_peer.py): at random
consistent states the velocities' rates agree to 1e-9 relative, the eigenvalues of the upright
motion over 0-10 m/s to 1e-8; energy is conserved without dampers and torques. SymBRiM's
derivation is cached (by the peer's text and the versions), the first run derives it."""
from __future__ import annotations

import numpy as np
import pytest

from mmsgen.analysis import linear

from .conftest import compiled

from .symbrim_peer import PEER_ONLY, Peer, rate_of, speed_of  # noqa: E402  (SymBRiM is a test dependency: no skip)

# one worker for the whole module: its module-scoped fixtures (tens of seconds each on a
# cold cache) are made once, not once on each pytest-xdist worker (`make test` runs --dist loadgroup)
pytestmark = pytest.mark.xdist_group("symbrim")

MODELS = {
    # mmsgen's model: (SymBRiM's independent speeds besides the rear wheel's, the coordinates a
    # random state draws with their half ranges, SymBRiM's guess of the pitch; the model's nominal
    # angles are the guesses of the others, the arms' among them)
    "bicycle_rider_lean": (["bike_u4", "bike_u7", "seat_u"], {"bike_q4": 0.5, "bike_q7": 0.5, "seat_q": 0.5},
                           {"bike_q5": 0.314}),
    "bicycle_rider_arms": (["bike_u4", "bike_u7", "seat_u", "left_shoulder_u_rotation", "right_shoulder_u_rotation"],
                           {"bike_q4": 0.4, "bike_q7": 0.3, "seat_q": 0.2, "left_shoulder_q_rotation": 0.3,
                            "right_shoulder_q_rotation": 0.3}, {"bike_q5": 0.314}),
    "bicycle_suspension": (["bike_u4", "bike_u7", "front_frame_u"], {"bike_q4": 0.5, "bike_q7": 0.5, "front_frame_q": 0.03},
                           {"bike_q5": 0.314}),
}
# each model's input torque (SymBRiM's symbol, mmsgen's input), its damper, the joint that moves
LOADS = {"bicycle_rider_lean": (("seat_T", "tau_seat_q"), "seat_c", "seat_q"),
         "bicycle_rider_arms": (("seat_T", "tau_seat_q"), "seat_c", "seat_q"),
         "bicycle_suspension": (None, "front_frame_c", "front_frame_q")}


@pytest.fixture(scope="module", params=sorted(MODELS))
def pair(request):
    cm = compiled(request.param)
    return request.param, cm, Peer(request.param, {**PEER_ONLY, **cm.model.defaults()})


def joints_of(cm) -> list:
    return [b.joint.coordinate for b in cm.model.bodies if b.joint is not None]


def random_state(peer, cm, rng, spread=1.0):
    kind = cm.model.name
    speeds, angles, guesses = MODELS[kind]
    values = {**guesses, **cm.model.nominal, "bike_q1": rng.normal(), "bike_q2": rng.normal(), "bike_q3": rng.uniform(-3, 3),
              "bike_q6": rng.uniform(-3, 3), "bike_q8": rng.uniform(-3, 3)}
    for a, half in angles.items():
        values[a] = spread * rng.uniform(-half, half)
    q = peer.close(peer.coordinates(values))
    u = peer.speeds(q, {"bike_u6": rng.normal() * 10, **{s: spread * rng.normal() for s in speeds}})
    return q, u


def test_the_velocity_rates_agree_at_random_states(pair):
    """With a torque at the lean joint (SymBRiM's SideLeanSeatTorque, mmsgen's tau_seat_q), the
    spring and the damper at their defaults."""
    kind, cm, peer = pair
    rng = np.random.default_rng(19)
    p = cm.parameters()
    J = {c: c for c in joints_of(cm)}
    worst = 0.0
    torque = LOADS[kind][0]
    for _ in range(100):
        q, u = random_state(peer, cm, rng)
        tau = 20 * rng.normal() if torque else 0.0
        _, ud = peer.accelerations(q, u, {torque[0]: tau} if torque else {})
        x = peer.mmsgen_state(cm, q, u, J)
        hol, vel = cm.residuals(x, p)
        assert np.max(np.abs(hol)) < 1e-12 and np.max(np.abs(vel)) < 1e-10      # the same state for both
        assert np.allclose(cm.complete(x, p), x, rtol=0, atol=1e-10)           # and the same dependent speeds
        uin = np.zeros(cm.nin)
        if torque:
            uin[cm.meta["inputs"].index(torque[1])] = tau
        xd = cm.rhs(x, uin, p)
        first = cm.meta["states"].index(cm.meta["independent"][0])
        theirs = peer.velocity_rates(q, u, ud, cm, J)
        worst = max(worst, np.max(np.abs(xd[first:] - theirs)) / max(1.0, np.max(np.abs(theirs))))
    assert worst < 1e-9, worst


def peer_eigenvalues(peer, cm, v, h=1e-30):
    """SymBRiM's linearisation about the upright motion at forward speed v, by complex-step
    derivatives of its reduced equations in (roll, steer, leans; their rates)."""
    kind = cm.model.name
    speeds, angles, guesses = MODELS[kind]
    rr = cm.model.defaults()["rear_wheel_r"]
    angles = list(angles)
    n = len(angles)
    centre = {a: cm.model.nominal.get(a, 0.0) for a in angles}     # the arms' swivels at their equilibrium

    def f(z):
        q = peer.close(peer.coordinates({**guesses, **cm.model.nominal,
                                         **{a: centre[a] + z[k] for k, a in enumerate(angles)}}))
        u = peer.speeds(q, {"bike_u6": -v / rr + 0j, **{s: z[n + k] for k, s in enumerate(speeds)}})
        qd, ud = peer.accelerations(q, u)
        return np.array([qd[peer.Q.index(a)] for a in angles] + [ud[peer.U.index(s)] for s in speeds])
    A = np.column_stack([f(np.eye(2 * n)[j] * 1j * h).imag / h for j in range(2 * n)])
    return np.linalg.eigvals(A)


def matched_error(a, b) -> float:
    """The largest distance between the two sets of eigenvalues, paired greedily (nearest first)."""
    a, b = list(a), list(b)
    assert len(a) == len(b), (a, b)
    worst = 0.0
    while a:
        i, j = min(((i, j) for i in range(len(a)) for j in range(len(b))), key=lambda ij: abs(a[ij[0]] - b[ij[1]]))
        worst = max(worst, abs(a.pop(i) - b.pop(j)))
    return worst


def test_the_eigenvalues_agree_from_0_to_10_m_s(pair):
    kind, cm, peer = pair
    p = cm.parameters()
    for v in np.linspace(0.0, 10.0, 21):
        ours = linear.eigenvalues(cm, v, p)         # the heading deflated, though B0 is pitched (Moore's frame)
        theirs = peer_eigenvalues(peer, cm, v)
        scale = max(1.0, np.max(np.abs(theirs)))
        assert matched_error(ours, theirs) < 1e-8 * scale, (v, np.sort_complex(ours), np.sort_complex(theirs))


def test_energy_is_conserved_without_the_damper(pair):
    kind, cm, peer = pair
    _, damper, joint = LOADS[kind]
    p = cm.parameters({damper: 0.0})
    rate = rate_of(cm, joint)
    x = cm.initial_state({"bike_u6": -4.0 / 0.3, "Omega0x": 0.1, rate: 0.2}, p)
    run = cm.simulate(x, 2.0, 5e-4, "rk4", p=p)
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) < 1e-9 * abs(E[0])
    assert np.ptp(run[joint]) > 1e-3                       # the rider leans, the fork works
    for name in cm.meta["holonomic"]:
        assert np.max(np.abs(run[name])) < 1e-10, name


def test_the_peer_helpers_name_the_speeds():
    assert speed_of("bike_q7") == "bike_u7" and speed_of("seat_q") == "seat_u"
    assert speed_of("left_arm_q_elbow_flexion") == "left_arm_u_elbow_flexion"
    cm = compiled("bicycle_rider_lean")
    assert rate_of(cm, "seat_q") == "seat_u"


def test_a_nominal_state_that_is_not_steady_is_said(tmp_path):
    """The arms' nominal swivel is their equilibrium for the default parameters only: with longer
    forearms the arms would swing, and eig and linearize say so rather than print a stability that
    describes no steady motion; at the defaults they say nothing."""
    import subprocess
    import sys
    import warnings
    from mmsgen.analysis.linear import UnsteadyWarning
    from .conftest import MODELS as SHIPPED, ROOT
    cm = compiled("bicycle_rider_arms")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnsteadyWarning)
        linear.eigenvalues(cm, 3.0, cm.parameters())
    with pytest.warns(UnsteadyWarning, match="from the nominal angles is not steady: left_shoulder_u_"):
        linear.eigenvalues(cm, 3.0, cm.parameters({"left_arm_l_forearm": 0.5, "right_arm_l_forearm": 0.5}))
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "eig", str(SHIPPED / "bicycle_rider_arms.yaml"),
                          "--speed", "1:3:1", "-p", "left_arm_l_forearm=0.5", "-q"], capture_output=True, text=True,
                         cwd=ROOT)
    assert res.returncode == 0, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mmsgen: warning: the upright motion at speed 1 from the nominal "
                                                   "angles is not steady") and "more speeds examined)" in lines[0], res.stderr


def test_a_pitched_reference_body_still_finds_the_stable_speeds():
    """Moore's rear frame is pitched along the steer axis at rest, so no axis of B0 is vertical; the
    heading is still deflated (it is no eigenvalue of a steady motion), and eig reports the
    suspended bicycle's self-stable range between the weave and capsize speeds SymBRiM's
    linearisation gives (bisected here on the peer's own eigenvalues)."""
    cm = compiled("bicycle_suspension")
    peer = Peer("bicycle_suspension", {**PEER_ONLY, **cm.model.defaults()})

    def growth(v):
        return float(np.max(peer_eigenvalues(peer, cm, v).real))
    import scipy.optimize as so
    weave, capsize = so.brentq(growth, 3.0, 5.0, xtol=1e-12), so.brentq(growth, 5.0, 7.0, xtol=1e-12)
    _, _, ranges, _ = linear.stability(cm, list(np.linspace(0.0, 10.0, 11)), cm.parameters())
    assert len(ranges) == 1
    assert abs(ranges[0][0] - weave) < 1e-7 and abs(ranges[0][1] - capsize) < 1e-7, (ranges, weave, capsize)
