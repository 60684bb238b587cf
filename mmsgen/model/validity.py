"""Where a parameter set is physical: the conditions the loader checks at the default values, as
expressions of the parameters, so that any other values can be checked the same way -- by the
command line for ``-p`` (a located one-line error) and by the emitted ``<prefix>_prepare`` (the
status MMS_ERR_PARAMETER), for the bodies as the model derives them (fixed joints merged).

Each condition is an expression of the parameters that must be positive. A non-strict one (a flat body meets the
triangle inequality with equality, a joint may have no spring) carries a tolerance relative to its
natural scale, as the loader's checks do.
"""
from __future__ import annotations

import sympy as sp

from mmsgen.model.contact_types import CONTACT_TYPES, CROWN, LENGTH
from mmsgen.core.tolerances import TOL_PARAMETER as TOL      # relative: what rounding may leave of an equality
from mmsgen.model.schema import Model


MAX_VALUE = 1e6    # |value| of every parameter and field in SI units (kg, m, kg m^2, rad): docs/security.md


def _minors(A) -> list:
    """The seven principal minors of a symmetric 3 x 3 matrix, with their order."""
    out = [(A[i][i], 1) for i in range(3)]
    out += [(A[i][i] * A[j][j] - A[i][j] * A[j][i], 2) for i, j in ((0, 1), (0, 2), (1, 2))]
    out.append((_det3(A), 3))
    return out


def _det3(A) -> sp.Expr:
    """det A by cofactors along the first row, unexpanded: sympy's Matrix.det expands its products,
    which for a merged body (the parallel-axis terms of many fixed links, each with its mass
    parameter) ran for more than ten minutes."""
    return (A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0])
            + A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]))


def conditions(model: Model) -> list[sp.Expr]:
    """Every condition of the model's physical validity that depends on its parameters, each an
    expression that must be positive, without repetition."""
    out = []
    for b in model.bodies:
        out.append(b.mass)                                          # masses are positive
        I = [[sp.sympify(c) for c in row] for row in b.inertia]
        for k, (m, _) in enumerate(_minors(I)):
            if k in (0, 3, 6):          # positive definite: the leading minors I11, I11 I22 - I12^2, det I
                out.append(m)
        trace = I[0][0] + I[1][1] + I[2][2]
        # I1 + I2 >= I3 for the principal moments: Sigma = tr(I)/2 E - I (the second moment of the
        # mass, int r r^T dm) is positive semi-definite
        S = [[(trace / 2 if i == j else 0) - I[i][j] for j in range(3)] for i in range(3)]
        if model.strict_inertia:        # otherwise the loader's warning: the dynamics need only det I > 0
            out += [m + TOL * trace ** order for m, order in _minors(S)]
        if b.joint is not None:                                     # springs and dampers are not negative
            out += [sp.sympify(b.joint.stiffness) + TOL, sp.sympify(b.joint.damping) + TOL]
    for c in model.contacts:
        for field, kind in CONTACT_TYPES[c.type].fields.items():
            if kind == LENGTH:                                      # radii are positive
                out.append(c.data[field])
            elif kind == CROWN:                                     # 0 <= crown < radius
                crown, radius = c.data[field], c.data["radius"]
                out += [crown + TOL * radius, radius - crown]
    out.append(sp.sympify(model.gravity) + TOL)                      # g >= 0 (its magnitude, along -up)
    out.append(sp.cos(model.ground.incline))                         # |incline| < pi/2
    out += [MAX_VALUE - sp.Abs(p.symbol) for p in model.parameters]   # the loader's bound, for any values
    return list(dict.fromkeys(e for e in map(sp.sympify, out) if e.free_symbols))


def failing(model: Model, values: dict) -> list[sp.Expr]:
    """The conditions that do not hold, evaluated in double precision as <prefix>_prepare evaluates
    them, at ``values`` (symbol -> float of every parameter and derived quantity, Model.values):
    a mass of 1e-300 kg is positive, but its inertia's determinant underflows to zero."""
    from mmsgen.core.tolerances import VALUES
    from mmsgen.model.expr import float_value
    values = {**values, TOL: VALUES["double"]["TOL_PARAMETER"]}
    out = []
    for expr in conditions(model):
        try:
            ok = float_value(expr, values) > 0
        except (ValueError, OverflowError, ZeroDivisionError):
            ok = False
        if not ok:
            out.append(expr)
    return out


def implausible_angles(model: Model, values: dict) -> list[str]:
    """A sentence for each parameter in radians given a value beyond one turn (|value| > 2 pi): an
    angle given in degrees by mistake (``-p lambda=18`` for the benchmark's 18 degree head tilt)
    runs otherwise without a word."""
    import math
    unit = {p.name: (p.unit or "").strip() for p in model.parameters}
    out = []
    for name, value in values.items():
        v = float(value)
        if unit.get(name) == "rad" and abs(v) > 2 * math.pi:
            out.append(f"{name}={v:g} rad is more than a turn: an angle in degrees? ({v:g} degrees is "
                       f"{math.radians(v):.6g} rad)")
    return out
