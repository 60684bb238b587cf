"""The constraint rows (A, B) of (10), paper §6.2: every contact's rows (its contact model, through
the registry of :mod:`mmsgen.model.contact_types`), every coupling's (:mod:`mmsgen.derivation.couplings`) and every loop
closure's (:mod:`mmsgen.derivation.loops`), stacked in file order, with the velocity C v of each row (whose time
derivative gives Cdot v, eq. 12) and the holonomic residuals the projection keeps at zero. The
multipliers of the kept rows are turned back into forces in F0 here, since only the rows know
their frames."""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from mmsgen.derivation import couplings as coupling_models
from mmsgen.derivation import equations as EQ
from mmsgen.derivation import loops as loop_models
from mmsgen.derivation import spatial as S
from mmsgen.derivation.contacts import kinematics as contact_models


@dataclass
class Constraints:
    kin: list          # ContactKinematics of each contact, then of each coupling, then of each loop
    rows: list         # every row of (A, B): N coefficients of the full velocity v = (eta0, rdot)
    velocity: list     # C v, row by row
    holonomic: list    # contact heights, then the couplings' phi, then the loops' gaps (and hinge axes)

    @property
    def labels(self) -> list:
        return [lab for k in self.kin for lab in k.row_labels]


def constraint_rows(scope, model, states, height0, coords: dict, v: list) -> Constraints:
    """Eq. (10): the rows of the contacts (from the bodies' states of the forward recursion), of
    the couplings (from the joint coordinates) and of the loop closures (from the bodies' states)."""
    kin = [contact_models.build(scope, model, c, states, height0) for c in model.contacts]
    kin += [coupling_models.build(scope, model, cp, coords, v) for cp in model.couplings]
    kin += [loop_models.build(scope, model, lp, states, v) for lp in model.loops]
    return Constraints(kin, [row for k in kin for row in k.rows], [e for k in kin for e in k.velocity],
                       [h for k in kin for h in k.holonomic])


def multipliers_in_F0(scope, cons: Constraints, kept: list, multipliers: list) -> list:
    """The multipliers of (9) per row, each contact's turned into the axes of F0 (the paper's
    convention); a dropped row's is 0: of the forces a redundant set allows, the one on the kept rows."""
    per_row = [sp.Integer(0)] * len(cons.rows)
    for i, e in zip(kept, multipliers):
        per_row[i] = e
    lambdas, k0 = [], 0
    for k in cons.kin:
        local = per_row[k0:k0 + len(k.rows)]
        lambdas += list(S.matvec(k.to_reference, local)) if k.to_reference is not None else local
        k0 += len(k.rows)
    return [scope.let(f"lambdaF0_{i + 1}", e, EQ.MULTIPLIERS) for i, e in enumerate(lambdas)]


def multiplier_map(cons: Constraints, kept: list) -> list:
    """T with lambda = T mu: the multipliers per row in the axes of F0 (as multipliers_in_F0 gives
    them) from the multipliers mu of the kept rows, for the solve of (9)-(10) that needs no chart."""
    T = [[sp.Integer(0)] * len(kept) for _ in cons.rows]
    k0 = 0
    for k in cons.kin:
        n = len(k.rows)
        for a in range(n):
            for b in range(n):
                if k0 + b not in kept:
                    continue
                coef = k.to_reference[a][b] if k.to_reference is not None else sp.Integer(int(a == b))
                T[k0 + a][kept.index(k0 + b)] = sp.sympify(coef)
        k0 += n
    return T
