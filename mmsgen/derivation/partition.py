"""Partition of the velocities and rank of the constraints (paper §5, eq. (11)).

The reduction splits the full velocity v = (eta_0, rdot) into independent velocities nu and
dependent ones v_D = -C_D^-1 C_I nu, where C = (A, B) are the constraint rows of (10). Which rows
are redundant (a cart on rigid axles has more rows than independent constraints), which velocities
can be independent, in which order the LU of C_D pivots, and which free coordinates the projection
on the holonomic constraints adjusts are all decided here, once, at a generic configuration on the
contact manifold (:mod:`mmsgen.model.configuration`).

The decision is taken on the *symbolic rows themselves*, evaluated numerically: a kinematic pass
(the forward recursion and the contact and coupling rows, the same stages the derivation runs)
builds them in a scope of its own, so the partition never depends on the numeric reference that
exists to check the result (:mod:`mmsgen.analysis.reference`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import sympy as sp

from mmsgen.derivation import newton_euler as ne
from mmsgen.core.layout import POS, QUAT, joint_index, joints, n_configuration
from mmsgen.derivation.constraints import constraint_rows
from mmsgen.model.contact_types import CONTACT_TYPES, n_rows
from mmsgen.model.configuration import generic_angles, onto_closures
from mmsgen.model.schema import Model
from mmsgen.derivation.reduction import choose_pivots
from mmsgen.core.rotations import axis_rot, frame_rotation, quat_mul, rotation_to_quat, vector
from mmsgen.derivation.symbolic import Scope
from mmsgen.derivation.tree_reduction import tree_sized

FREE_COORDINATES = ("height", "pitch", "roll")
RANK_TOL = 1e-9            # a row depends on those before it when its new part is below this of its norm
COND_MAX = 1e10            # the dependent block must be well conditioned at the generic configuration
FREE_COLUMN_MIN = 1e-7     # a coordinate moves no height when its column is below this of the largest
FREE_SIGMA_MIN = 1e-6      # the projection's chart: the unit columns' smallest singular value stays above


@dataclass
class Partition:
    """The structure of the reduction, decided at a generic configuration."""
    independent: list          # indices into model.velocity_names
    dependent: list
    kept: list                 # rows of (A, B) kept; the others follow from them (their multipliers 0)
    rows: np.ndarray           # every row of (A, B) as emitted, at the generic configuration
    pivots: tuple | None       # (rows, columns) of the LU of C_D, indices into kept and dependent (None: the tree's)
    free_coordinates: list     # what the projection on the holonomic constraints adjusts
    labels: list               # of every row: <contact>_<row label>
    sample: tuple = ()         # the generic configuration: (quaternion of R_e0, joint coordinates)
    nominal_rows: np.ndarray | None = None   # the rows at the nominal configuration, on the contacts

    @property
    def rank(self) -> int:
        return len(self.kept)

    @property
    def redundant(self) -> list:
        """The labels of the rows dropped as following from the kept ones."""
        return [lab for i, lab in enumerate(self.labels) if i not in self.kept]


@dataclass
class Kinematics:
    """Numeric functions of a model's symbolic constraint rows and holonomic residuals."""
    pattern: np.ndarray | None   # structural non-zeros of the rows (None: the rows' numeric non-zeros)
    labels: list               # of every row
    rows_at: Callable[..., np.ndarray]       # (R_e0, r) -> the rows at that configuration (numpy, m x N)
    heights_at: Callable[..., np.ndarray]    # (R_e0, r) -> the contact heights above O0
    residuals_of: Callable[..., np.ndarray]  # state x -> the holonomic residuals (heights, then couplings' phi)
    rows_f0_at: Callable[..., np.ndarray] | None = None  # (R_e0, r, parameter values) -> the rows with each contact's turned into F0's
    #                            axes, as the multipliers lambda are reported (m x N)


