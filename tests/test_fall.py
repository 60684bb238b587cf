"""A falling bicycle, its steer whipping through 90 degrees, against Kane's method (issue: Trust).

At low speed the benchmark bicycle falls; before the roll reaches 1 rad its steer passes the angle
(about 1.6017 rad) where the declared independent velocities (V0y, Omega0y, r1dot) stop fixing the
motion: there the block C_D of the partition is singular, although nothing in the mechanics is.
The state carries the whole velocity, and the emitted rhs leaves the chart for the constrained
system (9)-(10) near that angle, so the run goes straight through. The reference is an independent
Kane's-method model in Moore's coordinates (tests/kane_bicycle.py: all six speeds kept, the front
contact's constraints appended, no block to invert), integrated by SciPy's DOP853.
"""
from __future__ import annotations


import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from mmsgen.core.errors import ValidityWarning
from mmsgen import api
from mmsgen.analysis.linear import STENCIL, OFFSETS

from .conftest import ROOT
from .kane_bicycle import KaneBicycle

BIKE = ROOT / "models" / "bicycle_benchmark.yaml"


@pytest.fixture(scope="module")
def kane():
    return KaneBicycle()


@pytest.fixture(scope="module")
def bike():
    return api.open_model(BIKE)


def output_rates(cm, x, p, names):
    """d/dt of named outputs along the motion: 8th-order central differences along xdot (the outputs
    are smooth functions of the state, so the derivative along xdot is their rate)."""
    xd = cm.rhs(x, np.zeros(cm.nin), p)
    idx = [cm.outputs.index(n) for n in names]
    h = 1e-3
    acc = np.zeros(len(names))
    for w, o in zip(STENCIL, OFFSETS):
        if w:
            acc += w * cm.named_outputs(x + o * h * xd, p)[idx]
    return acc / h


def moore_state(kane, cm, x, p):
    """Kane's state with the roll, steer and the independent rates (roll rate, rear wheel rate, steer
    rate) of mmsgen's x; pitch and the dependent speeds from Kane's own constraints."""
    y = dict(zip(cm.outputs, cm.named_outputs(x, p)))
    roll_rate, steer_rate = output_rates(cm, x, p, ["roll", "steer"])
    return kane.consistent(y["roll"], y["steer"], roll_rate, y["r3dot"], steer_rate, pitch_guess=-y["pitch"])


def chart_refuses(cm, x, p) -> bool:
    """Does <prefix>_complete refuse x: is the block C_D of the declared velocities near singular?"""
    try:
        cm.complete(x, p)
    except api.StatusError as e:
        assert e.status == 1
        return True
    return False


def crossing(t, y, level):
    """The first time y crosses level, by a cubic through the four samples around it."""
    k = int(np.argmax(np.abs(y) >= level))
    assert k > 2, "no crossing"
    sl = slice(k - 2, k + 2)
    c = np.polyfit(t[sl] - t[k], np.abs(y[sl]), 3)
    return t[k] + scipy.optimize.brentq(lambda s: np.polyval(c, s) - level, t[k - 1] - t[k], 0.0, xtol=1e-15)


@pytest.mark.parametrize("speed, roll_rate", [(0.5, 0.05), (0.4, -0.1), (0.3, 0.15)])
def test_a_falling_bicycle_follows_kanes_method_through_the_steer_whip(kane, bike, speed, roll_rate):
    cm = bike
    p = cm.parameters()
    x0 = cm.initial_state({"V0y": speed, "Omega0y": roll_rate}, p)
    dt, t_end = 1e-3, 2.5
    with pytest.warns(ValidityWarning, match='reached zero'):   # the fall ends past the contacts' validity
        run = cm.simulate(x0, t_end, dt, rtol=1e-10, atol=1e-10)
    t, roll, steer = run["t"], run["roll"], run["steer"]
    fallen = int(np.argmax(np.abs(roll) >= 1.0))
    assert fallen > 0, "the bicycle did not fall"
    # the run passes a configuration where the chart (V0y, Omega0y, r1dot) degenerates
    xs = np.array([run[nm] for nm in cm.states]).T
    assert any(chart_refuses(cm, x, p) for x in xs[:fallen])
    z0 = moore_state(kane, cm, x0, p)
    sol = scipy.integrate.solve_ivp(kane.rhs, (0.0, t[fallen] + 0.01), z0, method="DOP853", rtol=1e-12,
                                    atol=1e-12, t_eval=t[:fallen + 2])
    assert sol.success
    k_roll, k_steer = sol.y[1], sol.y[3]
    n = len(k_roll)
    assert np.abs(roll[:n] - k_roll).max() < 1e-6
    assert np.abs(steer[:n] - k_steer).max() < 1e-6
    for level in (0.3, 0.6, 0.9):
        assert abs(crossing(t[:n], roll[:n], level) - crossing(sol.t, k_roll, level)) < 1e-8, level
    # and the motion stays physical: energy is conserved (no input, no damper) through the whip
    E = run["energy"][:fallen]
    assert np.abs(E - E[0]).max() < 1e-7 * E[0]


def test_states_across_the_degenerate_steer_are_regular(bike):
    """10^5 states across the steer angle where the chart's block is singular (found as the centre
    of the interval where <prefix>_complete refuses), 6e-8 rad apart over +-3e-3 rad, so that both
    switches between the chart and the constrained system are crossed, then 10^5 more 2e-9 rad apart
    over +-1e-4 rad: every rhs call is OK, and xdot and lambda are continuous (no entry more than ten
    times its neighbours')."""
    cm = bike
    p = cm.parameters()
    x0 = cm.initial_state({"V0y": 0.5, "Omega0y": 0.05}, p)
    with pytest.warns(ValidityWarning, match='reached zero'):   # the fall ends past the contacts' validity
        run = cm.simulate(x0, 2.5, 1e-3, rtol=1e-10)
    xs = np.array([run[nm] for nm in cm.states]).T
    # the first state of the run where nu does not fix the motion (its steer depends on the roll)
    i = next(k for k, x in enumerate(xs) if chart_refuses(cm, x, p))
    assert 1.55 < abs(run["steer"][i]) < 1.75
    r1 = cm.states.index("r1")
    grid = xs[i][r1] + np.linspace(-0.02, 0.02, 4001)
    refused = []
    for r in grid:
        x = xs[i].copy()
        x[r1] = r
        if chart_refuses(cm, x, p):
            refused.append(r)
    assert refused, "the chart never degenerates here"
    centre = 0.5 * (min(refused) + max(refused))
    assert max(refused) - min(refused) < 0.01
    pw = cm.workspace(p)
    for half in (3e-3, 1e-4):
        X = np.tile(xs[i], (100_000, 1))
        X[:, r1] = centre + np.linspace(-half, half, len(X))
        (xd,), status = cm.batch("rhs", [X, np.zeros(cm.nin)], pw)
        assert not status.any()
        lam = np.array([cm.dynamics(x, np.zeros(cm.nin), p)[1] for x in X[::50]])
        for arr in (xd, lam):
            a = np.abs(arr)[1:-1]
            nb = np.maximum(np.abs(arr[:-2]), np.abs(arr[2:]))
            assert np.all(a <= 10 * nb + 1e-9), "a jump"
            assert np.abs(np.diff(arr, axis=0)).max() < 1e-3 * max(1.0, np.abs(arr).max())
