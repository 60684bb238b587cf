"""Fixed joints: a body welded to its parent is merged into it before anything else sees the tree.

Its mass, centre of mass and inertia join the parent's (parallel axes), its contacts and children
are re-expressed in the parent's frame, and the indices of the remaining bodies close up. The
recursions therefore never carry a joint without motion, and a model written with a separate
rider, battery or payload gives the same C as one with the sum written by hand.
"""
from __future__ import annotations

from dataclasses import replace

import sympy as sp

from mmsgen.model.schema import Body, Contact

POINT_FIELDS = ("center", "point")          # contact data that are points of the body
DIRECTION_FIELDS = ("axis", "direction")    # and those that are directions


def _mv(R, v):
    return tuple(sum(R[i][k] * v[k] for k in range(3)) for i in range(3))


def _mm(A, B):
    return tuple(tuple(sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)) for i in range(3))


def _transpose(A):
    return tuple(tuple(A[j][i] for j in range(3)) for i in range(3))


def _shift(m, d):
    """m (|d|^2 E - d d^T): the parallel-axis term of a mass m at offset d."""
    d2 = sum(x * x for x in d)
    return tuple(tuple(m * ((d2 if i == j else 0) - d[i] * d[j]) for j in range(3)) for i in range(3))


def _add(*Ms):
    return tuple(tuple(sp.expand(sum(M[i][j] for M in Ms)) for j in range(3)) for i in range(3))


def merge_fixed(bodies: list, contacts: list, loops: list | tuple = ()) -> tuple[list, list, list]:
    """(bodies, contacts, loops) with every body on a fixed joint merged into the nearest moving
    ancestor, the contacts' and loops' points and directions re-expressed in its frame."""
    if not any(b.joint is not None and b.joint.type == "fixed" for b in bodies):
        return bodies, contacts, list(loops)
    eye = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    # carrier of each body and the pose of its frame in the carrier's: (carrier index, R, P)
    pose = {}
    for b in bodies:                      # parents come first
        if b.joint is None or b.joint.type != "fixed":
            pose[b.index] = (b.index, eye, (0, 0, 0))
        else:
            c, Rc, Pc = pose[b.parent]
            R = _mm(Rc, b.joint.rotation)
            pose[b.index] = (c, R, tuple(Pc[i] + _mv(Rc, b.joint.origin)[i] for i in range(3)))
    mass = {b.index: b.mass for b in bodies if pose[b.index][0] == b.index}
    moment = {i: (0, 0, 0) for i in mass}          # sum of m (position of G) in the carrier frame
    inertia_o = {i: ((0,) * 3,) * 3 for i in mass}  # inertia about the carrier's origin
    for b in bodies:
        c, R, P = pose[b.index]
        if c != b.index:
            mass[c] = mass[c] + b.mass
        g = tuple(P[i] + _mv(R, b.com)[i] for i in range(3))
        moment[c] = tuple(moment[c][i] + b.mass * g[i] for i in range(3))
        inertia_o[c] = _add(inertia_o[c], _mm(_mm(R, b.inertia), _transpose(R)), _shift(b.mass, g))
    new_index: dict = {}
    for b in bodies:
        if pose[b.index][0] == b.index:
            new_index[b.index] = len(new_index)
    merged = []
    for b in bodies:
        c, R, P = pose[b.index]
        if c != b.index:
            continue
        # a massless link (a spherical joint's inner one) has no mass centre: keep the one written
        com = b.com if sp.simplify(mass[c]) == 0 else tuple(sp.simplify(moment[c][i] / mass[c]) for i in range(3))
        I = _add(inertia_o[c], tuple(tuple(-x for x in row) for row in _shift(mass[c], com)))
        I = tuple(tuple(sp.simplify(x) for x in row) for row in I)
        joint, parent = b.joint, None
        if b.parent is not None:           # a moving body whose parent may have been merged
            pc, pR, pP = pose[b.parent]
            parent = new_index[pc]
            if pc != b.parent:
                joint = replace(joint, origin=tuple(pP[i] + _mv(pR, joint.origin)[i] for i in range(3)),
                                rotation=_mm(pR, joint.rotation))
        merged.append(Body(b.name, new_index[b.index], parent, joint, sp.simplify(mass[c]), com, I))
    out = []
    for ct in contacts:
        c, R, P = pose[ct.body]
        data = dict(ct.data)
        for key in POINT_FIELDS:
            if key in data:
                data[key] = tuple(P[i] + _mv(R, data[key])[i] for i in range(3))
        for key in DIRECTION_FIELDS:
            if key in data:
                data[key] = _mv(R, data[key])
        out.append(replace(ct, body=new_index[c], data=data))
    moved = []
    for lp in loops:
        (c, R, P), (co, Ro, Po) = pose[lp.body], pose[lp.other]
        moved.append(replace(
            lp, body=new_index[c], other=new_index[co],
            point=tuple(P[i] + _mv(R, lp.point)[i] for i in range(3)),
            other_point=tuple(Po[i] + _mv(Ro, lp.other_point)[i] for i in range(3)),
            axis=None if lp.axis is None else _mv(R, lp.axis),
            other_axis=None if lp.other_axis is None else _mv(Ro, lp.other_axis),
            other_normals=tuple(_mv(Ro, w) for w in lp.other_normals)))
    return merged, out, moved


__all__ = ["merge_fixed", "Contact"]