def kinematics(model: Model, spin_free: bool = True) -> Kinematics:
    """The forward recursion (eqs. 1, 2) and the constraint rows (10) in a scope of their own, with
    numeric functions of the configuration at the parameters' default values. The rows are the
    explicit ones (through the Jacobians) for a model of few velocities, and for a large one the
    rows' velocities C v evaluated at every unit velocity at once (C v is linear in v): the same
    numbers with no Jacobian, linear in the bodies."""
    explicit = not tree_sized(model)
    scope = Scope()
    scope.adopt_derived(model.derived)          # as the derivation has them
    N = model.n_velocities
    q = [sp.Symbol(f"q{k}", real=True) for k in range(4)]
    pos = [sp.Symbol(f"pos{k}", real=True) for k in range(3)]
    coords = {c: sp.Symbol(c, real=True) for c in model.coordinates}
    v = [sp.Symbol(f"v{k}", real=True) for k in range(N)]
    base = ne.base_frame(scope, model, q, pos)
    sigma = base.sigma
    states = ne.forward(scope, model, coords, v, sigma, spin_free=spin_free, jacobians=explicit)
    cons = constraint_rows(scope, model, states, base.height0, coords, v)
    rows, holonomic = cons.rows, cons.holonomic
    params = list(model.parameter_symbols)
    defaults = [p.default for p in model.parameters]
    r_syms = [coords[c] for c in model.coordinates]
    if explicit:
        rows_f = scope.numeric([e for row in rows for e in row], list(sigma) + r_syms + params)
        pattern = np.array([[e != 0 for e in row] for row in rows], dtype=bool)
    else:                       # C v at v = every unit vector: numpy arrays through the program
        vel_f = scope.numeric(cons.velocity, list(sigma) + r_syms + params + v)
        unit = list(np.eye(N))

        def rows_f(*args):
            return np.array([np.broadcast_to(np.asarray(e, dtype=float), (N,)) for e in vel_f(*args, *unit)]).reshape(-1)
        pattern = None          # the rows' numeric non-zeros stand for it (partition.choose)
    heights_f = scope.numeric(holonomic[:len(model.contacts)], list(sigma) + r_syms + params + pos)
    residuals_f = scope.numeric(holonomic, q + pos + r_syms + params)
    turns = [e for k in cons.kin if k.to_reference is not None for row in k.to_reference for e in row]
    rows_f0_f: list = []        # made on first use (the lift-off margin): not every kinematics needs it
    up = vector(model.ground.up)
    n = model.n_joints

    def rows_at(R, r):
        return np.array(rows_f(*(R.T @ up), *r, *defaults), dtype=float).reshape(len(rows), N)

    def heights_at(R, r):
        return np.array(heights_f(*(R.T @ up), *r, *defaults, 0.0, 0.0, 0.0), dtype=float)

    def residuals_of(x):
        x = np.asarray(x, dtype=float)
        return np.array(residuals_f(*x[QUAT], *x[POS], *x[joints(n)], *defaults), dtype=float)

    def rows_f0_at(R, r, values):
        if not rows_f0_f:
            rows_f0_f.append(scope.numeric(turns, list(sigma) + r_syms + params))
        out = np.array(rows_f0_f[0](*(R.T @ up), *r, *values), dtype=float)
        C = np.array(rows_f(*(R.T @ up), *r, *values), dtype=float).reshape(len(rows), N)
        j, k0 = 0, 0
        for k in cons.kin:          # lambda = to_reference mu, so G^T lambda = C^T mu for G = to_reference C
            n_rows = len(k.rows)
            if k.to_reference is not None:
                C[k0:k0 + n_rows] = out[j:j + 9].reshape(3, 3) @ C[k0:k0 + n_rows]
                j += 9
            k0 += n_rows
        return C
    return Kinematics(pattern, cons.labels, rows_at, heights_at, residuals_of, rows_f0_at)


def sample_configuration(model: Model, kin: Kinematics):
    """The generic configuration (R_e0, r): small roll, pitch and yaw, joints off nominal (the
    couplings' followers solved), then pitched and rolled onto the contacts (heights zero), since
    the rank of (A, B) on the contact manifold is what counts (four supports of a board give four
    vertical rows of rank three only when they all touch the ground)."""
    angles, r = generic_angles(model)
    r = onto_closures(model, r)
    up, fwd = vector(model.ground.up), vector(model.ground.forward)
    left = np.cross(up, fwd)
    R = axis_rot(up, angles[0]) @ axis_rot(fwd, angles[1]) @ axis_rot(left, angles[2]) \
        @ frame_rotation(model.reference, model.ground)
    return onto_contacts(model, kin, R, r), r


