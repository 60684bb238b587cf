"""The generic configuration where the model's structure is decided, and the couplings solved on it.

The rank of the constraints (10), which rows are redundant and which velocities can be independent
are properties of a *generic* configuration: a fixed, deterministic one with small roll, pitch and
yaw and every joint 0.1 to 0.3 rad off nominal, so that no special symmetry of the nominal pose
(a bicycle upright and straight) hides a dependency. A coupling phi(r) = 0 fixes its follower there
(Newton on the follower coordinates), which is also how the loader checks that each coupling can
be solved for its follower. Numbers only: this module knows the model's data, not its dynamics.
"""
from __future__ import annotations

from dataclasses import replace
from typing import NoReturn

import numpy as np
import sympy as sp

from mmsgen.core.rotations import axis_rot

from mmsgen.model.schema import Model

SEED = 12345


class CouplingError(ValueError):
    """A coupling that cannot be solved for its follower at a configuration (``index``: which)."""

    def __init__(self, index: int, what: str):
        super().__init__(what)
        self.index = index


def generic_angles(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(yaw, roll, pitch) of the reference body, 0.05 to 0.15 rad, and the joint coordinates, 0.1
    to 0.3 off nominal (before the couplings are solved): the same on every machine."""
    rng = np.random.default_rng(SEED)
    angles = 0.05 + 0.1 * rng.random(3)
    r = np.array([model.nominal.get(c, 0.0) for c in model.coordinates]) + 0.1 + 0.2 * rng.random(model.n_joints)
    return angles, r


def coupling_functions(model: Model, params: dict | None = None) -> list:
    """(phi, d phi / d r, index of the follower) of each coupling, as numpy functions of r, with the
    parameters at their defaults (or ``params``)."""
    subs = model.substitutions(params)
    r_syms = [sp.Symbol(c, real=True) for c in model.coordinates]
    out = []
    for cp in model.couplings:
        phi = cp.expr.xreplace(subs)
        out.append((sp.lambdify([r_syms], phi, "numpy"),
                    sp.lambdify([r_syms], [sp.diff(phi, s) for s in r_syms], "numpy"),
                    list(model.coordinates).index(cp.follower)))
    return out


def onto_couplings(model: Model, r, params: dict | None = None, iterations: int = 30) -> np.ndarray:
    """r with each coupling's follower solved (Newton) so that every phi(r) = 0; a CouplingError
    names the first coupling that is undefined or cannot be solved there."""
    r = np.array(r, dtype=float)
    couplings = coupling_functions(model, params)
    if not couplings:
        return r
    idx = [k for _, _, k in couplings]

    def residuals(r):
        return np.array([phi(r) for phi, _, _ in couplings], dtype=float)
    for _ in range(iterations):
        h = residuals(r)
        if not np.all(np.isfinite(h)):
            raise CouplingError(int(np.flatnonzero(~np.isfinite(h))[0]), "is not defined")
        if np.max(np.abs(h)) < 1e-15:
            return r
        J = np.array([np.asarray(grad(r), dtype=float) for _, grad, _ in couplings])[:, idx]
        bad = np.flatnonzero(~np.all(np.isfinite(J), axis=1))
        if len(bad):
            raise CouplingError(int(bad[0]), "has no finite derivative")
        try:
            r[idx] -= np.linalg.solve(J, h)
        except np.linalg.LinAlgError:
            raise CouplingError(int(np.argmin(np.abs(np.diag(J)))), "does not vary with its follower") from None
    raise CouplingError(int(np.argmax(np.abs(residuals(r)))), "cannot be solved for its follower")


def generic_joint_angles(model: Model) -> np.ndarray:
    """The joint coordinates of the generic configuration, the couplings' followers and the loops'
    solved coordinates adjusted."""
    return onto_closures(model, generic_angles(model)[1])


class LoopError(ValueError):
    """A loop closure that cannot be closed at a configuration (``index``: which loop)."""

    def __init__(self, index: int, what: str):
        super().__init__(what)
        self.index = index


def _joint_of(body):
    """The joint of a body other than B0 (which alone has none)."""
    assert body.joint is not None, body.name
    return body.joint


def body_poses(model: Model, params: dict | None = None):
    """r -> [(0R_j, O_j in F0)] of every body, the joints of eq. (1) in numbers (a revolute turns
    its child about the axis, a prismatic slides it along it)."""
    subs = model.substitutions(params)

    def num(e):
        return float(sp.sympify(e).xreplace(subs))
    joints = [(np.array([[num(c) for c in row] for row in joint.rotation]),
               np.array([num(c) for c in joint.origin]), np.array([num(c) for c in joint.axis]),
               joint.type == "prismatic", b.parent)
              for b in model.bodies[1:] for joint in [_joint_of(b)]]

    def poses(r):
        out = [(np.eye(3), np.zeros(3))]
        for j, (R, P, a, prismatic, parent) in enumerate(joints, start=1):
            Rp, Op = out[parent]
            if prismatic:
                out.append((Rp @ R, Op + Rp @ (P + r[j - 1] * (R @ a))))
            else:
                out.append((Rp @ R @ axis_rot(a, r[j - 1]), Op + Rp @ P))
        return out
    return poses


def loop_functions(model: Model, params: dict | None = None):
    """r -> the residuals of every loop closure, concatenated (mmsgen.derivation.loops): the gap between its
    two points in F0, then for a hinge the components of its axis along the other's normals."""
    if not model.loops:
        return None
    subs = model.substitutions(params)
    poses = body_poses(model, params)

    def vec(v):
        return np.array([float(sp.sympify(c).xreplace(subs)) for c in v])
    data = [(lp.body, vec(lp.point), lp.other, vec(lp.other_point),
             None if lp.axis is None else vec(lp.axis), [vec(w) for w in lp.other_normals]) for lp in model.loops]

    def residuals(r):
        ps, out = poses(r), []
        for a, pa, b, pb, ua, ws in data:
            (Ra, Oa), (Rb, Ob) = ps[a], ps[b]
            out += list(Oa + Ra @ pa - Ob - Rb @ pb)
            out += [float((Ra @ ua) @ (Rb @ w)) for w in ws]
        return np.array(out)
    return residuals


def onto_closures(model: Model, r, params: dict | None = None, iterations: int = 40) -> np.ndarray:
    """r with the couplings' followers and the loops' solved coordinates adjusted (Gauss-Newton, the
    least-squares step: a planar loop's rows are redundant) until every coupling and loop residual
    vanishes; a CouplingError or LoopError names the first that cannot be closed."""
    if not model.loops:
        return onto_couplings(model, r, params, iterations)
    r = np.array(r, dtype=float)
    couplings, loops = coupling_functions(model, params), loop_functions(model, params)
    coords = list(model.coordinates)
    unknowns = [k for _, _, k in couplings] + [coords.index(c) for lp in model.loops for c in lp.solve_for]
    owners = [("coupling", i) for i in range(len(couplings))] + \
             [("loop", i) for i, lp in enumerate(model.loops) for _ in range(lp.n_rows)]

    def residuals(r):
        return np.concatenate([[phi(r) for phi, _, _ in couplings], loops(r)]).astype(float)

    def blame(h, what) -> NoReturn:
        kind, i = owners[int(np.argmax(np.where(np.isfinite(h), np.abs(h), np.inf)))]
        raise (CouplingError if kind == "coupling" else LoopError)(i, what)
    eps = 1e-7
    for _ in range(iterations):
        h = residuals(r)
        if not np.all(np.isfinite(h)):
            blame(h, "is not defined")
        if np.max(np.abs(h)) < 1e-14:
            return r
        J = np.column_stack([fd_column(residuals, r, k, eps) for k in unknowns])
        r[unknowns] -= np.linalg.lstsq(J, h, rcond=1e-10)[0]
    h = residuals(r)
    if np.max(np.abs(h)) < 1e-10:
        return r
    blame(h, "cannot be closed")


def default_solve_for(model: Model, loop_index: int, taken: set, params: dict | None = None) -> tuple:
    """The coordinates a loop's closure adjusts when the file does not say: along the tree from its
    body up to the common ancestor, then from the other body, each that raises the rank of the
    loop's residuals at the nominal joint angles (a coordinate already solved elsewhere excluded)."""
    lp = model.loops[loop_index]
    coords = list(model.coordinates)
    path = loop_chain(model, lp)
    one = replace(model, loops=(lp,))
    residuals = loop_functions(one, params)
    r0 = np.array([model.nominal.get(c, 0.0) for c in coords]) + 0.05
    columns = {model.bodies[j].joint.coordinate: fd_column(residuals, r0, coords.index(model.bodies[j].joint.coordinate))
               for j in path}
    full = np.linalg.matrix_rank(np.column_stack(list(columns.values())), tol=1e-8) if path else 0
    chosen: list = []
    cols: list = []
    for c, col in columns.items():
        if c in taken:
            continue
        if np.linalg.matrix_rank(np.column_stack(cols + [col]), tol=1e-8) > len(cols):
            cols.append(col)
            chosen.append(c)
        if len(chosen) == full:
            break
    return tuple(chosen)


def loop_chain(model: Model, lp) -> list:
    """The bodies whose joints lie between a loop's two bodies: up from each to their common
    ancestor (the body's side first, deepest first)."""
    def up_from(j):
        out = []
        while j != 0:
            out.append(j)
            j = model.bodies[j].parent
        return out
    pa, pb = up_from(lp.body), up_from(lp.other)
    return [j for j in pa if j not in pb] + [j for j in pb if j not in pa]


def fd_column(residuals, r, k, eps=1e-6):
    """d residuals / d r_k by central differences."""
    d = np.zeros_like(r)
    d[k] = eps
    return (residuals(r + d) - residuals(r - d)) / (2 * eps)
