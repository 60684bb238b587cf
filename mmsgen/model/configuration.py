"""The generic configuration where the model's structure is decided, and the couplings solved on it.

The rank of the constraints (10), which rows are redundant and which velocities can be independent
are properties of a *generic* configuration: a fixed, deterministic one with small roll, pitch and
yaw and every joint 0.1 to 0.3 rad off nominal, so that no special symmetry of the nominal pose
(a bicycle upright and straight) hides a dependency. A coupling phi(r) = 0 fixes its follower there
(Newton on the follower coordinates), which is also how the loader checks that each coupling can
be solved for its follower. Numbers only: this module knows the model's data, not its dynamics.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from .schema import Model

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
    """The joint coordinates of the generic configuration, the couplings' followers solved."""
    return onto_couplings(model, generic_angles(model)[1])
