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

import sys
from pathlib import Path

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]


def _peer():
    """bench/peer_kane.py: the Whipple bicycle's kinematics and the translation of Meijaard's
    parameters (SymPy's own test, not mmsgen's)."""
    if str(ROOT / "bench") not in sys.path:
        sys.path.insert(0, str(ROOT / "bench"))
    import peer_kane
    return peer_kane


class KaneBicycle:
    """x = (q1, q2, q4, q5, u1..u6); ``rhs(t, x)`` for scipy, with the front contact's constraints."""

    def __init__(self):
        import json

        from sympy.physics.mechanics import KanesMethod, dot, dynamicsymbols
        peer = _peer()
        bench = json.loads((ROOT / "tests" / "data" / "meijaard2007.json").read_text())["parameters"]
        P = {k: sp.Float(v, 17) for k, v in peer.benchmark_values(bench).items()}
        N, Y, bodies, forces, kd, WF_cont, WR_cont, qs, u = peer.whipple(P)
        q1, q2, q4, q5 = qs
        qdot = {q.diff(dynamicsymbols._t): w for q, w in zip(qs, (u[0], u[1], u[3], u[4]))}
        km = KanesMethod(N, q_ind=[q1, q2, q4, q5], u_ind=list(u), kd_eqs=kd)
        km.kanes_equations(bodies, forces)
        plain = {s: sp.Symbol(f"z{k}") for k, s in enumerate(qs + list(u))}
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
