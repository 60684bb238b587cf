"""The peer: the Whipple bicycle by Kane's method (sympy.physics.mechanics), emitted as C.

This is the model users would pick instead of mmsgen: the benchmark bicycle as set up in SymPy's
own test (sympy/physics/mechanics/tests/test_kane3.py::test_bicycle, Moore's coordinates), kept
nonlinear, with every parameter a run-time input.  Pipeline, timed stage by stage:

  derivation   KanesMethod(...).kanes_equations -> mass matrix M (6x6 with the constraint rows) and
               forcing f, the kinematic differential equations q' = u substituted. The dependent
               speeds are solved by Cramer's rule (constraint_solver="CRAMER"), SymPy's documented
               remedy for its default LU's zero divisions: with the LU, a pivot of the velocity
               constraints vanishes on the holonomic manifold, so the expressions are 0/0 there and
               the double C is off by 30% at a generic state (steer acceleration 10.51 for 13.53)
  CSE          sympy.cse of M and f together
  solve        u' = M^-1 f by an LU on the CSE'd entries (a fresh symbol per step, no pivoting:
               the diagonal pivots are checked at the benchmark state)
  printing     the same C printer and operation counter as mmsgen's
  compile      gcc -O2

State x = (q1 yaw, q2 roll, q4 pitch, q5 steer, u1..u6); rhs xdot = (u1, u2, u4, u5, u').
"""
from __future__ import annotations

import math
import time

import sympy as sp
from sympy.physics.mechanics import KanesMethod, Point, ReferenceFrame, RigidBody, dot, dynamicsymbols, inertia

PARAMS = ["WFrad", "WRrad", "htangle", "forkoffset", "forklength", "framelength", "forkcg1", "forkcg3",
          "framecg1", "framecg3", "Iwr11", "Iwr22", "Iwf11", "Iwf22", "Iframe11", "Iframe22", "Iframe33",
          "Iframe31", "Ifork11", "Ifork22", "Ifork33", "Ifork31", "g", "mframe", "mfork", "mwf", "mwr"]


