"""Events and the validity of the persistent-contact model (issue: Trust, items 3 and 4): normal
forces that carry the weight, lift-off located against the zero crossing of the multipliers of a
fine fixed-step run, output bounds, --stop-at, and friction cones."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import scipy.interpolate
import scipy.optimize

from mmsgen.core.errors import ValidityWarning
from mmsgen import api
from mmsgen.runtime import events

from .conftest import MODELS, ROOT

BIKE = MODELS / "bicycle_benchmark.yaml"


@pytest.fixture(scope="module")
def bike():
    return api.open_model(BIKE)


@pytest.mark.parametrize("stem", ["bicycle_benchmark", "chaplygin_sleigh", "rolling_disc"])
def test_normal_forces_carry_the_weight_at_rest(stem):
    """At rest on level ground the normal forces sum to m g (the model's masses, summed here)."""
    model = api.load(MODELS / f"{stem}.yaml")
    cm = api.compile(api.generate(model), model)
    p = cm.parameters()
    x = cm.initial_state({}, p)
    _, lam = cm.dynamics(x, np.zeros(cm.nin), p)
    N, T = events.contact_forces(cm, x, lam)
    values = model.defaults()
    mass = sum(float(b.mass.subs({s.symbol: values[s.name] for s in model.parameters})) for b in model.bodies)
    assert abs(N.sum() - mass * values["g"]) < 1e-9 * mass * values["g"]
    assert np.all(T < 1e-9 * mass * values["g"])


def _fine_crossing(t, g):
    """The first zero of the sampled g, by a cubic spline through the samples around its sign change."""
    k = int(np.argmax(np.sign(g) != np.sign(g[0])))
    sl = slice(max(k - 4, 0), k + 4)
    s = scipy.interpolate.CubicSpline(t[sl], g[sl])
    return scipy.optimize.brentq(s, t[k - 1], t[k], xtol=1e-15)


def test_liftoff_agrees_with_the_multipliers_of_a_fine_fixed_step_run(bike):
    """A bicycle kicked into a fast roll (1.5 rad/s at 2 m/s): its rear wheel stops pushing on the
    ground after 0.38 s. The located lift-off time agrees with the zero crossing of that contact's
    normal force interpolated from an RK4 run at 1e-4 s, and the flags mark the samples after it."""
    cm = bike
    p = cm.parameters()
    x0 = cm.initial_state({"V0y": 2.0, "Omega0y": 1.5}, p)
    run = cm.simulate(x0, 0.6, 1e-2, rtol=1e-10, record=False)
    found = cm.locate_events(run["t"], run["x"], ["liftoff"], p=p, rtol=1e-10)
    assert found, "no lift-off"
    first = found[0]
    with pytest.warns(ValidityWarning, match='reached zero'):   # the lift-off this test locates
        fine = cm.simulate(x0, 0.6, 1e-4, "rk4")
    g = fine[f"normal_{first.contact}"]
    te = _fine_crossing(fine["t"], g)
    assert abs(first.t - te) < 1e-7, (first.t, te)
    # the located state: that normal force is zero there, to the accuracy of the located time
    _, lam = cm.dynamics(first.state, np.zeros(cm.nin), p)
    N = events.contact_forces(cm, first.state, lam)[0][[c.name for c in cm.model.contacts].index(first.contact)]
    assert abs(N) < 1e-6
    lost, flags = cm.validity(run["t"], run["x"], p=p, rtol=1e-10)
    assert lost[0].t == pytest.approx(first.t, abs=1e-9)
    assert flags[run["t"] < first.t - 1e-9].all() and not flags[run["t"] > first.t + 0.02].all()


def test_an_output_bound_is_located_to_1e_10_s(bike):
    """|roll| = 1 located by the events against the same crossing found on a dense adaptive run."""
    cm = bike
    p = cm.parameters()
    x0 = cm.initial_state({"V0y": 0.5, "Omega0y": 0.05}, p)
    with pytest.warns(ValidityWarning, match='reached zero'):   # a falling bicycle lifts off near 1.96 s
        run = cm.simulate(x0, 2.5, 1e-2, rtol=1e-11)
    ev = cm.locate_events(run["t"], [np.array([run[n][k] for n in cm.states]) for k in range(len(run["t"]))],
                          ["|roll|=1"], p=p, rtol=1e-11)[0]
    with pytest.warns(ValidityWarning, match='reached zero'):   # the same fall
        dense = cm.simulate(x0, 2.5, 1e-4, rtol=1e-11)
    assert abs(ev.t - _fine_crossing(dense["t"], np.abs(dense["roll"]) - 1.0)) < 1e-10
    y = dict(zip(cm.outputs, cm.named_outputs(ev.state, p)))
    assert abs(abs(y["roll"]) - 1.0) < 1e-9
    assert "roll| reached 1 rad" in ev.what


def _mmsgen(*args):
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                         cwd=ROOT)
    return res.returncode, res.stdout, res.stderr


