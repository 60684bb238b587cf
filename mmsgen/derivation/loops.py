"""Loop closures between two bodies of the tree: a hand on a handlebar, a four-bar's last pin.

The paper's systems are trees (§2); a loop closes the tree by holding a point P_a of body a on a
point P_b of body b (a spherical joint), and for a hinge also an axis u_a of a normal to two
vectors w_1, w_2 of b normal to its axis u_b. In F0, the frame of B0,

    phi = O_a + 0R_a P_a - O_b - 0R_b P_b = 0            (3 rows)
    psi_k = (0R_a u_a) . (0R_b w_k) = 0,  k = 1, 2       (hinge: 2 more rows)

depend on the joint coordinates alone (the base's pose moves both bodies alike), so each is a
holonomic relation of r, like a coupling. Its rows of (10) come from the bodies' Jacobians of the
forward recursion: the joint columns of J_a and J_b are the twists relative to F0, so

    d phi / dt = 0R_a (V_a + W_a x P_a) - 0R_b (V_b + W_b x P_b),
    d psi_k / dt = (u_a x w_k) . (0R_a W_a - 0R_b W_b)             (u_a, w_k in F0)

with V, W the joint columns only (no component on eta_0). Their Cdot v is taken by the same
forward-mode derivative as the contacts' (reduction.reduced_dynamics), phi and psi join the
holonomic residuals the projection keeps at zero through the loop's ``solve_for`` coordinates, and
the multipliers are the force and moments b exerts on a: lambda along F0's axes at P_a, and the
moments about u_a x w_k.
"""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import equations as EQ
from mmsgen.derivation import spatial as S
from mmsgen.derivation.contacts.kinematics import ContactKinematics

POINT_ROWS = ("x", "y", "z")        # <loop>_x: the gap along F0's x axis (its multiplier: the force)
AXIS_ROWS = ("m1", "m2")            # <loop>_m1: the hinge axis along w_1 (its multiplier: the moment)


def row_labels(loop) -> list:
    return [f"{loop.name}_{s}" for s in POINT_ROWS + (AXIS_ROWS if loop.type == "hinge" else ())]


def _relative(st, P, N):
    """The joint columns of the velocity of the point P of body st relative to F0, and of its
    angular velocity, both in F0's axes: 3 x N each (columns 0..5, eta_0's, are zero)."""
    lin = [[sp.Integer(0)] * N for _ in range(3)]
    ang = [[sp.Integer(0)] * N for _ in range(3)]
    for col in range(6, N):
        jv = tuple(st.jacobian[i][col] for i in range(3))
        jw = tuple(st.jacobian[i][col] for i in range(3, 6))
        if all(e == 0 for e in jv + jw):
            continue
        v0, w0 = S.matvec(st.R0, S.add(jv, S.cross(jw, P))), S.matvec(st.R0, jw)
        for i in range(3):
            lin[i][col], ang[i][col] = v0[i], w0[i]
    return lin, ang


def build(scope, model, loop, states, v) -> ContactKinematics:
    """The rows, rates and residuals of one loop closure, named <loop>_x ... <loop>_m2."""
    N, name = model.n_velocities, loop.name
    a, b = states[loop.body], states[loop.other]
    Pa, Pb = tuple(loop.point), tuple(loop.other_point)
    lin_a, ang_a = _relative(a, Pa, N)
    lin_b, ang_b = _relative(b, Pb, N)
    gap = S.sub(S.add(a.origin0, S.matvec(a.R0, Pa)), S.add(b.origin0, S.matvec(b.R0, Pb)))
    raw_rows = [[lin_a[i][c] - lin_b[i][c] for c in range(N)] for i in range(3)]
    holonomic = [scope.let(f"{name}_gap{i}", gap[i], EQ.LOOPS) for i in range(3)]
    if loop.type == "hinge":
        ua = scope.lets(f"{name}_ua", S.matvec(a.R0, tuple(loop.axis)), "xyz", EQ.LOOPS)
        for k, w in enumerate(loop.other_normals, start=1):
            wk = scope.lets(f"{name}_w{k}", S.matvec(b.R0, tuple(w)), "xyz", EQ.LOOPS)
            n = S.cross(ua, wk)
            raw_rows.append([S.dot(n, tuple(ang_a[i][c] - ang_b[i][c] for i in range(3))) for c in range(N)])
            holonomic.append(scope.let(f"{name}_psi{k}", S.dot(ua, wk), EQ.LOOPS))
    rows = [[scope.let(f"{name}_C{r}_{c}", e, EQ.CONSTRAINT_ROWS) if e != 0 else sp.Integer(0)
             for c, e in enumerate(row)] for r, row in enumerate(raw_rows)]
    velocity = [scope.let(f"{name}_v{r}", sum((e * vi for e, vi in zip(row, v) if e != 0), sp.Integer(0)), EQ.LOOPS)
                for r, row in enumerate(rows)]
    return ContactKinematics(name=name, rows=rows, row_labels=row_labels(loop), velocity=velocity,
                             holonomic=holonomic, angle=None, angle_name="", to_reference=None, point0=None,
                             kind="loop")
