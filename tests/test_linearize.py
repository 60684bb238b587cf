"""`mmsgen linearize`: the (roll, steer) state-space model of the benchmark bicycle equals
Meijaard's canonical form, A = [[0, I], [-M^-1 (g K0 + v^2 K2), -M^-1 v C1]], B = [0; M^-1]."""
from __future__ import annotations

import json

import numpy as np
import pytest

from mmsgen.analysis import linear
from mmsgen.cli import main

from .conftest import MODELS, ROOT, compiled


def canonical(ref, v):
    c = ref["canonical_matrices_published"]
    M, C1, K0, K2 = (np.array(c[k]) for k in ("M", "C1", "K0", "K2"))
    g = ref["parameters"]["g"]["value"]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Mi @ (g * K0 + v ** 2 * K2), -Mi @ (v * C1)]])
    B = np.vstack([np.zeros((2, 2)), Mi])
    return A, B


@pytest.mark.parametrize("v", [float(v) for v in range(11)] + [2.5, 4.29, 6.02])
def test_restricted_model_matches_meijaard(v, meijaard, capsys):
    try:
        main(["linearize", str(MODELS / "bicycle_benchmark.yaml"), "--speed", str(v), "--json"])
    except SystemExit as exc:
        assert exc.code in (0, None)
    data = json.loads(capsys.readouterr().out)
    r = data["restricted"]
    assert r["states"] == ["roll", "steer", "roll_rate", "steer_rate"]
    A, B = np.array(r["A"]), np.array(r["B"])
    Am, Bm = canonical(meijaard, v)
    # published matrices carry 14-16 digits
    assert np.max(np.abs(A - Am)) < 1e-9
    # Meijaard's steer torque is positive to the right: T_delta = -tau_r1 (r1 > 0 steers left)
    steer_input = -B[:, r["inputs"].index("tau_r1")]
    assert np.max(np.abs(steer_input - Bm[:, 1])) < 1e-9
    assert np.array(data["minimal"]["A"]).shape == (4, 4)


def test_exact_jacobians_match_high_order_differences(meijaard):
    """<prefix>_jacobian (generated with --jacobians) against 8th-order central differences of the
    rhs at 100 random states: 1e-8 relative (the differences themselves are good to ~1e-11)."""
    from mmsgen import api
    from mmsgen.analysis.linear import OFFSETS, STENCIL
    model = api.load(MODELS / "bicycle_benchmark.yaml")
    cm = api.compile(api.generate(model, jacobians=True, prefix="bike_jac"), model)
    p = cm.parameters()
    rng = np.random.default_rng(11)
    h = 1e-3
    worst = 0.0
    for _ in range(100):
        x = cm.initial_state({"V0y": rng.uniform(-6, 6), "Omega0y": rng.normal(), "roll": rng.uniform(-0.5, 0.5),
                              "r1": rng.uniform(-0.8, 0.8), "r1dot": rng.normal(), "yaw": rng.uniform(-3, 3)})
        u = rng.normal(size=cm.nin)
        A, B = cm.jacobian(x, u, p)
        Af, Bf = np.zeros_like(A), np.zeros_like(B)
        for j in range(cm.nx + cm.nin):
            d = np.zeros(cm.nx)
            for w, o in zip(STENCIL, OFFSETS):
                if w:
                    xx, uu = x.copy(), u.copy()
                    if j < cm.nx:
                        xx[j] += o * h
                    else:
                        uu[j - cm.nx] += o * h
                    d += w * cm.rhs(xx, uu, p)
            if j < cm.nx:
                Af[:, j] = d / h
            else:
                Bf[:, j - cm.nx] = d / h
        scale = max(1.0, np.max(np.abs(Af)))
        worst = max(worst, np.max(np.abs(A - Af)) / scale, np.max(np.abs(B - Bf)) / scale)
    assert worst < 1e-8, worst


