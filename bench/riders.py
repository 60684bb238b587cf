"""`make bench`, the bicycle-rider models: mmsgen against SymBRiM, operation counts and rhs times
measured in the same run (medians of alternating rounds), written to bench/riders.json.

SymBRiM's side is its own derivation (tests/symbrim_peer.py builds the models from its components):
for the leaning rider, Kane's equations with the dependent speeds eliminated symbolically, SymBRiM's
route, whose mass matrix and forcing are CSE'd and printed as C with a dense LU (partial pivoting)
at run time, as a user of sympy's code printers would; for the rider with arms, where that
elimination takes SymPy many minutes, the tree's Kane's equations with all speeds and SymBRiM's
velocity constraints, solved together (the 28 x 28 saddle-point system) by the same LU. The
kinematic equations (qdot from the speeds) are part of both. mmsgen's side is its emitted rhs,
timed by bench/harness.c at the same physical state.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from mmsgen import api  # noqa: E402
from mmsgen.derivation.cse import count_ops  # noqa: E402
from mmsgen.codegen.printer import CPrinter  # noqa: E402
from run import build_harness, run_harness  # noqa: E402
from tests import symbrim_peer as SP  # noqa: E402

CC = os.environ.get("CC", "gcc")
ROUNDS = 5
STATES = {     # a generic consistent state of each model, in SymBRiM's coordinates and speeds
    # 4.5 m/s forward (self-stable), slightly off upright: the harness's 5 s runs stay up
    "bicycle_rider_lean": ({"bike_q3": 0.3, "bike_q4": 0.01, "bike_q5": 0.314, "bike_q7": -0.01, "seat_q": 0.005},
                           {"bike_u4": 0.02, "bike_u6": -15.0, "bike_u7": -0.03, "seat_u": 0.01}),
    # unstable at every speed: timed at its equilibrium at rest, its nominal angles (added below),
    # which holds through the harness's 5 s runs
    "bicycle_rider_arms": ({"bike_q5": 0.314}, {}),
    "bicycle_suspension": ({"bike_q3": 0.3, "bike_q4": 0.01, "bike_q5": 0.314, "bike_q7": -0.01, "front_frame_q": 0.014},
                           {"bike_u4": 0.02, "bike_u6": -15.0, "bike_u7": -0.03, "front_frame_u": 0.01}),
}

HARNESS = r"""
#include "timing.h"
#include <stdio.h>
#include <math.h>
int peer_rhs(const double x[], const double p[], double xdot[]);
#define REPEATS 9
int main(int argc, char **argv)
{
    static double x[NXP], xd[NXP], p[NPP];
    double t[REPEATS], sink = 0;
    int i, r, k, n_calls = 20000;
    if (argc != 1 + NXP + NPP) return 2;
    for (i = 0; i < NXP; ++i) x[i] = atof(argv[1 + i]);
    for (i = 0; i < NPP; ++i) p[i] = atof(argv[1 + NXP + i]);
    for (r = 0; r < REPEATS; ++r) {
        double t0 = now();
        for (k = 0; k < n_calls; ++k) { x[NXP - 1] += 1e-12; peer_rhs(x, p, xd); sink += xd[NXP - 1]; }
        t[r] = (now() - t0) / n_calls;
    }
    qsort(t, REPEATS, sizeof(double), cmp);
    peer_rhs(x, p, xd);
    printf("{\"rhs_ns\": [%.3f, %.3f, %.3f], \"xdot\": [", 1e9 * t[0], 1e9 * t[REPEATS / 2], 1e9 * t[REPEATS - 1]);
    for (i = 0; i < NXP; ++i) printf("%.17g%s", xd[i], i < NXP - 1 ? ", " : "");
    printf("], \"sink\": %g}\n", sink);
    return 0;
}
"""

LU = r"""
/* A x = b in place by Gaussian elimination with partial pivoting (A row major, n x n). */
static void lu_solve(int n, double *A, double *b)
{
    int i, j, k;
    for (k = 0; k < n; ++k) {
        int piv = k;
        for (i = k + 1; i < n; ++i) { if (fabs(A[i * n + k]) > fabs(A[piv * n + k])) piv = i; }
        if (piv != k) {
            for (j = 0; j < n; ++j) { double s = A[k * n + j]; A[k * n + j] = A[piv * n + j]; A[piv * n + j] = s; }
            { double s = b[k]; b[k] = b[piv]; b[piv] = s; }
        }
        for (i = k + 1; i < n; ++i) {
            const double l = A[i * n + k] / A[k * n + k];
            if (l == 0.0) continue;
            for (j = k + 1; j < n; ++j) A[i * n + j] -= l * A[k * n + j];
            b[i] -= l * b[k];
        }
    }
    for (i = n - 1; i >= 0; --i) {
        double s = b[i];
        for (j = i + 1; j < n; ++j) s -= A[i * n + j] * b[j];
        b[i] = s / A[i * n + i];
    }
}
"""


def peer_equations(kind):
    """SymBRiM's equations as plain-symbol matrices: (K, rhs, qdot, q, u, params, n_speeds, route)
    with K [udot; mu] = rhs."""
    bike, system = SP.peer_system(kind)
    t = SP._time()
    if SP.METHOD[kind] == "kane":
        system.form_eoms(constraint_solver="CRAMER")
        q, u = list(system.q), list(system.u)
        qd = system.eom_method.kindiffdict()
        K, rhs = system.mass_matrix, system.forcing
        route = "SymBRiM's Kane's equations, dependent speeds eliminated symbolically (CRAMER)"
    else:
        M, F, A, b, _, qd = SP.tree_with_constraints(system)
        q, u = list(system.q), list(system.u)
        m = A.shape[0]
        K = sp.Matrix(sp.BlockMatrix([[M, A.T], [A, sp.zeros(m, m)]]))
        rhs = sp.Matrix([*F, *(-b)])
        route = "Kane's equations of SymBRiM's tree with all speeds, its velocity constraints solved with them"
    qdot = sp.Matrix([qd[x.diff(t)] for x in q])
    plain = {**{x: SP._symbol(x) for x in q}, **{x: SP._symbol(x) for x in u}}
    others = {f for e in (K, rhs, qdot) for f in e.atoms(sp.core.function.AppliedUndef) if f not in plain}
    plain.update({f: SP._symbol(f) for f in others})
    K, rhs, qdot = (e.xreplace(plain) for e in (K, rhs, qdot))
    params = sorted({s for e in (K, rhs, qdot) for s in e.free_symbols if s.name != "t"} -
                    {plain[x] for x in q + u}, key=str)
    return K, rhs, qdot, [plain[x] for x in q], [plain[x] for x in u], params, len(u), route


def print_peer_c(K, rhs, qdot, qs, us, params, n_speeds, path):
    """peer_rhs(x = (q, u), p) -> xdot = (qdot, udot): K and rhs CSE'd together, then the LU."""
    n = K.shape[0]
    entries = list(K) + list(rhs) + list(qdot)
    repl, red = sp.cse(entries, symbols=sp.numbered_symbols("t"))
    ops = count_ops([e for _, e in repl] + red)
    pr = CPrinter(real="double", macro_prefix="PEER")
    nx = len(qs) + len(us)
    lines = ["/* SymBRiM peer: bench/riders.py */", "#include <math.h>",
             *[f"#define PEER_{f.upper()} {f}" for f in ("sin", "cos", "sqrt", "tan", "pow", "atan2", "fabs")],
             LU, "int peer_rhs(const double x[], const double p[], double xdot[])", "{",
             f"    double K[{n * n}];", f"    double b[{n}];", "    int i;"]
    lines += [f"    const double {s.name} = x[{i}];" for i, s in enumerate(qs + us)]
    lines += [f"    const double {s.name} = p[{i}];" for i, s in enumerate(params)]
    lines += [f"    const double {s.name} = {pr.doprint(e)};" for s, e in repl]
    lines += [f"    K[{k}] = {pr.doprint(e)};" for k, e in enumerate(red[:n * n])]
    lines += [f"    b[{k}] = {pr.doprint(e)};" for k, e in enumerate(red[n * n:n * n + n])]
    lines += [f"    xdot[{k}] = {pr.doprint(e)};" for k, e in enumerate(red[n * n + n:])]
    lines += ["    lu_solve(" + str(n) + ", K, b);",
              f"    for (i = 0; i < {n_speeds}; ++i) xdot[{len(qs)} + i] = b[i];", "    return 0;", "}", ""]
    Path(path).write_text("\n".join(lines))
    return ops, nx