def whipple(P: dict):
    """The Whipple bicycle of SymPy's test in Moore's coordinates, parameters P (name -> symbol or
    number): (N, Y, bodies, forces, kinematic equations, front contact point, rear contact point,
    q = (q1, q2, q4, q5), u = (u1..u6)). Shared with the independent long-run model of the tests
    (tests/kane_bicycle.py), which keeps all six speeds instead of eliminating three."""
    q1, q2, q4, q5 = dynamicsymbols("q1 q2 q4 q5")
    q1d, q2d, q4d, q5d = dynamicsymbols("q1 q2 q4 q5", 1)
    u1, u2, u3, u4, u5, u6 = dynamicsymbols("u1:7")
    N = ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", [q1, N.z])               # yaw about the vertical (z up)
    R = Y.orientnew("R", "Axis", [q2, Y.x])               # roll about the heading
    Frame = R.orientnew("Frame", "Axis", [q4 + P["htangle"], R.y])   # pitch; x along the steer axis
    WR = ReferenceFrame("WR")
    TempFrame = Frame.orientnew("TempFrame", "Axis", [-P["htangle"], Frame.y])
    Fork = Frame.orientnew("Fork", "Axis", [q5, Frame.x])  # steer about the steer axis
    TempFork = Fork.orientnew("TempFork", "Axis", [-P["htangle"], Fork.y])
    WF = ReferenceFrame("WF")
    # points: rear contact -> rear hub -> frame mass centre, steer point -> fork, front hub -> front contact
    WR_cont = Point("WR_cont")
    WR_mc = WR_cont.locatenew("WR_mc", P["WRrad"] * R.z)
    Steer = WR_mc.locatenew("Steer", P["framelength"] * Frame.z)
    Frame_mc = WR_mc.locatenew("Frame_mc", -P["framecg1"] * Frame.x + P["framecg3"] * Frame.z)
    Fork_mc = Steer.locatenew("Fork_mc", -P["forkcg1"] * Fork.x + P["forkcg3"] * Fork.z)
    WF_mc = Steer.locatenew("WF_mc", P["forklength"] * Fork.x + P["forkoffset"] * Fork.z)
    WF_cont = WF_mc.locatenew("WF_cont", P["WFrad"] * (dot(Fork.y, Y.z) * Fork.y - Y.z).normalize())
    Y.set_ang_vel(N, u1 * Y.z)
    R.set_ang_vel(Y, u2 * R.x)
    WR.set_ang_vel(Frame, u3 * Frame.y)
    Frame.set_ang_vel(R, u4 * Frame.y)
    Fork.set_ang_vel(Frame, u5 * Fork.x)
    WF.set_ang_vel(Fork, u6 * Fork.y)
    WR_cont.set_vel(N, 0)
    WR_mc.v2pt_theory(WR_cont, N, WR)
    Steer.v2pt_theory(WR_mc, N, Frame)
    Frame_mc.v2pt_theory(WR_mc, N, Frame)
    Fork_mc.v2pt_theory(Steer, N, Fork)
    WF_mc.v2pt_theory(Steer, N, Fork)
    WF_cont.v2pt_theory(WF_mc, N, WF)
    bodies = [
        RigidBody("BodyFrame", Frame_mc, Frame, P["mframe"],
                  (inertia(TempFrame, P["Iframe11"], P["Iframe22"], P["Iframe33"], 0, 0, P["Iframe31"]), Frame_mc)),
        RigidBody("BodyFork", Fork_mc, Fork, P["mfork"],
                  (inertia(TempFork, P["Ifork11"], P["Ifork22"], P["Ifork33"], 0, 0, P["Ifork31"]), Fork_mc)),
        RigidBody("BodyWR", WR_mc, WR, P["mwr"], (inertia(Frame, P["Iwr11"], P["Iwr22"], P["Iwr11"]), WR_mc)),
        RigidBody("BodyWF", WF_mc, WF, P["mwf"], (inertia(Fork, P["Iwf11"], P["Iwf22"], P["Iwf11"]), WF_mc)),
    ]
    forces = [(Frame_mc, -P["mframe"] * P["g"] * Y.z), (Fork_mc, -P["mfork"] * P["g"] * Y.z),
              (WF_mc, -P["mwf"] * P["g"] * Y.z), (WR_mc, -P["mwr"] * P["g"] * Y.z)]
    kd = [q1d - u1, q2d - u2, q4d - u4, q5d - u5]
    return N, Y, bodies, forces, kd, WF_cont, WR_cont, [q1, q2, q4, q5], [u1, u2, u3, u4, u5, u6]


def derive():
    """Kane's equations of the bicycle: (M, f, q symbols, u symbols, parameter symbols)."""
    P = {name: sp.Symbol(name) for name in PARAMS}
    N, Y, bodies, forces, kd, WF_cont, WR_cont, (q1, q2, q4, q5), (u1, u2, u3, u4, u5, u6) = whipple(P)
    speed_constraints = [dot(WF_cont.vel(N), Y.x), dot(WF_cont.vel(N), Y.y), dot(WF_cont.vel(N), Y.z)]
    km = KanesMethod(N, q_ind=[q1, q2, q5], q_dependent=[q4],
                     configuration_constraints=[dot(WF_cont.pos_from(WR_cont), Y.z)],
                     u_ind=[u2, u3, u5], u_dependent=[u1, u4, u6], velocity_constraints=speed_constraints,
                     kd_eqs=kd, constraint_solver="CRAMER")
    km.kanes_equations(bodies, forces)
    M = km.mass_matrix
    qs, us = [q1, q2, q4, q5], [u1, u2, u3, u4, u5, u6]
    plain = {s: sp.Symbol(f"x_{s.func.__name__}") for s in qs + us}
    # q' = u, then plain symbols (exact-node replacement: .subs on these sizes takes minutes)
    kd_map = {k: v.xreplace(plain) for k, v in km.kindiffdict().items()}
    f = km.forcing.xreplace(kd_map).xreplace(plain)
    M = M.xreplace(plain)
    return M, f, [plain[s] for s in qs], [plain[s] for s in us], [P[n] for n in PARAMS], km


