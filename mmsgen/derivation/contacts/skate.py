"""A skate, or knife edge: a point of a body that slides along its blade but not across it, and does
not penetrate the ground (the snakeboard's and the Chaplygin sleigh's contact).

Rows: the velocity of the material point P along the ground normal and along the horizontal
direction across the blade, lat = (up x b) / |up x b| with b the blade direction, both seen in
the body's frame (so the multipliers are the normal and the lateral force).  The height of P is
holonomic.  A blade standing vertical (|up x b| = 0) is reported as a singular state.
"""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import spatial as S
from mmsgen.derivation import equations as EQ
from mmsgen.core.tolerances import TOL_CONTACT
from mmsgen.derivation.contacts.point_support import point_rows



def build(scope, model, contact, states, height0):
    st = states[contact.body]
    name = contact.name
    P, b = tuple(contact.data["point"]), tuple(contact.data["direction"])
    up = st.up
    lat = scope.lets(f"{name}_lat", S.cross(up, b), "xyz", EQ.BLADE_DIRECTIONS)
    n2 = scope.let(f"{name}_lat2", S.dot(lat, lat), EQ.BLADE_DIRECTIONS)
    scope.require_positive(n2 - TOL_CONTACT, "MMS_ERR_CONTACT")
    k = scope.let(f"{name}_k", 1 / sp.sqrt(n2), EQ.CONTACT_POINTS)
    lat = scope.lets(f"{name}_latn", S.scale(k, lat), "xyz", EQ.BLADE_DIRECTIONS)
    rows, velocity, height, wrenches = point_rows(scope, model, st, name, P, [up, lat], height0)
    return dict(name=name, rows=rows, velocity=velocity, wrenches=wrenches,
                holonomic=[height], angle=None, angle_name=contact.angle_name, to_reference=None,
                point0=S.add(st.origin0, S.matvec(st.R0, P)))
