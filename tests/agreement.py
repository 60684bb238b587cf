"""One check for "the generated C agrees with the independent numeric reference": at each given
state and input, the state derivative, the multipliers (or, where a redundant set of rows makes
them not unique, the generalised constraint force C^T lambda, which is), the holonomic residuals
and the energy, each against mmsgen.analysis.reference (which shares no code with the derivation)."""
from __future__ import annotations

import numpy as np

from mmsgen.core.layout import QUAT, joints
from mmsgen.analysis.reference import Reference, quat_to_R


def relative(a, b) -> float:
    """max |a - b| over max(1, max |b|)."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, float(np.max(np.abs(b)))))


def assert_agrees_with_reference(cm, states, params: dict | None = None, rhs: float = 1e-10,
                                 multipliers: float | None = 1e-10, forces: float | None = None,
                                 heights: float | None = 1e-12, energy: float | None = None) -> dict:
    """Assert the agreement at every (x, u) of ``states`` with the parameters ``params`` (names ->
    values, the defaults otherwise); ``forces`` compares C^T lambda instead of lambda. A tolerance of
    None skips that quantity. Returns the worst relative error of each, and the number of states."""
    ref = Reference(cm.model, params=params, independent=cm.meta["independent"])
    p = cm.parameters(params)
    worst = {"rhs": 0.0, "multipliers": 0.0, "forces": 0.0, "heights": 0.0, "energy": 0.0}
    n = 0
    for x, u in states:
        xd, lam = cm.dynamics(x, u, p)
        _, _, lam_ref = ref.accelerations(x, u)
        worst["rhs"] = max(worst["rhs"], relative(xd, ref.rhs(x, u)))
        if multipliers is not None:
            worst["multipliers"] = max(worst["multipliers"], relative(lam, lam_ref))
        if forces is not None:
            C = ref.constraint_matrix(quat_to_R(x[QUAT]), x[joints(cm.model.n_joints)])
            worst["forces"] = max(worst["forces"], relative(C.T @ lam, C.T @ lam_ref))
        if heights is not None:
            worst["heights"] = max(worst["heights"], float(np.max(np.abs(cm.residuals(x, p)[0] - ref.heights(x)),
                                                                  initial=0.0)))
        if energy is not None:
            T, V = ref.energy(x)
            worst["energy"] = max(worst["energy"], abs(cm.energy(x, p)[2] - (T + V)) / max(1.0, abs(T + V)))
        n += 1
    assert n > 0, "no state to compare"
    for key, tol in (("rhs", rhs), ("multipliers", multipliers), ("forces", forces), ("heights", heights),
                     ("energy", energy)):
        if tol is not None:
            assert worst[key] < tol, (key, worst[key], tol)
    return {**worst, "states": n}
