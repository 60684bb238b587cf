"""An LQR that keeps the benchmark bicycle upright at 2 m/s, run in closed loop in the emitted C.

At 2 m/s the bicycle is below its self-stable speed range (Meijaard et al. 2007: 4.29 to 6.02 m/s)
and falls over without control. The regulator is designed from the linearisation `mmsgen
linearize` gives (the minimal coordinates roll, steer, roll rate, steer rate; checked against
Meijaard's published eigenvalues to 1e-10 in tests/test_meijaard.py), with the steer torque as the
only input. The gains go into a scenario, whose input law the C evaluates at the start of each
step (zero-order hold), and `<prefix>_simulate` runs it: the controller is C, as on a board.

The check is independent of the design: the closed-loop eigenvalues are identified from the
simulated trajectory alone (a least-squares fit of x_{k+1} = Phi x_k on the sampled minimal
coordinates, eigenvalues log(mu)/h) and compared with those of the linear design under the same
zero-order hold, exp(A h) and its input integral.

Run: .venv/bin/python examples/control/lqr_upright.py [OUT_DIR]
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.linalg

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from mmsgen import api  # noqa: E402
from mmsgen.analysis import linear  # noqa: E402
from mmsgen.model.scenario import load_scenario  # noqa: E402
from mmsgen.runtime.run import scenario_run  # noqa: E402

MODEL = ROOT / "models" / "bicycle_benchmark.yaml"
SPEED = 2.0                      # m/s: below the self-stable range
STEP = 0.002                     # s: the scenario's RK4 step, at which the law is sampled
DURATION = 4.0
Q = np.diag([10.0, 1.0, 1.0, 0.1])      # roll, steer (r1), roll rate, steer rate
R = np.array([[1.0]])
# a roll-rate kick and a steer angle, small: the identification below sees the linear dynamics
# (its mismatch grows as the square of the kick: 1e-2 for a kick ten times this one)
KICK = {"Omega0y": 0.005, "r1": 0.001}
FREE = 2.0                       # s: how long the bicycle runs without control


def design(cm, p):
    """(A, b, K): the minimal linearisation at SPEED, the steer torque's column, the LQR gain."""
    A, B, names, inputs = linear.state_space(cm, SPEED, p)
    assert names == ["rot_y", "r1", "Omega0y", "r1dot"], names
    b = B[:, [inputs.index("tau_r1")]]
    P = scipy.linalg.solve_continuous_are(A, b, Q, R)
    K = np.linalg.solve(R, b.T @ P)[0]
    return A, b, K


def held(A, b, K, h):
    """The closed loop's eigenvalues under a zero-order hold of h (continuous-time equivalents
    log(mu)/h): x_{k+1} = (exp(A h) - G K) x_k, G = int_0^h exp(A s) ds b."""
    n = A.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n:] = A * h, b * h
    E = scipy.linalg.expm(block)
    mu = np.linalg.eigvals(E[:n, :n] - E[:n, n:] @ K[None, :])
    return np.sort_complex(np.log(mu.astype(complex)) / h)


def scenario_text(K, speed_name, speed_value) -> str:
    """The scenario: the law tau_r1 = -K z with z = (roll, r1, Omega0y, r1dot) (the minimal chart's
    rot_y is the roll angle to first order, Omega0y its rate). Written by PyYAML's safe emitter, so
    the model's path (a checkout's, with any characters) is quoted as YAML needs."""
    import yaml
    k = [repr(float(v)) for v in K]
    scenario = {
        "name": "lqr_upright",
        "description": "LQR steer control of the benchmark bicycle at 2 m/s",
        "model": MODEL.as_posix(),
        "initial": {speed_name: float(speed_value), **{n: float(v) for n, v in KICK.items()}},
        "duration": DURATION, "step": STEP, "stepper": "rk4",
        "inputs": {"tau_r1": f"-({k[0]}*roll + {k[1]}*r1 + {k[2]}*Omega0y + {k[3]}*r1dot)"},
    }
    return ("# written by examples/control/lqr_upright.py: an LQR on the steer torque at 2 m/s\n"
            + yaml.safe_dump(scenario, sort_keys=False))


def identified(cols, names, h, t_end=2.5):
    """Eigenvalues of the sampled trajectory's best linear map z_{k+1} = Phi z_k (least squares on
    the samples up to t_end), as log(mu)/h."""
    t = np.asarray(cols["t"])
    Z = np.array([np.asarray(cols[nm]) for nm in names])[:, t <= t_end]
    Phi = Z[:, 1:] @ np.linalg.pinv(Z[:, :-1])
    return np.sort_complex(np.log(np.linalg.eigvals(Phi).astype(complex)) / h)


def main(out_dir=ROOT / "out" / "control") -> dict:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model = api.load(MODEL)
    cm = api.compile(api.generate(model), model)
    p = cm.parameters()
    A, b, K = design(cm, p)
    speed_name = cm.interface.speed
    path = out_dir / "lqr_upright.yaml"
    path.write_text(scenario_text(K, speed_name, SPEED / cm.speed_scale(p)))
    sc = load_scenario(path)
    controlled = api.compile(api.generate(model, scenario=sc), model)
    cols, lost, flags, _ = scenario_run(controlled, sc, p)
    assert not lost, lost
    names = ["roll", "r1", "Omega0y", "r1dot"]
    seen = identified(cols, names, STEP)
    predicted = held(A, b, K, STEP)
    # without control, from the same start: it falls
    free = api.compile(api.generate(model), model)
    from mmsgen.runtime import integrate
    x0 = free.initial_state({speed_name: SPEED / free.speed_scale(p), **KICK}, p)
    xs, st = integrate.integrator(free, "rk4", p)(x0, int(round(FREE / STEP)), STEP)
    roll_free = abs(free.named_outputs(xs[-1], p)[free.outputs.index("roll")])
    roll_peak = float(np.max(np.abs(np.asarray(cols["roll"]))))
    result = {
        "K": K.tolist(), "open_loop": np.sort_complex(np.linalg.eigvals(A)).tolist(),
        "closed_loop": np.sort_complex(np.linalg.eigvals(A - b @ K[None, :])).tolist(),
        "predicted_held": predicted.tolist(), "identified": seen.tolist(),
        "mismatch": float(np.max(np.abs(seen - predicted)) / np.max(np.abs(predicted))),
        "roll_end_controlled": float(abs(np.asarray(cols["roll"])[-1])),
        "roll_peak_controlled": roll_peak, "roll_free_end": float(roll_free), "free_status": int(st),
    }
    print(f"LQR at {SPEED:g} m/s: K = {np.array2string(K, precision=4)}")
    print(f"  open loop eigenvalues     {np.array2string(np.sort_complex(np.linalg.eigvals(A)), precision=4)}")
    print(f"  closed loop (linearize)   {np.array2string(predicted, precision=4)}")
    print(f"  closed loop (simulation)  {np.array2string(seen, precision=4)}  (relative mismatch {result['mismatch']:.1e})")
    print(f"  roll with control: at most {roll_peak:.2e} rad, {result['roll_end_controlled']:.1e} rad after "
          f"{DURATION:g} s; without, {roll_free:.3f} rad after {FREE:g} s (falling)")
    return result


if __name__ == "__main__":
    main(*sys.argv[1:2])