def onto_contacts(model, kin: Kinematics, R, r, iterations=30):
    """R pitched and rolled (and O0 raised) by Newton until every contact height is zero. Of the
    three freedoms (height, pitch, roll) it moves those, in this order, that the heights determine
    (as many as their rank: height and pitch for a bicycle, height and roll for two wheels on an
    axle, all three for a car), so the point reached is the one root near the start whatever the
    rounding on the way (a minimum-norm correction of all three made it depend on the path, and
    the path on the CPU's BLAS kernels: the emitted C differed from machine to machine)."""
    if not model.contacts:
        return R
    up, fwd = vector(model.ground.up), vector(model.ground.forward)
    left = np.cross(up, fwd)

    def moved(z):
        return axis_rot(left, z[1]) @ axis_rot(fwd, z[2]) @ R

    def heights(z):
        return z[0] + kin.heights_at(moved(z), r)

    def jacobian(z):
        J = np.column_stack([(heights(z + 1e-7 * e) - heights(z - 1e-7 * e)) / 2e-7 for e in np.eye(3)])
        if not (np.all(np.isfinite(J)) and np.all(np.isfinite(heights(z)))):   # never NaN into LAPACK (it prints)
            raise ValueError("a contact point is undefined near the generic configuration")
        return J
    z = np.zeros(3)
    if not np.all(np.isfinite(heights(z))):
        raise ValueError("a contact point is undefined at the generic configuration")
    z[0] = -np.mean(heights(z))
    J = jacobian(z)
    moving: list = []
    for c in range(3):
        sv = np.linalg.svd(J[:, moving + [c]], compute_uv=False)
        if len(sv) == len(moving) + 1 and sv[-1] > 1e-6 * max(sv[0], 1.0):
            moving.append(c)
    for _ in range(iterations):
        h = heights(z)
        if np.max(np.abs(h)) < 1e-15:
            break
        z[moving] -= np.linalg.lstsq(jacobian(z)[:, moving], h, rcond=None)[0]
    return moved(z)


def independent_rows(C: np.ndarray, tol: float = RANK_TOL) -> list:
    """Rows of C kept when (A, B) loses rank: in file order, each row that does not follow from
    those kept before it (its part orthogonal to them is above tol of its norm). The order, not
    rounding, decides which of two equivalent rows goes, so the choice is the same on every machine."""
    kept: list = []
    basis: list = []
    for i, row in enumerate(np.asarray(C, dtype=float)):
        norm = float(np.linalg.norm(row))
        rest = row.copy()
        for _ in range(2):                  # Gram-Schmidt, twice for orthogonality
            for b in basis:
                rest -= (rest @ b) * b
        rn = float(np.linalg.norm(rest))
        if norm > 0 and rn > tol * norm:
            kept.append(i)
            basis.append(rest / rn)
    return kept


def rank_at_generic(model: Model, kin: Kinematics | None = None) -> tuple[int, np.ndarray]:
    """The rank of (A, B) at the generic configuration, and the rows there."""
    kin = kin or kinematics(model)
    C = kin.rows_at(*sample_configuration(model, kin))
    return len(independent_rows(C)), C


def check_mobility(model: Model) -> None:
    """The constraints must leave motion (rank m' < 6 + n, paper §2) and exactly as many independent
    velocities as declared; a located ModelError otherwise. The rows are counted first; only when
    they do not fit is the rank taken at the generic configuration, since redundant rows (a cart on
    rigid axles) do not constrain."""
    m = sum(n_rows(c.type) for c in model.contacts) + len(model.couplings) + sum(lp.n_rows for lp in model.loops)
    n_vel = model.n_velocities
    n_ind = None if model.independent is None else len(model.independent)
    if (m < n_vel and n_ind in (None, n_vel - m)) or not (model.contacts or model.loops):
        return
    rank = m
    try:
        with np.errstate(all="ignore"):     # absurd sizes give inf, then a rank: the checks below say so
            rank, _ = rank_at_generic(model)
    except (ValueError, TypeError, ZeroDivisionError, OverflowError, FloatingPointError, np.linalg.LinAlgError):
        pass
    what = f"{m} constraint rows" + (f" of rank {rank}" if rank != m else "")
    if rank >= n_vel:
        raise model.error(("contacts",), f"{what} leave no motion: the mobility condition m < 6 + n = {n_vel} "
                                         "is violated")
    if n_ind is not None and n_ind != n_vel - rank:
        raise model.error(("independent_velocities",), f"{n_ind} independent velocities given, but {n_vel} "
                                                       f"velocities minus {what} leave {n_vel - rank}")


