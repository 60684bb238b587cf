"""Scenarios: the input laws compiled to C, the paper's two experiments, and bad scenario files."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from mmsgen import api
from mmsgen.runtime.tables import read_csv
from mmsgen.model.scenario import load_scenario

from .conftest import ROOT
from .test_multipliers import mass_centre

SCEN = ROOT / "scenarios"


def compiled_scenario(name):
    sc = load_scenario(SCEN / f"{name}.yaml")
    model = api.load(sc.model_path)
    return sc, api.compile(api.generate(model, scenario=sc), model)


def slope(t, ti, tf):
    if t <= ti:
        return 0.0
    if t <= tf:
        s = (t - ti) / (tf - ti)
        return s - math.sin(2 * math.pi * s) / (2 * math.pi)
    return 1.0


def test_turn_laws_in_c_equal_the_paper_equations():
    """<prefix>_inputs against eqs. (18)-(23) written here in Python."""
    sc, cm = compiled_scenario("turn")
    p = cm.parameters()
    rng = np.random.default_rng(7)
    c = sc.constants
    for t in np.linspace(0, 3, 31):
        x = cm.initial_state({"V0y": rng.uniform(3, 7), "r1": rng.uniform(-0.3, 0.3), "roll": rng.uniform(-0.2, 0.2),
                              "Omega0y": rng.normal() * 0.3, "r1dot": rng.normal() * 0.3})
        u = np.zeros(cm.nin)
        st = getattr(cm.lib, f"{cm.prefix}_inputs")(float(t), cm._ptr(x), cm._ptr(cm.workspace(p)), cm._ptr(u))
        assert st == 0
        r1, r3dot = x[7], cm.named_outputs(x, p)[cm.outputs.index("r3dot")]
        if t <= c["t3"]:
            tau1 = -c["Kps"] * (c["r1d"] * slope(t, c["t1"], c["t2"]) - r1)
        else:
            tau1 = -c["Kps"] * (c["r1d"] * (1 - slope(t, c["t3"], c["t4"])) - r1)
        tau3 = c["Kpd"] * (c["r3dot_d"] - r3dot)
        assert abs(u[0] - tau1) < 1e-12 and abs(u[1]) == 0 and abs(u[2] - tau3) < 1e-10


def test_run_writes_csv_and_figures(tmp_path):
    for name in ("free_bicycle", "turn"):
        res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "run", str(SCEN / f"{name}.yaml"), "-o", str(tmp_path),
                              "-q"], capture_output=True, text=True, cwd=ROOT)
        assert res.returncode == 0, res.stderr
        cols = read_csv(tmp_path / f"{name}.csv")
        for col in ("t", "tau_r1", "tau_r3", "lambda4", "N_rear", "N_front", "psi2", "psi3", "front_x", "rear_y",
                    "Flong_front", "Flat_rear"):
            assert col in cols, col
        # the three directions of a contact are orthonormal: the force keeps its length
        for wheel in ("front", "rear"):
            F2 = cols[f"N_{wheel}"] ** 2 + cols[f"Fx_{wheel}"] ** 2 + cols[f"Fy_{wheel}"] ** 2
            G2 = cols[f"N_{wheel}"] ** 2 + cols[f"Flong_{wheel}"] ** 2 + cols[f"Flat_{wheel}"] ** 2
            assert np.allclose(F2, G2, rtol=1e-9)
        if name == "turn":
            # driving the rear wheel shows up as a longitudinal force on it
            assert np.max(np.abs(cols["Flong_rear"])) > 10
        for fig in ("top_view", "rates", "contact_angles", "normal_forces"):
            assert (tmp_path / f"{fig}.png").stat().st_size > 10000
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "plot", str(tmp_path / "turn.csv"), "-o", str(tmp_path / "re")],
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0 and (tmp_path / "re" / "torques.png").exists()


def test_turn_turns_and_recovers():
    sc, cm = compiled_scenario("turn")
    p = cm.parameters()
    t, xs, us = cm.run_scenario(cm.initial_state(sc.initial, p), sc.duration, sc.step, sc.stepper, p)
    y = np.array([cm.named_outputs(x, p) for x in xs])
    yaw = np.unwrap(y[:, cm.outputs.index("yaw")])
    roll = y[:, cm.outputs.index("roll")]
    assert abs(yaw[-1] - yaw[0]) > 1.0                      # a real turn
    assert np.max(np.abs(roll)) < 0.6 and abs(roll[-1]) < 0.02   # upright again (a decaying weave)
    assert abs(xs[-1, cm.states.index("V0y")] - 6.0) < 0.05      # the drive holds the speed


def test_momentum_balance_along_the_turn():
    """Joint torques are internal: sum(lambda) + m g = m a_G holds along the controlled turn too."""
    from mmsgen.analysis.reference import Reference, quat_to_R
    sc, cm = compiled_scenario("turn")
    p = cm.parameters()
    dt = 1e-3
    t, xs, us = cm.run_scenario(cm.initial_state(sc.initial, p), 3.0, dt, "rk4", p)
    ref = Reference(cm.model, independent=cm.meta["independent"])
    G = np.array([mass_centre(ref, x)[0] for x in xs])
    m = mass_centre(ref, xs[0])[1]
    up = np.array(cm.meta["ground_up"])
    worst = 0.0
    for k in range(2, len(xs) - 2, 25):
        aG = (-G[k + 2] + 16 * G[k + 1] - 30 * G[k] + 16 * G[k - 1] - G[k - 2]) / (12 * dt * dt)
        R = quat_to_R(xs[k][:4])
        lam = cm.dynamics(xs[k], us[k], p)[1]
        worst = max(worst, np.max(np.abs(R @ lam[:3] + R @ lam[3:] - m * 9.81 * up - m * aG)))
    # the inputs are held over each step (zero-order hold), so a_G jumps where they do: 1e-3 of the weight
    assert worst < 1e-3 * m * 9.81, worst


BAD = [
    ("unknown variable in a law", "tau_r3: \"Kpd*(r3dot_d - r3dot)\"", "tau_r3: \"Kpd*(r3dot_d - r4dot)\"",
     "inputs.tau_r3", "unknown name 'r4dot'"),
    ("unknown joint", "tau_r3: \"Kpd", "tau_r9: \"Kpd", "inputs.tau_r9", "unknown input 'tau_r9'"),
    ("piecewise without else", "      - {else: 1}\n", "", "functions.fs.piecewise", "must end with {else"),
    ("else not last", "      - {if: \"t <= ti\", then: 0}\n", "      - {else: 2}\n      - {if: \"t <= ti\", then: 0}\n",
     "functions.fs.piecewise[0]", "'else' must be the last piece"),
    ("condition that does not compare", "{if: \"t <= ti\", then: 0}", "{if: \"t + ti\", then: 0}",
     "functions.fs.piecewise[0].if", "must compare"),
    ("unknown field", "stepper: abm\nconstants", "stepper: abm\nspeed: 3\nconstants", "speed", "unknown field"),
]


@pytest.mark.parametrize("case", BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios(tmp_path, case):
    _, old, new, field, words = case
    text = (SCEN / "turn.yaml").read_text()
    assert old in text, old
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1).replace("../models/", str(ROOT / "models") + "/"))
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", "run", str(bad), "-o", str(tmp_path / "o"), "-q"],
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert f"{bad}:" in lines[0] and field in lines[0] and words in lines[0], lines[0]


def test_a_scenario_run_past_its_validity_says_so(tmp_path):
    """`mmsgen run` of a slow throw that falls: the CSV flags the rows where a contact stops pushing
    (valid, as simulate's does), and a one-line warning names it, even with -q."""
    sc = tmp_path / "fall.yaml"
    sc.write_text(f"name: fall\nmodel: {ROOT / 'models' / 'bicycle_benchmark.yaml'}\n"
                  "initial: {V0y: 1.0, Omega0y: 0.5}\nduration: 0.8\nstep: 0.005\nstepper: rk4\n")
    r = subprocess.run([sys.executable, "-m", "mmsgen.cli", "run", sc, "-o", tmp_path / "out", "--no-plots", "-q"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    import re
    m = re.search(r"stops being physics: the normal force on '(\w+)' is below zero from this sample on \(not located: "
                  r"the inputs vary in time\)", r.stderr)
    assert m and r.stderr.count("\n") == 1, r.stderr
    cols = read_csv(tmp_path / "out" / "fall.csv")
    assert cols["valid"][0] == 1 and cols["valid"][-1] == 0
    first = int(np.argmax(cols["valid"] == 0))
    assert cols[f"normal_{m[1]}"][first] < 0 <= cols[f"normal_{m[1]}"][first - 1]   # the flag follows the force
