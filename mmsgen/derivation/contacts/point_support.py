"""A frictionless point support: a point of a body that slides freely on the ground but does not
penetrate it (one row, the normal; its multiplier is the normal force)."""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import spatial as S
from mmsgen.derivation import equations as EQ




def point_rows(scope, model, st, name, P, directions, height0, suffixes=None):
    """Rows d . (J_lin - P^ J_ang) of a material point P of body st, for each direction d in its
    frame, its velocity along them, its height above the ground (``suffixes`` name the velocity
    components: 0, 1, ... by default), and each row as a wrench on the body's own twist: the unit
    force d at P, (d, P x d), whose pairing with eta_j is the row's velocity (what the recursions
    of mmsgen.derivation.tree_reduction eliminate, with no Jacobian)."""
    suffixes = suffixes or [str(r) for r in range(len(directions))]
    N = model.n_velocities
    if st.jacobian is None:         # no explicit rows: the tree's reduction works with the wrenches
        rows = [None for _ in directions]
    else:
        rows = [[sp.Integer(0)] * N for _ in directions]
    for col in range(N if st.jacobian is not None else 0):
        jv = tuple(st.jacobian[i][col] for i in range(3))
        jw = tuple(st.jacobian[i][col] for i in range(3, 6))
        if all(e == 0 for e in jv + jw):
            continue
        pv = S.add(jv, S.cross(jw, P))
        for r, d in enumerate(directions):
            rows[r][col] = scope.let(f"{name}_C{r}_{col}", S.dot(d, pv), EQ.CONSTRAINT_ROWS)
    V, W = st.twist
    vP = S.add(V, S.cross(W, P))
    velocity = [scope.let(f"{name}_vP{sfx}", S.dot(d, vP), EQ.CONTACT_VELOCITIES) for sfx, d in zip(suffixes, directions)]
    height = scope.let(f"{name}_height", height0 + st.height + S.dot(st.up, P), EQ.CONTACT_VELOCITIES)
    wrenches = [(tuple(d), S.cross(P, d)) for d in directions]
    return rows, velocity, height, (st.index, wrenches)


def build(scope, model, contact, states, height0):
    st = states[contact.body]
    name = contact.name
    P = tuple(contact.data["point"])
    rows, velocity, height, wrenches = point_rows(scope, model, st, name, P, [st.up], height0)
    return dict(name=name, rows=rows, velocity=velocity, wrenches=wrenches,
                holonomic=[height],
                angle=None, angle_name=contact.angle_name, to_reference=None,
                point0=S.add(st.origin0, S.matvec(st.R0, P)))