def velocity_split(model: Model, C: np.ndarray) -> tuple[list, list]:
    """Independent velocities (declared, or the columns left by a pivoted QR of the kept rows) and
    the dependent ones, as indices into model.velocity_names."""
    names = list(model.velocity_names)
    if model.independent:
        indep = [names.index(v) for v in model.independent]
        if len(indep) != len(names) - C.shape[0]:
            raise ValueError(f"{len(indep)} independent velocities declared, but {len(names)} velocities and "
                             f"{C.shape[0]} independent constraints leave {len(names) - C.shape[0]}")
    else:
        import scipy.linalg           # a third of a second to import: a cached run never needs it
        _, _, perm = scipy.linalg.qr(C, pivoting=True)
        dep = sorted(perm[:C.shape[0]])
        indep = [i for i in range(len(names)) if i not in dep]
    if model.speed is not None and names.index(model.speed) not in indep:
        raise model.error(("speed",), f"the speed {model.speed!r} is not an independent velocity: the constraints "
                                      f"determine it from {', '.join(names[i] for i in indep)}; name one of these, "
                                      f"or declare independent_velocities with {model.speed!r} among them")
    dep = [i for i in range(len(names)) if i not in indep]
    CD = C[:, dep]
    cond = np.linalg.cond(CD) if CD.size else 1.0
    if not np.isfinite(cond) or cond > COND_MAX:
        raise ValueError(f"the independent velocities {', '.join(names[i] for i in indep)} leave a singular "
                         f"constraint block at a generic configuration (condition number {cond:.3g})")
    return indep, dep


def choose(model: Model, spin_free: bool = True) -> Partition:
    """The partition of ``model``: kept rows, independent and dependent velocities, the LU's pivots
    and the projection's free coordinates."""
    kin = kinematics(model, spin_free)
    R, r = sample_configuration(model, kin)
    C_all = kin.rows_at(R, r)
    kept = independent_rows(C_all)
    indep, dep = velocity_split(model, C_all[kept])
    pattern = kin.pattern if kin.pattern is not None else C_all != 0.0
    # the dense LU's pivots (a large model is reduced by the tree, which chooses its own)
    pivots = None if tree_sized(model) else choose_pivots(C_all[np.ix_(kept, dep)], pattern[np.ix_(kept, dep)])
    return Partition(indep, dep, kept, C_all, pivots, free_coordinates(model, kin), kin.labels,
                     (tuple(machine_free(c) for c in rotation_to_quat(R)), tuple(machine_free(c) for c in r)),
                     nominal_rows(model, kin))


def machine_free(value) -> float:
    """A coordinate of the generic configuration as the emitted C may print what it gives: rounded
    to 12 decimal places (an angle, a quaternion's component, a length in metres). The configuration comes out of a Gauss-Newton solve by BLAS and LAPACK,
    whose last bits differ from one CPU's kernels to another's; the row norms evaluated there (the
    chart test's scale, eq. 11) carried that noise into the C (terms of 1e-18), so two machines
    emitted different bytes (a component that is zero but for rounding, 1e-17 here and 5e-18 there,
    most of all). It is any generic configuration: 12 places are as generic as 16."""
    return round(float(value), 12) + 0.0      # + 0.0: no negative zero


def nominal_rows(model: Model, kin: Kinematics) -> np.ndarray | None:
    """The rows at the nominal configuration (upright, the nominal joint angles, on the contacts),
    where a vehicle spends its time: the tree's pivots are chosen there first (mmsgen.derivation.tree_reduction).
    None where it is not defined."""
    try:
        r = onto_closures(model, [model.nominal.get(c, 0.0) for c in model.coordinates])
        R = onto_contacts(model, kin, frame_rotation(model.reference, model.ground), r)
        rows = kin.rows_at(R, r)
    except (ValueError, np.linalg.LinAlgError):
        return None
    return rows if np.all(np.isfinite(rows)) else None


