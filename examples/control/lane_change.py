"""A lane change of the benchmark bicycle, planned with CasADi's Opti and IPOPT on the exported model.

The bicycle runs at 5 m/s (inside its self-stable range) and moves 1 m sideways within 3 s, with
the steer torque as its only input, minimising the integral of the squared torque. The plan is a
direct multiple shooting of the CasADi export of the model (`mmsgen casadi`): N intervals, on each
the torque held and M classic RK4 steps of the exported rhs; the end conditions are the lateral
offset, heading, roll and steer back to zero with their rates.

The check is the emitted C: the optimal torques, held on each interval, are replayed through
<prefix>_rk4_step (the C's own stepper, with its projection on the contacts) at a step ten times
finer than the plan's, and reach the planned final state to 1e-4; along the replay no contact
lifts off or slips (the run pipeline's validity: the normal forces stay positive).

Run: .venv/bin/python examples/control/lane_change.py [OUT_DIR]   (needs: pip install 'mmsgen[control]')
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

import casadi as ca  # noqa: E402

from mmsgen import api  # noqa: E402
from mmsgen.runtime import integrate  # noqa: E402
from mmsgen.runtime.run import recorded  # noqa: E402

MODEL = ROOT / "models" / "bicycle_benchmark.yaml"
SPEED = 5.0          # m/s
OFFSET = 1.0         # m, to the right (Meijaard's y)
HORIZON = 3.0        # s
N, M = 30, 4         # shooting intervals; RK4 steps on each
FINER = 10           # the replay's step: the plan's divided by this


def plan(mod, x0, p):
    """(X, U): the optimal states at the N + 1 nodes and the steer torque on each interval."""
    dt, h = HORIZON / N, HORIZON / N / M
    x, tau = ca.SX.sym("x", mod.NX), ca.SX.sym("tau")
    u = ca.vertcat(tau, ca.DM.zeros(mod.NIN - 1))
    y = x
    for _ in range(M):                                   # classic RK4 of the exported rhs
        k1 = mod.FUNCTIONS["rhs"](y, u, p)
        k2 = mod.FUNCTIONS["rhs"](y + 0.5 * h * k1, u, p)
        k3 = mod.FUNCTIONS["rhs"](y + 0.5 * h * k2, u, p)
        k4 = mod.FUNCTIONS["rhs"](y + h * k3, u, p)
        y = y + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    interval = ca.Function("interval", [x, tau], [y])
    out = {name: i for i, name in enumerate(mod.OUTPUTS)}
    state = {name: i for i, name in enumerate(mod.STATES)}

    opti = ca.Opti()
    X = opti.variable(mod.NX, N + 1)
    U = opti.variable(1, N)
    opti.subject_to(X[:, 0] == x0)
    for k in range(N):
        opti.subject_to(X[:, k + 1] == interval(X[:, k], U[0, k]))
    y_end = mod.FUNCTIONS["outputs"](X[:, N], p)
    for name, value in (("y", OFFSET), ("yaw", 0.0), ("roll", 0.0), ("steer", 0.0)):
        opti.subject_to(y_end[out[name]] == value)
    for name in ("Omega0y", "r1dot"):                     # roll and steer rates
        opti.subject_to(X[state[name], N] == 0.0)
    opti.minimize(dt * ca.sumsqr(U))
    straight = [x0]
    for _ in range(N):
        straight.append(np.array(interval(straight[-1], 0.0)).ravel())
    opti.set_initial(X, np.array(straight).T)
    opti.set_initial(U, 0.0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-12,
                                                 "acceptable_tol": 1e-10, "max_iter": 200})
    sol = opti.solve()
    return np.array(sol.value(X)), np.atleast_1d(np.array(sol.value(U))).ravel()


def replay(cm, x0, U, p):
    """The C's RK4 (with its projection) at the plan's step / FINER, the torque held on each
    interval: (states at the nodes, every state, its inputs, times)."""
    h = HORIZON / N / M / FINER
    nodes, every, inputs = [x0], [x0], []
    x = x0
    for tau in U:
        u = np.zeros(cm.nin)
        u[0] = tau
        xs, st = integrate.integrator(cm, "rk4", p, u)(x, M * FINER, h)
        if st:
            raise RuntimeError(f"the C's step failed with status {st}")
        x = xs[-1]
        nodes.append(x)
        every += list(xs[1:])
        inputs += [u] * (M * FINER)
    inputs.append(inputs[-1])
    return np.array(nodes), np.array(every), np.array(inputs), h * np.arange(len(every))


def main(out_dir=ROOT / "out" / "control") -> dict:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model = api.load(MODEL)
    export = api.export_casadi(model, out_dir / "bicycle_benchmark_casadi.py", force=True)
    mod = api.load_casadi(export.path)
    cm = api.compile(api.generate(model), model)
    p = cm.parameters()
    x0 = cm.initial_state({cm.interface.speed: SPEED / cm.speed_scale(p)}, p)
    X, U = plan(mod, x0, p)
    nodes, every, inputs, t = replay(cm, x0, U, p)
    _, lost, _ = recorded(cm, t, every, inputs, p, located=False)
    hol, vel = zip(*(cm.residuals(x, p) for x in every))
    y_end = cm.named_outputs(nodes[-1], p)
    result = {
        "torque_max": float(np.abs(U).max()), "cost": float(HORIZON / N * np.sum(U ** 2)),
        "final_gap": float(np.abs(nodes[-1] - X[:, -1]).max()),
        "node_gap": float(np.abs(nodes - X.T).max()),
        "lateral": float(y_end[cm.outputs.index("y")]), "yaw": float(y_end[cm.outputs.index("yaw")]),
        "lost": [str(e) for e in lost],
        "residual": float(max(np.abs(np.concatenate(hol)).max(), np.abs(np.concatenate(vel)).max())),
    }
    np.savetxt(out_dir / "lane_change_torque.csv", np.column_stack([np.arange(N) * HORIZON / N, U]),
               delimiter=",", header="t,tau_r1", comments="")
    print(f"lane change of {OFFSET:g} m at {SPEED:g} m/s in {HORIZON:g} s: peak steer torque "
          f"{result['torque_max']:.3f} N m, integral of its square {result['cost']:.4f} N^2 m^2 s")
    print(f"  replayed in the C at {HORIZON / N / M / FINER:g} s: final state within {result['final_gap']:.1e} of "
          f"the plan (every node within {result['node_gap']:.1e}); lateral {result['lateral']:.6f} m, "
          f"yaw {result['yaw']:.1e} rad; contacts: {'kept' if not lost else lost}, residuals "
          f"below {result['residual']:.0e}")
    return result


if __name__ == "__main__":
    main(*sys.argv[1:2])