def bench_model(kind):
    model = api.load(ROOT / "models" / f"{kind}.yaml")
    gen = api.generate(model)
    cm = api.compile(gen, model)
    values = {**SP.PEER_ONLY, **model.defaults()}
    peer = SP.Peer(kind, values)
    qv, uv = STATES[kind]
    q = peer.close(peer.coordinates({**model.nominal, **qv}))
    u = peer.speeds(q, uv)
    x_ours = peer.mmsgen_state(cm, q, u, {c: c for c in model.coordinates})
    t0 = time.perf_counter()
    K, rhs, qdot, qs, us, params, n_speeds, route = peer_equations(kind)
    t_derive = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ops_peer, nx = print_peer_c(K, rhs, qdot, qs, us, params, n_speeds, tmp / "peer.c")
        (tmp / "harness.c").write_text(HARNESS)
        exe_peer = tmp / "peer"
        subprocess.run([CC, "-O2", "-std=c99", f"-DNXP={nx}", f"-DNPP={len(params)}", f"-I{ROOT / 'bench'}",
                        str(tmp / "harness.c"), str(tmp / "peer.c"), "-lm", "-o", str(exe_peer)], check=True)
        exe_ours = tmp / "ours"
        build_harness(gen, exe_ours)
        name_q = [s.name for s in qs]
        name_u = [s.name for s in us]
        xp = [float(np.real(q[peer.Q.index(nm)])) for nm in name_q] + \
             [float(np.real(u[peer.U.index(nm)])) for nm in name_u]
        pp = [values[s.name] for s in params]
        rounds = []
        for _ in range(ROUNDS):
            rounds.append({"mmsgen": run_harness(exe_ours, x_ours)["rhs_ns"][1],
                           "peer": run_harness(exe_peer, xp + pp)})
    xdot_peer = np.array(rounds[-1]["peer"]["xdot"])
    _, ud = peer.accelerations(q, u)
    agreement = float(np.max(np.abs(xdot_peer[len(qs):] - np.array([ud[peer.U.index(nm)] for nm in name_u]))))
    ours = [r["mmsgen"] for r in rounds]
    theirs = [r["peer"]["rhs_ns"][1] for r in rounds]
    ratios = [a / b for a, b in zip(ours, theirs)]
    return {"model": kind, "peer_route": route, "peer_derivation_s": t_derive,
            "ops_mmsgen_rhs": gen.meta["ops"]["rhs"], "ops_peer_after_cse": ops_peer,
            "rhs_ns_mmsgen": float(np.median(ours)), "rhs_ns_peer": float(np.median(theirs)),
            "rhs_ns_ratio_mmsgen_over_peer": {"median": float(np.median(ratios)), "min": min(ratios),
                                              "max": max(ratios)},
            "peer_c_against_peer_numpy": agreement, "rounds": ROUNDS}


def main():
    results = [bench_model(k) for k in sorted(SP.BUILDERS)]
    print(f"{'model':22s} {'mmsgen ops':>10s} {'SymBRiM ops':>11s} {'mmsgen ns':>10s} {'SymBRiM ns':>10s} {'ratio':>6s}")
    for r in results:
        print(f"{r['model']:22s} {r['ops_mmsgen_rhs']:10d} {r['ops_peer_after_cse']:11d} {r['rhs_ns_mmsgen']:10.1f} "
              f"{r['rhs_ns_peer']:10.1f} {r['rhs_ns_ratio_mmsgen_over_peer']['median']:6.3f}")
        print(f"    peer: {r['peer_route']}; derived in {r['peer_derivation_s']:.1f} s; its C against its NumPy "
              f"{r['peer_c_against_peer_numpy']:.1e}")
    out = ROOT / "bench" / "riders.json"
    out.write_text(json.dumps({"models": results}, indent=1, sort_keys=True) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