def free_coordinates(model: Model, kin: Kinematics) -> list:
    """Which of (height, pitch, roll), the couplings' followers, the loops' solved coordinates and
    the other joints the projection on the holonomic constraints adjusts: greedily, in that order,
    each one taken while it keeps the holonomic Jacobian at the nominal configuration well
    conditioned (a planar loop's residuals, or a cart's rigid axles, have fewer independent
    directions than rows). The reference body's roll (a bicycle's lean) is the state a user sets
    most often and the one the motion is most sensitive to, so it is tried after every joint: the
    projection turns it only where no joint reaches the heights (a trailer's own hitch does).
    The list keeps the candidates' order."""
    nh = len(model.contacts) + len(model.couplings) + sum(lp.n_rows for lp in model.loops)
    if nh == 0:
        return []
    candidates = FREE_COORDINATES + tuple(cp.follower for cp in model.couplings) + \
        tuple(c for lp in model.loops for c in lp.solve_for)
    # then any other joint that moves a contact up or down (a trailer's drawbar pitch), for the
    # heights the reference body's pose cannot reach: the projection solves it like a follower
    candidates += tuple(c for c in model.coordinates if c not in candidates)
    columns = residual_derivatives(model, kin, candidates)
    norms = {fc: float(np.linalg.norm(c)) for fc, c in columns.items()}
    scale = max(norms.values())
    # each column scaled to unit length once: the test is then the same whatever the units (a
    # height per metre, per radian), 1 for orthogonal columns and 0 for dependent ones
    unit = {fc: columns[fc] / norms[fc] for fc in candidates if norms[fc] > FREE_COLUMN_MIN * scale}
    chosen: list = []
    for fc in [c for c in candidates if c != "roll"] + ["roll"]:
        if len(chosen) == nh:
            break
        if fc in unit and smallest_singular_value([unit[c] for c in chosen + [fc]]) > FREE_SIGMA_MIN:
            chosen.append(fc)
    return [c for c in candidates if c in chosen]


def residual_derivatives(model: Model, kin: Kinematics, coordinates) -> dict:
    """d residuals / d coordinate at the nominal configuration, by central differences (their
    error, ~1e-10, is far below the conditioning test they feed)."""
    x0 = nominal_configuration(model, kin)
    h = 1e-5
    return {fc: (kin.residuals_of(perturb(model, x0, fc, h)) - kin.residuals_of(perturb(model, x0, fc, -h))) / (2 * h)
            for fc in coordinates}


def smallest_singular_value(columns: list) -> float:
    return float(np.linalg.svd(np.column_stack(columns), compute_uv=False)[-1])


def nominal_configuration(model: Model, kin: Kinematics) -> np.ndarray:
    """(quaternion, position, joint coordinates) upright at the nominal joint angles, O0 lowered
    by the mean contact height (not projected)."""
    x = np.zeros(n_configuration(model.n_joints))
    x[QUAT] = rotation_to_quat(frame_rotation(model.reference, model.ground))
    for c in model.coordinates:
        x[joint_index(model.coordinates, c)] = model.nominal.get(c, 0.0)
    heights = contact_heights(model, kin, x)
    if len(heights):
        x[POS] -= vector(model.ground.up) * float(np.mean(heights))
    return x


def contact_heights(model: Model, kin: Kinematics, x) -> np.ndarray:
    """The contacts' heights at the upright nominal configuration ``x``; a located ModelError where a
    contact has no lowest point there (a wheel lying flat, its axle along the ground's up, where
    d = up - (up . a) a of the contact model vanishes), which no projection can mend."""
    with np.errstate(all="ignore"):
        try:
            heights = np.asarray(kin.residuals_of(x)[:len(model.contacts)], dtype=float)
        except (ZeroDivisionError, ValueError, OverflowError):
            heights = np.full(len(model.contacts), np.nan)
    if np.all(np.isfinite(heights)):
        return heights
    wheels = [c.name for c in model.contacts if CONTACT_TYPES[c.type].touch == "rim"]
    which = (f"the wheel '{wheels[0]}' lies flat" if len(wheels) == 1 else
             f"one of the wheels {', '.join(repr(w) for w in wheels)} lies flat" if wheels else
             "a contact has no lowest point")
    # the residuals are evaluated together: a coupling's or a loop's may be the one that fails
    other = " (or a coupling's or loop closure's expression has no value there)" if (model.couplings or
                                                                                    model.loops) else ""
    raise model.error(("reference",), f"at the nominal attitude (the reference body's up and forward on the "
                                      f"ground's, the joints at their nominal angles) {which}, its axle along the "
                                      f"ground's up{other}: give the reference body's axes so that the vehicle "
                                      "stands upright")


def perturb(model: Model, x, coordinate: str, delta: float) -> np.ndarray:
    """Move a configuration along a free coordinate (height, a turn of the reference body about its
    left or forward axis, or a joint coordinate)."""
    x = np.array(x, dtype=float)
    if coordinate in model.coordinates:
        x[joint_index(model.coordinates, coordinate)] += delta
        return x
    if coordinate == "height":
        x[POS] += delta * vector(model.ground.up)
        return x
    axis = vector(model.reference.left if coordinate == "pitch" else model.reference.forward)
    dq = np.concatenate([[math.cos(delta / 2)], math.sin(delta / 2) * axis])
    x[QUAT] = quat_mul(x[QUAT], dq)
    return x
