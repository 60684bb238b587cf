"""Joint couplings: holonomic relations phi(r) = 0 between joint coordinates.

A tree closed by a linkage (an Ackermann steering, gears, a four-bar) is the tree plus relations
between its joint coordinates. Each relation enters the constraints (10) as one more row, with no
component on eta_0:

    (d phi / d r) . rdot = 0,        its Cdot v:  rdot^T (d^2 phi / d r^2) rdot,

the second by the same forward-mode derivative as the contact rows (``Scope.derivative``). Its
multiplier is the generalised force the linkage transmits (the joints receive (d phi / d r) times
it), and phi itself joins the holonomic residuals, kept at zero by the projection through the
coupling's follower coordinate.
"""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import equations as EQ
from mmsgen.derivation.contacts.kinematics import ContactKinematics

ROW_SUFFIXES = ("phi",)      # the row's label: <coupling>_phi


def build(scope, model, coupling, coords, v):
    """The row, the rate and the residual of one coupling; ``coords`` maps each joint coordinate to
    its state symbol and ``v`` is the full velocity (eta_0, rdot)."""
    name, N = coupling.name, model.n_velocities
    phi = coupling.expr.xreplace({sp.Symbol(c, real=True): s for c, s in coords.items()})
    row = [sp.Integer(0)] * N
    for k, c in enumerate(model.coordinates):
        d = sp.diff(phi, coords[c])
        if d != 0:
            row[6 + k] = scope.let(f"{name}_C0_{6 + k}", d, EQ.CONSTRAINT_ROWS)
    rate = scope.let(f"{name}_vphi", sum(c * vi for c, vi in zip(row, v) if c != 0), EQ.COUPLINGS)
    return ContactKinematics(name=name, rows=[row], row_labels=[f"{name}_{s}" for s in ROW_SUFFIXES],
                             velocity=[rate], holonomic=[scope.let(f"{name}_phi", phi, EQ.COUPLINGS)], angle=None, angle_name="",
                             to_reference=None, point0=None, kind="coupling")