def test_stop_at_ends_the_run_at_the_event(tmp_path):
    out = tmp_path / "fall.csv"
    code, _, err = _mmsgen("simulate", BIKE, "--duration", "4", "--dt", "0.01", "-i", "V0y=0.5", "-i", "Omega0y=0.05",
                           "--rtol", "1e-10", "--stop-at", "|roll|=1", "-o", out)
    assert code == 0, err
    assert "stopped: |roll| reached 1 rad at t = 1.678" in err
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert abs(abs(data["roll"][-1]) - 1.0) < 1e-9 and abs(data["t"][-1] - 1.678115) < 1e-5
    assert np.all(np.diff(data["t"]) > 0) and data["valid"].all()


def test_a_fixed_step_run_stopped_at_an_event_counts_the_steps_it_took(tmp_path):
    """The summary counts the steps to the event (the rows), not those asked; a cache hit prints no
    'cached 0.00 s' line (issue 36, items 4 and 5)."""
    out = tmp_path / "fall.csv"
    args = ("simulate", BIKE, "--duration", "4", "--dt", "0.005", "-i", "V0y=0.5", "-i", "Omega0y=0.05",
            "--stop-at", "|roll|=1", "-o", out)
    _mmsgen(*args)                                  # the model in the cache
    code, _, err = _mmsgen(*args, "--force")
    assert code == 0, err
    rows = len(np.genfromtxt(out, delimiter=",", names=True))
    assert f"({rows - 1} rk4 steps of the 800 asked)" in err, err
    assert "cached" not in err


def test_friction_reports_slip_and_bad_requests_are_refused(tmp_path):
    out = tmp_path / "fall.csv"
    code, _, err = _mmsgen("simulate", BIKE, "--duration", "2.5", "--dt", "0.01", "-i", "V0y=0.5", "-i",
                           "Omega0y=0.05", "--rtol", "1e-10", "--friction", "0.8", "-o", out)
    assert code == 0, err
    assert "left its friction cone (slip onset) at t = " in err and "valid = 0" in err
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data["valid"][0] == 1 and data["valid"][-1] == 0
    for args, msg in ((["--stop-at", "slip"], "needs a friction coefficient"),
                      (["--stop-at", "rol=1"], "unknown output 'rol'"),
                      (["--stop-at", "|roll|=x"], "is not a number"),
                      (["--friction", "back=0.8"], "unknown contact 'back'"),
                      (["--friction", "-1"], "must be a positive number")):
        code, _, err = _mmsgen("simulate", BIKE, "--duration", "0.1", "--dt", "0.01", "-o", out, "-q", *args)
        assert code == 2 and msg in err and len(err.strip().splitlines()) == 1, err


def test_friction_in_the_model_file(tmp_path):
    text = BIKE.read_text()
    assert "type: disc_wheel, body: front_wheel" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("type: disc_wheel, body: front_wheel", "type: disc_wheel, friction: -0.5, body: front_wheel"))
    code, _, err = _mmsgen("info", bad)
    assert code == 2 and "friction" in err and "bad.yaml" in err, err
    good = tmp_path / "good.yaml"
    good.write_text(text.replace("type: disc_wheel, body: front_wheel", "type: disc_wheel, friction: 0.8, body: front_wheel"))
    model = api.load(good)
    assert [c.friction for c in model.contacts].count(0.8) == 1


