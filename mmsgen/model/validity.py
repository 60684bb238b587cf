"""Where a parameter set is physical: the conditions the loader checks at the default values, as
expressions of the parameters, so that any other values can be checked the same way -- by the
command line for ``-p`` (a located one-line error) and by the emitted ``<prefix>_prepare`` (the
status MMS_ERR_PARAMETER), for the bodies as the model derives them (fixed joints merged).

Each condition is an expression that must be positive. A non-strict one (a flat body meets the
triangle inequality with equality, a joint may have no spring) carries a tolerance relative to its
natural scale, as the loader's checks do.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..contacts import CONTACT_TYPES, CROWN, LENGTH
from ..tolerances import TOL_PARAMETER as TOL      # relative: what rounding may leave of an equality
from ..tolerances import VALUES
from .schema import Model


@dataclass(frozen=True)
class Condition:
    expr: sp.Expr       # must be > 0
    what: str           # the quantity, in the user's terms
    rule: str           # what it must be
    value: sp.Expr      # the quantity itself, to report


def _minors(A) -> list:
    """The seven principal minors of a symmetric 3 x 3 matrix, with their order."""
    out = [(A[i][i], 1) for i in range(3)]
    out += [(A[i][i] * A[j][j] - A[i][j] * A[j][i], 2) for i, j in ((0, 1), (0, 2), (1, 2))]
    out.append((sp.Matrix(A).det(), 3))
    return out


def conditions(model: Model) -> list[Condition]:
    """Every condition of the model's physical validity that depends on its parameters."""
    out = []
    for b in model.bodies:
        out.append(Condition(b.mass, f"the mass of body '{b.name}'", "must be positive", b.mass))
        I = [[sp.sympify(c) for c in row] for row in b.inertia]
        for k, (m, _) in enumerate(_minors(I)):
            if k in (0, 3, 6):          # leading minors: I11, I11 I22 - I12^2, det I (Sylvester)
                out.append(Condition(m, f"the inertia of body '{b.name}'", "must be positive definite", m))
        trace = I[0][0] + I[1][1] + I[2][2]
        # I1 + I2 >= I3 for the principal moments: Sigma = tr(I)/2 E - I (the second moment of the
        # mass, int r r^T dm) is positive semi-definite
        S = [[(trace / 2 if i == j else 0) - I[i][j] for j in range(3)] for i in range(3)]
        for m, order in _minors(S):
            out.append(Condition(m + TOL * trace ** order, f"the inertia of body '{b.name}'",
                                 "must satisfy the triangle inequality of its principal moments (I1 + I2 >= I3)", m))
        if b.joint is not None:
            for field, value in (("spring stiffness", b.joint.stiffness), ("damping", b.joint.damping)):
                value = sp.sympify(value)
                out.append(Condition(value + TOL, f"the {field} of the joint of body '{b.name}'",
                                     "must not be negative", value))
    for c in model.contacts:
        for field, kind in CONTACT_TYPES[c.type].fields.items():
            if kind == LENGTH:
                out.append(Condition(c.data[field], f"the {field} of contact '{c.name}'", "must be positive",
                                     c.data[field]))
            elif kind == CROWN:
                crown, radius = c.data[field], c.data["radius"]
                out.append(Condition(crown + TOL * radius, f"the {field} radius of contact '{c.name}'",
                                     "must not be negative", crown))
                out.append(Condition(radius - crown, f"the {field} radius of contact '{c.name}'",
                                     "must be below the wheel's radius", crown))
    g = sp.sympify(model.gravity)
    out.append(Condition(g + TOL, "gravity", "must not be negative (it is the magnitude g along -up)", g))
    incline = sp.sympify(model.ground.incline)
    out.append(Condition(sp.cos(incline), "the ground's incline", "must lie strictly between -pi/2 and pi/2",
                         incline))
    return [c for c in out if sp.sympify(c.expr).free_symbols]


def first_violation(model: Model, values: dict) -> tuple[Condition, float] | None:
    """The first condition that the parameter values (name -> number) break, with the value of
    its quantity; None when all hold (a condition that does not evaluate to a number counts as
    broken)."""
    subs = {p.symbol: sp.Float(values.get(p.name, p.default), 17) for p in model.parameters}
    subs[TOL] = sp.Float(VALUES["double"]["TOL_PARAMETER"])
    for cond in conditions(model):
        try:
            ok = float(sp.N(sp.sympify(cond.expr).xreplace(subs), 17)) > 0
            value = float(sp.N(sp.sympify(cond.value).xreplace(subs), 17))
        except (TypeError, ValueError):
            return cond, float("nan")
        if not ok:
            return cond, value
    return None
