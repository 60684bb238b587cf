"""An independent model of the benchmark bicycle for long runs: Kane's method in Moore's coordinates.

The kinematics are those of SymPy's own test of the Whipple bicycle (bench/peer_kane.py, after
sympy/physics/mechanics/tests/test_kane3.py): yaw q1, roll q2, pitch q4 and steer q5, the rear
contact fixed by construction, u1..u6 the rates of yaw, roll, rear wheel, pitch, steer, front
wheel. Unlike the peer (which eliminates u1, u4, u6 by Cramer's rule, so its equations hold 1/det of
that block), every speed is kept here and the front contact's three velocity constraints are
appended as they stand:

    [ M   -C^T ] [u']   [ f - Cdot-free terms ]
    [ C    0   ] [l ] = [ -Cdot u             ]

M, f are Kane's for six independent speeds, C = d(v_front contact)/du. The system is regular
wherever the mechanics is, whatever the steer angle, so it integrates straight through the
configuration where mmsgen's chart (V0y, Omega0y, r1dot) degenerates. Nothing here comes from
mmsgen: only the published parameters (tests/data/meijaard2007.json) and SymPy.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]


def _benchmark_values():
    import json
    sys.path.insert(0, str(ROOT / "bench"))
    import peer_kane
    bench = json.loads((ROOT / "tests" / "data" / "meijaard2007.json").read_text())["parameters"]
    return peer_kane.benchmark_values(bench)


class KaneBicycle:
    """x = (q1, q2, q4, q5, u1..u6); ``rhs(t, x)`` for scipy, with the front contact's constraints."""

    def __init__(self):
        from sympy.physics.mechanics import (KanesMethod, Point, ReferenceFrame, RigidBody, dot,
                                             dynamicsymbols, inertia)
        q1, q2, q4, q5 = dynamicsymbols("q1 q2 q4 q5")
        q1d, q2d, q4d, q5d = dynamicsymbols("q1 q2 q4 q5", 1)
        u = dynamicsymbols("u1:7")
        u1, u2, u3, u4, u5, u6 = u
        values = _benchmark_values()
        P = {k: sp.Float(v, 17) for k, v in values.items()}
        N = ReferenceFrame("N")
        Y = N.orientnew("Y", "Axis", [q1, N.z])
        R = Y.orientnew("R", "Axis", [q2, Y.x])
        Frame = R.orientnew("Frame", "Axis", [q4 + P["htangle"], R.y])
        WR = ReferenceFrame("WR")
        TempFrame = Frame.orientnew("TempFrame", "Axis", [-P["htangle"], Frame.y])
        Fork = Frame.orientnew("Fork", "Axis", [q5, Frame.x])
        TempFork = Fork.orientnew("TempFork", "Axis", [-P["htangle"], Fork.y])
        WF = ReferenceFrame("WF")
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
        g = P["g"]
        forces = [(Frame_mc, -P["mframe"] * g * Y.z), (Fork_mc, -P["mfork"] * g * Y.z),
                  (WF_mc, -P["mwf"] * g * Y.z), (WR_mc, -P["mwr"] * g * Y.z)]
        kd = [q1d - u1, q2d - u2, q4d - u4, q5d - u5]
        km = KanesMethod(N, q_ind=[q1, q2, q4, q5], u_ind=list(u), kd_eqs=kd)
        km.kanes_equations(bodies, forces)
        qs = [q1, q2, q4, q5]
        plain = {s: sp.Symbol(f"z{k}") for k, s in enumerate(qs + list(u))}
        qdot = {q1d: u1, q2d: u2, q4d: u4, q5d: u5}
        M = km.mass_matrix.xreplace(plain)
        f = km.forcing.xreplace(qdot).xreplace(plain)
        vc = sp.Matrix([dot(WF_cont.vel(N), Y.x), dot(WF_cont.vel(N), Y.y), dot(WF_cont.vel(N), Y.z)])
        C = vc.jacobian(list(u))
        # Cdot u: the time derivative of C u with u' = 0 (the u' part is C u')
        t = dynamicsymbols._t
        Cdu = sp.diff(C * sp.Matrix(list(u)), t).xreplace({s.diff(t): 0 for s in u}).xreplace(qdot)
        height = dot(WF_cont.pos_from(WR_cont), Y.z)
        z = [plain[s] for s in qs + list(u)]
        self._M = sp.lambdify([z], M, "numpy", cse=True)
        self._f = sp.lambdify([z], f, "numpy", cse=True)
        self._C = sp.lambdify([z], C.xreplace(plain), "numpy", cse=True)
        self._Cdu = sp.lambdify([z], Cdu.xreplace(plain), "numpy", cse=True)
        self._height = sp.lambdify([z], height.xreplace(plain), "numpy")
        self._dheight = sp.lambdify([z], sp.diff(height, q4).xreplace(plain), "numpy")

    def accelerations(self, x):
        M = np.asarray(self._M(x), float)
        f = np.asarray(self._f(x), float).ravel()
        C = np.asarray(self._C(x), float)
        cdu = np.asarray(self._Cdu(x), float).ravel()
        K = np.block([[M, -C.T], [C, np.zeros((3, 3))]])
        sol = np.linalg.solve(K, np.concatenate([f, -cdu]))
        return sol[:6]

    def rhs(self, t, x):
        return np.concatenate([[x[4], x[5], x[7], x[8]], self.accelerations(x)])

    def consistent(self, roll, steer, u2, u3, u5, pitch_guess=0.0):
        """The state with that roll, steer and independent rates: pitch from the front contact's
        height, then u1, u4, u6 from its velocity constraints."""
        x = np.array([0.0, roll, pitch_guess, steer, 0.0, u2, u3, 0.0, u5, 0.0])
        for _ in range(50):
            h = float(self._height(x))
            x[2] -= h / float(self._dheight(x))
            if abs(h) < 1e-15:
                break
        C = np.asarray(self._C(x), float)
        dep, ind = [0, 3, 5], [1, 2, 4]
        x[4 + np.array(dep)] = np.linalg.solve(C[:, dep], -C[:, ind] @ x[4 + np.array(ind)])
        return x