def test_the_python_api_says_when_a_run_leaves_the_models_validity():
    """simulate() in Python: a falling bicycle's rear contact stops pushing; the run's columns flag
    the samples (valid = 0), a ValidityWarning names the contact and the time, and last_events holds
    the event; a run that stays valid says nothing."""
    import warnings
    from mmsgen import api
    cm = api.open_model(ROOT / "models" / "bicycle_benchmark.yaml")
    with pytest.warns(api.ValidityWarning, match=r"normal force on 'rear' reached zero.* samples have valid = 0"):
        run = cm.simulate(cm.initial_state({"V0y": 1.0, "Omega0y": 0.5}), 0.8, 0.01)
    assert run["valid"][0] == 1 and run["valid"][-1] == 0
    assert cm.last_events and cm.last_events[0].contact == "rear"
    lam_rear = run["normal_rear"]
    first = int(np.argmax(run["valid"] == 0))
    assert lam_rear[first - 1] > 0 >= lam_rear[first] - 1e-9      # the flag follows the normal force
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run = cm.simulate(cm.initial_state({"V0y": 4.6, "Omega0y": 0.5}), 2.0, 0.01)
    assert run["valid"].all() and cm.last_events == []


def test_liftoff_of_a_redundant_set_is_decided_over_every_load_sharing_it_admits():
    """cart4 stands on four wheels (three of its twelve rows redundant): the multipliers the C
    reports (zero on the dropped rows) are one of a family that exerts the same force. Lift-off is
    that no member has every normal force pushing. The margin (the largest least normal force over
    the family) against an independent computation: the numeric reference's own rows in F0's axes,
    SciPy's null space of their transpose, and a dense scan along it; and the run is valid where the
    reported solution alone had a wheel pulling."""
    import scipy.linalg
    from mmsgen.analysis.reference import Reference, quat_to_R
    cm = api.open_model(ROOT / "models" / "cart4.yaml")
    p = cm.parameters()
    x0 = cm.initial_state({"V0x": 1.0, "rp": 0.6, "rpdot": -0.5}, p)
    run = cm.simulate(x0, 2.0, 1e-3, record=False)
    ref = Reference(cm.model)
    up = np.array([float(c) for c in cm.model.ground.up])
    pulled = 0
    for x in run["x"][::40]:
        lam = cm.dynamics(x, np.zeros(cm.nin), p)[1]
        margin, _ = events.load_margin(cm, x, lam, p)
        R = quat_to_R(x[:4])
        C = ref.constraint_matrix(R, x[7:7 + cm.model.n_joints])
        Z = scipy.linalg.null_space(C.T, rcond=1e-9)
        up0 = R.T @ up
        A = np.zeros((4, len(lam)))
        for i in range(4):
            A[i, 3 * i:3 * i + 3] = up0
        a, B = A @ lam, A @ Z
        d = np.linalg.svd(B)[2][0]                  # the one direction along which the normals move
        b = B @ d
        s = np.linspace(-1, 1, 200001) * 4 * np.abs(a).max() / max(np.abs(b).max(), 1e-300)
        scanned = np.max(np.min(a[:, None] + b[:, None] * s[None, :], axis=0))
        assert margin == pytest.approx(scanned, abs=1e-4 * np.abs(a).max()), (margin, scanned)
        pulled += a.min() < -1e-6 * np.abs(a).max() and margin > 0
    assert pulled > 0              # the old test, on the reported solution alone, flagged these states


def test_a_contact_pulling_from_the_start_is_reported_not_called_valid(tmp_path):
    """The snakeboard's swinging start (V0x 1, rotor 1 rad/s, platforms at 0.2 and -0.1) has a side
    support pulling in every load sharing its redundant rows admit: no guard crosses zero, yet the
    run is not physics from t = 0; the summary must not say 'valid throughout'."""
    cm = api.open_model(MODELS / "snakeboard.yaml")
    p = cm.parameters()
    x0 = cm.initial_state({"V0x": 1.0, "psidot": 1.0, "phif": 0.2, "phib": -0.1}, p)
    lam = cm.dynamics(x0, np.zeros(cm.nin), p)[1]
    assert events.load_margin(cm, x0, lam, p)[0] < -1.0
    with pytest.warns(api.ValidityWarning, match="below zero from the start of the run"):
        run = cm.simulate(x0, 0.5, 1e-3)
    assert run["valid"][0] == 0 and cm.last_events[0].t == 0.0
    r = subprocess.run([sys.executable, "-m", "mmsgen.cli", "simulate", MODELS / "snakeboard.yaml", "--duration", "0.5",
                        "--dt", "0.001", "-i", "V0x=1", "-i", "psidot=1", "-i", "phif=0.2", "-i", "phib=-0.1",
                        "-o", tmp_path / "sb.csv"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and "valid throughout" not in r.stderr and "contacts valid until t = 0 s" in r.stderr, r.stderr