def benchmark_values(bench: dict) -> dict:
    """The peer's parameters from Meijaard's 25 (the translation of SymPy's test)."""
    b = {k: v["value"] for k, v in bench.items()}
    hta = math.pi / 2 - b["lambda"]
    rake = -(b["c"] * math.sin(hta) - b["rF"] * math.cos(hta))
    frame_len = b["w"] * math.sin(hta) - (rake - (b["rF"] - b["rR"]) * math.cos(hta))
    zb, xb = -b["zB"], b["xB"]
    frame_norm = (zb - b["rR"] - (xb / math.sin(hta)) * math.cos(hta)) * math.sin(hta)
    frame_par = xb / math.sin(hta) + (zb - b["rR"] - xb / math.sin(hta) * math.cos(hta)) * math.cos(hta)
    ta, tb = -b["zH"] - b["rF"], b["w"] - b["xH"]
    tc = math.sqrt(ta ** 2 + tb ** 2)
    fork_l = b["w"] * math.cos(hta) - (b["rF"] - b["rR"]) * math.sin(hta)
    return {"WFrad": b["rF"], "WRrad": b["rR"], "htangle": hta, "forkoffset": rake, "forklength": fork_l,
            "framelength": frame_len, "forkcg1": tc * math.cos((math.pi / 2 - hta) - math.acos(ta / tc)) - fork_l,
            "forkcg3": rake + tc * math.sin(math.pi / 2 - hta - math.acos(ta / tc)),
            "framecg1": frame_norm, "framecg3": frame_par, "Iwr11": b["IRxx"], "Iwr22": b["IRyy"],
            "Iwf11": b["IFxx"], "Iwf22": b["IFyy"], "Iframe11": b["IBxx"], "Iframe22": b["IByy"],
            "Iframe33": b["IBzz"], "Iframe31": -b["IBxz"], "Ifork11": b["IHxx"], "Ifork22": b["IHyy"],
            "Ifork33": b["IHzz"], "Ifork31": -b["IHxz"], "g": b["g"], "mframe": b["mB"], "mfork": b["mH"],
            "mwf": b["mF"], "mwr": b["mR"]}


def lu_solve(M, f):
    """Statements solving M x = f by Gaussian elimination on symbols (PyDy-style LU on CSE'd entries)."""
    n = M.shape[0]
    a = [[M[i, j] for j in range(n)] for i in range(n)]
    b = [f[i] for i in range(n)]
    stmts, counter = [], iter(range(10 ** 6))

    def new(e):
        e = sp.sympify(e)
        if e.is_Atom:
            return e
        s = sp.Symbol(f"l{next(counter)}")
        stmts.append((s, e))
        return s

    for k in range(n):
        inv = new(1 / a[k][k])
        for i in range(k + 1, n):
            if a[i][k] == 0:
                continue
            l_ik = new(a[i][k] * inv)
            for j in range(k + 1, n):
                if a[k][j] != 0:
                    a[i][j] = new(a[i][j] - l_ik * a[k][j])
            b[i] = new(b[i] - l_ik * b[k])
        a[k][k] = inv
    x = [None] * n
    for i in reversed(range(n)):
        s = b[i] - sum((a[i][j] * x[j] for j in range(i + 1, n) if a[i][j] != 0), sp.Integer(0))
        x[i] = new(s * a[i][i])
    return stmts, x


def sample_state():
    """A generic state of the benchmark bicycle in the peer's coordinates (roll 0.1, steer -0.1)."""
    return {"x_q1": 0.0, "x_q2": 0.1, "x_q4": -6.4468e-4, "x_q5": -0.1, "x_u1": 0.447, "x_u2": 0.5,
            "x_u3": 15.29, "x_u4": -0.005, "x_u5": -0.2, "x_u6": 13.18}


def pivot_rows(repl, m_entries, n, qs, us, params):
    """Row order of partial pivoting for M evaluated at the sample state."""
    import json
    from pathlib import Path
    import numpy as np
    bench = json.loads((Path(__file__).resolve().parents[1] / "tests" / "data" / "meijaard2007.json")
                       .read_text())["parameters"]
    values = {sp.Symbol(k): sp.Float(v, 17) for k, v in benchmark_values(bench).items()}
    values.update({sp.Symbol(k): sp.Float(v, 17) for k, v in sample_state().items()})
    env = dict(values)
    for sym, e in repl:
        env[sym] = sp.Float(sp.sympify(e).xreplace(env).evalf(17), 17)
    A = np.array([float(sp.sympify(e).xreplace(env).evalf(17)) for e in m_entries]).reshape(n, n)
    order, remaining = [], list(range(n))
    for k in range(n):
        r = max(remaining, key=lambda i: abs(A[i, k]))
        order.append(r)
        remaining.remove(r)
        for i in remaining:
            A[i] -= A[i, k] / A[r, k] * A[r]
    return order


