"""A rigid disc wheel rolling without slipping on flat ground (paper §7.2).

Contact point: the lowest point of the rim (the paper's d(eP . s_e)/d psi = 0, eq. 17), in closed
form for a wheel of radius r, centre c and axle a on any body:

    d = up - (up . a) a,     P = c - r d / |d|

with ``up`` the vertical seen in the body's frame.  |d| = 0 (the wheel lying flat) is reported by
the generated code as a singular state.  Three rows: the velocity of the material point at P is
zero along the axes of F0 (so the multipliers are the ground's force on the wheel in F0, as in the
paper), one of them holonomic: the height of P above the ground stays zero.  The rows are built in
the wheel's own frame (cheaper) and the multipliers rotated into F0 by ``to_reference``.
"""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import spatial as S
from mmsgen.derivation import equations as EQ
from mmsgen.core.tolerances import TOL_CONTACT
from mmsgen.derivation.contacts.point_support import point_rows




def _plane_axes(axis):
    """Two axes (e1, e2) of the wheel plane with e1 x e2 = a, for a coordinate axis a."""
    a = [sp.sympify(x) for x in axis]
    if a == [0, 0, 1]:
        return (1, 0, 0), (0, 1, 0)
    if a == [0, 0, -1]:
        return (0, 1, 0), (1, 0, 0)
    if a == [1, 0, 0]:
        return (0, 1, 0), (0, 0, 1)
    if a == [-1, 0, 0]:
        return (0, 0, 1), (0, 1, 0)
    if a == [0, 1, 0]:
        return (0, 0, 1), (1, 0, 0)
    if a == [0, -1, 0]:
        return (1, 0, 0), (0, 0, 1)
    # general axle: any unit vector orthogonal to it, completed by the cross product
    helper = (1, 0, 0) if abs(float(a[0])) < 0.9 else (0, 1, 0)
    e1 = S.cross(helper, a)
    n1 = sp.sqrt(S.dot(e1, e1))
    e1 = S.scale(1 / n1, e1)
    return e1, S.cross(a, e1)


def build(scope, model, contact, states, height0):
    return wheel(scope, model, contact, states, height0, crown=0)


def wheel(scope, model, contact, states, height0, crown):
    """The rows of a wheel whose tyre is a torus of crown radius ``crown`` (0: a knife edge) around
    the rim circle of radius ``radius - crown``: its lowest point is P = c - (r - crown) d/|d| -
    crown up, which the toroidal tyre moves across its crown as the wheel leans."""
    st = states[contact.body]
    name = contact.name
    r, c, a = contact.data["radius"], tuple(contact.data["center"]), tuple(contact.data["axis"])
    up = st.up
    ua = scope.let(f"{name}_ua", S.dot(up, a), EQ.CONTACT_POINTS)
    d = scope.lets(f"{name}_d", S.sub(up, S.scale(ua, a)), "xyz", EQ.CONTACT_POINTS)
    d2 = scope.let(f"{name}_d2", S.dot(d, d), EQ.CONTACT_POINTS)
    scope.require_positive(d2 - TOL_CONTACT, "MMS_ERR_CONTACT")
    inv = scope.let(f"{name}_inv", 1 / sp.sqrt(d2), EQ.CONTACT_POINTS)   # 1/|d|: its rate reuses it
    k = scope.let(f"{name}_k", (r - crown) * inv, EQ.CONTACT_POINTS)
    rim = S.sub(c, S.scale(k, d))                    # the lowest point of the crown circle
    P = scope.lets(f"{name}_P", S.sub(rim, S.scale(crown, up)), "xyz", EQ.CONTACT_POINTS)
    # rows: the three components of the contact point's velocity in the wheel's own (non-spinning)
    # frame; they span the same constraints as the paper's rows in F0 (0R_j times these), cheaper
    axes = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    rows, velocity, height, wrenches = point_rows(scope, model, st, name, P, axes, height0, suffixes="xyz")
    e1, e2 = _plane_axes(a)
    rel = S.sub(S.add(P, S.scale(crown, up)), c)     # P back up to the crown circle, relative to c
    # angle of P on the rim, from e1 towards e2, in [0, 2 pi): pi at the bottom when e1 is up
    angle = sp.atan2(-S.dot(rel, e2), -S.dot(rel, e1)) + sp.pi
    return dict(name=name, rows=rows, velocity=velocity, wrenches=wrenches,
                holonomic=[height], angle=angle, angle_name=contact.angle_name, to_reference=st.R0,
                point0=S.add(st.origin0, S.matvec(st.R0, P)))