@pytest.mark.parametrize("stem,trail,grid,dense", [
    ("bicycle_benchmark", 0.005, (0.0, 10.0, 1.0), (2.5, 4.0)),
    ("bicycle_paper", 0.005, (0.0, 10.0, 0.5), (2.2, 3.2)),
])
def test_stable_windows_narrower_than_the_grid_are_found(stem, trail, grid, dense):
    """With a short trail the self-stable window shrinks (0.31 and 0.14 m/s here) and falls between
    two grid points where the bicycle is unstable -- by weave below it, by capsize above -- so the
    overall status is 'unstable' at both: the search follows each mode and finds the window, with
    the boundaries a dense grid (on which the window spans many points) gives."""
    cm = compiled(stem)
    p = cm.parameters({"c": trail})
    a, b, step = grid
    speeds = list(np.arange(a, b + step / 2, step))
    _, bounds, ranges, _ = linear.stability(cm, speeds, p)
    _, _, dense_ranges, _ = linear.stability(cm, list(np.arange(dense[0], dense[1], 0.01)), p)
    assert len(dense_ranges) == 1 and dense_ranges[0][1] - dense_ranges[0][0] < step / 2
    lo, hi = dense_ranges[0]
    assert any(s < lo and hi < s + step for s in speeds)           # the window lies between two grid points
    assert len(ranges) == 1, ranges
    assert abs(ranges[0][0] - lo) < 1e-9 and abs(ranges[0][1] - hi) < 1e-9, (ranges, dense_ranges)
    assert [bd["kind"] for bd in bounds] == ["oscillatory", "real"]


def test_models_without_a_lean_mode_get_clean_output(tmp_path):
    """A differential-drive robot on a caster (two wheels and a point support): at speed 0 its
    reduced block is empty. eig and linearize say so, with a summary line, never an internal error."""
    import subprocess
    import sys
    text = (MODELS / "two_wheeled_robot.yaml").read_text()
    text = text.replace("com: [0, 0, l]", "com: [0.1, 0, l]").replace(
        "  - {name: right, type: disc_wheel, body: wheel_right, radius: r}\n",
        "  - {name: right, type: disc_wheel, body: wheel_right, radius: r}\n"
        "  - {name: caster, type: point_support, body: body, point: [0.3, 0, -r]}\n").replace(
        "independent_velocities: [Omega0y, rLdot, rRdot]", "independent_velocities: [rLdot, rRdot]\n"
        "speed: {velocity: rLdot, scale: r}")
    path = tmp_path / "caster.yaml"
    path.write_text(text)
    for args in (["eig", path, "--speed", "0:2:0.5"], ["linearize", path, "--speed", "0"]):
        res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args), "-q"], capture_output=True,
                             text=True, cwd=ROOT)
        assert res.returncode == 0 and "internal error" not in res.stderr, res.stderr
        assert "summary:" in res.stdout or "none: every coordinate is a deflated one" in res.stdout, res.stdout


def test_a_mode_that_vanishes_at_rest_changes_stability_at_rest():
    """Issue 36, item 6: the car's steer mode is -V/2.6 (every mode of its reduced block at rest is a
    deflated zero). The change of stability is at V = 0 itself -- bisection had said 8.7e-9, where
    |lambda| met the neutral threshold -- and on either side of rest as well, the sign of V deciding."""
    cm = compiled("car_ackermann")
    evs, bounds, ranges, neutral = linear.stability(cm, [0.0, 1.0, 2.0])
    assert len(evs[0]) == 0 and abs(evs[1][0].real / evs[2][0].real - 0.5) < 1e-12   # linear in V through 0
    assert [(bd["speed"], bd["above"]) for bd in bounds] == [(0.0, "stable")]
    assert ranges == [[0.0, 2.0]] and all(a == b for a, b in neutral)
    _, bounds, ranges, _ = linear.stability(cm, [-2.0, -1.0, 0.0, 1.0, 2.0])
    assert [bd["speed"] for bd in bounds] == [0.0, 0.0] and ranges == [[0.0, 2.0]]


def test_eig_and_linearize_say_what_an_empty_block_is():
    """Issue 36, item 6: the row at rest says why it has no eigenvalue, and linearize gives the
    restricted (roll, steer) form's note only when --outputs asks for it."""
    import subprocess
    import sys
    path = MODELS / "car_ackermann.yaml"

    def run(*args):
        res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args), "-q"], capture_output=True,
                             text=True, cwd=ROOT)
        assert res.returncode == 0, res.stderr
        return res.stdout, res.stderr
    out, _ = run("eig", path, "--speed", "0:1:1")
    assert "0.0000  (none: every eigenvalue is a deflated zero" in out
    assert "stability changes at 0.00000000000000 (real; stable above)" in out and "neutral for" not in out
    _, err = run("linearize", path, "--speed", "2")
    assert err == ""
    _, err = run("linearize", path, "--speed", "2", "--outputs", "roll,yaw")
    assert "no restricted form in (roll, yaw)" in err and "has 1 (dFLdot)" in err
