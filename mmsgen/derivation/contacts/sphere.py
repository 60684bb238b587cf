"""A sphere rolling without slipping on flat ground: a ball wheel, or a foot.

Contact point: the lowest point of the sphere of radius r and centre c, P = c - r up, with ``up``
the vertical seen in the body's frame (a unit vector, so P is never singular). Three rows: the
velocity of the material point at P is zero, in the body's axes (the multipliers are then rotated
into F0 as for a wheel); one holonomic residual, the height of P above the ground.
"""
from __future__ import annotations

from mmsgen.derivation import spatial as S
from mmsgen.derivation import equations as EQ
from mmsgen.derivation.contacts.point_support import point_rows



def build(scope, model, contact, states, height0):
    st = states[contact.body]
    name = contact.name
    r, c = contact.data["radius"], tuple(contact.data["center"])
    P = scope.lets(f"{name}_P", S.sub(c, S.scale(r, st.up)), "xyz", EQ.CONTACT_POINTS)
    axes = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    rows, velocity, height, wrenches = point_rows(scope, model, st, name, P, axes, height0, suffixes="xyz")
    return dict(name=name, rows=rows, velocity=velocity, wrenches=wrenches,
                holonomic=[height], angle=None, angle_name=contact.angle_name, to_reference=st.R0,
                point0=S.add(st.origin0, S.matvec(st.R0, P)))