def generate(c_path):
    """Derive, CSE, solve, print; return timings, operation counts and the C file."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from mmsgen.derivation.cse import count_ops
    from mmsgen.codegen.printer import CPrinter

    t = {}
    t0 = time.perf_counter()
    M, f, qs, us, params, km = derive()
    km_u, plain_u = list(km.u), us
    t["derivation"] = time.perf_counter() - t0
    entries = list(M) + list(f)
    ops_before = count_ops(entries)
    t0 = time.perf_counter()
    repl, red = sp.cse(entries)
    t["cse"] = time.perf_counter() - t0
    ops_mf = count_ops([e for _, e in repl] + red)
    n = M.shape[0]
    # the CSE'd entries become symbols, then the LU runs on those symbols
    named = [(sp.Symbol(f"e{k}"), e) for k, e in enumerate(red)]
    Ms = sp.Matrix(n, n, [s_ if not e.is_Atom else e for s_, e in named[:n * n]])
    fs = [s_ if not e.is_Atom else e for s_, e in named[n * n:]]
    entries_stmts = [(s_, e) for s_, e in named if not e.is_Atom]
    # a static pivot order (partial pivoting at the benchmark state, as mmsgen gets): the 6x6 mixes
    # dynamic rows with constraint rows and a diagonal pivot can be tiny
    rows = pivot_rows(repl, red[:n * n], n, qs, us, params)
    Ms = Ms.extract(rows, list(range(n)))
    fs = [fs[r] for r in rows]
    t0 = time.perf_counter()
    stmts, x = lu_solve(Ms, fs)
    t["solve"] = time.perf_counter() - t0
    ops_rhs = ops_mf + count_ops([e for _, e in stmts])
    t0 = time.perf_counter()
    pr = CPrinter(real="double", macro_prefix="PEER")
    lines = ["/* Whipple bicycle by Kane's method (sympy.physics.mechanics): bench/peer_kane.py */",
             "#include <math.h>", "#define PEER_SIN sin", "#define PEER_COS cos", "#define PEER_SQRT sqrt",
             "#define PEER_TAN tan", "#define PEER_POW pow", "#define PEER_ATAN2 atan2", "#define PEER_FABS fabs",
             f"#define PEER_NP {len(params)}",
             f"int peer_rhs(const double x[10], const double p[{len(params)}], double xdot[10])", "{"]
    used = {str(f_) for _, e in repl + entries_stmts + stmts for f_ in e.free_symbols} | {us[0].name, us[1].name, us[3].name, us[4].name}
    for i, s in enumerate(qs + us):
        if s.name in used:
            lines.append(f"    const double {s.name} = x[{i}];")
    for i, s in enumerate(params):
        if s.name in used:
            lines.append(f"    const double {s.name} = p[{i}];")
    for s, e in repl + entries_stmts + stmts:
        lines.append(f"    const double {s.name} = {pr.doprint(e)};")
    for i, s in enumerate([us[0], us[1], us[3], us[4]]):
        lines.append(f"    xdot[{i}] = {s.name};")
    # M's rows follow KanesMethod's speed order (independent, then dependent): map back to u1..u6
    order = [plain_u.index(sp.Symbol(f"x_{u.func.__name__}")) for u in km_u]
    for i, e in zip(order, x):
        lines.append(f"    xdot[{4 + i}] = {pr.doprint(e)};")
    lines += ["    return 0;", "}", ""]
    Path(c_path).write_text("\n".join(lines))
    t["printing"] = time.perf_counter() - t0
    return {"timings_s": t, "ops_before_cse": ops_before, "ops_mass_forcing_after_cse": ops_mf,
            "temporaries": len(repl), "ops_rhs": ops_rhs, "params": [p.name for p in params], "n": n}
