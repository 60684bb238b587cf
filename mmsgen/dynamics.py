"""From a checked model to the named symbolic outputs of every emitted function.

``derive`` composes the stages of the paper: the forward and backward Newton-Euler recursions
(free dynamics (9)), the contact models (constraints (10)), the reduction (11)-(16) with the
reconstruction (14) on SE(3), the multipliers, the energy, the constraint residuals, the holonomic
Jacobian used to project states back on the contact manifold, and the named outputs.  It knows
trees, joints and contact models, never a particular vehicle.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from . import contacts as contact_models
from . import couplings as coupling_models
from . import newton_euler as ne
from . import reduction as red
from . import spatial as S
from .model.schema import Model
from .reference import Reference, quat_mul
from .symbolic import Scope

STATUS = {"MMS_OK": 0, "MMS_ERR_SINGULAR": 1, "MMS_ERR_MASS": 2, "MMS_ERR_CONTACT": 3,
          "MMS_ERR_NONFINITE": 4, "MMS_ERR_NEWTON": 5, "MMS_ERR_STATE": 6}
STATUS_DOC = {
    "MMS_OK": "success",
    "MMS_ERR_SINGULAR": "the block of the constraint matrix that gives the dependent velocities is singular "
                        "(the chosen independent velocities cannot describe this state)",
    "MMS_ERR_MASS": "the reduced inertia matrix H^T M H is not positive definite",
    "MMS_ERR_CONTACT": "a contact point is undefined (a wheel lies flat on the ground)",
    "MMS_ERR_NONFINITE": "an output is not finite (NaN or infinity in the inputs or parameters; the outputs are "
                         "tested through their sum, so outputs near the overflow threshold count too)",
    "MMS_ERR_NEWTON": "the projection on the holonomic contact constraints did not converge",
    "MMS_ERR_STATE": "the orientation quaternion is far from unit norm (|q|^2 outside (0.25, 4))",
}
FREE_COORDINATES = ("height", "pitch", "roll")


@dataclass
class Quantity:
    name: str
    unit: str = ""
    doc: str = ""


@dataclass
class Function:
    """One emitted function: its arguments and its outputs (argument name -> expressions)."""
    name: str
    doc: str
    equation: str
    args: list                       # input arrays: 'x', 'u', 'p'
    outputs: list                    # [(arg name, size macro, [expr...], [Quantity...])]


@dataclass
class Dynamics:
    model: Model
    scope: Scope
    states: list                     # Quantity per state entry
    inputs: list
    params: list
    lambdas: list
    holonomic: list
    velocity_rows: list
    outputs: list                    # Quantity per entry of <name>_outputs
    independent: list                # indices into model.velocity_names
    dependent: list
    free_coordinates: list           # for the projection on the holonomic constraints
    symbol_names: dict               # SymPy symbol -> C name of a model input
    functions: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    spin_free: list = field(default_factory=list)
    redundant: list = field(default_factory=list)   # constraint rows dropped as dependent (their multipliers 0)
    folded: bool = False             # parameters baked in: the workspace is printed as literals


def state_names(model: Model, independent_names) -> list[str]:
    return (["quat_w", "quat_x", "quat_y", "quat_z", "pos_x", "pos_y", "pos_z"]
            + list(model.coordinates) + list(independent_names))


def sample_configuration(model: Model, ref: Reference):
    """A generic configuration (fixed, deterministic): small roll, pitch and yaw, joints off
    nominal (the couplings' followers solved), then pitched and rolled onto the contacts (heights
    zero), since the rank of (A, B) on the contact manifold is what counts (four supports of a
    board give four vertical rows of rank three only when they all touch the ground)."""
    n = model.n_joints
    rng = np.random.default_rng(12345)
    angles = 0.05 + 0.1 * rng.random(3)
    R = _rotation_from_body_angles(model, angles)
    r = np.array([model.nominal.get(c, 0.0) for c in model.coordinates]) + 0.1 + 0.2 * rng.random(n)
    r = ref.onto_couplings(r)           # the couplings' followers solved first: the contacts depend on r
    return _onto_contacts(model, ref, R, r), r


def _onto_contacts(model, ref, R, r, iterations=30):
    """R pitched and rolled (and O0 raised) by Gauss-Newton until every contact height is zero
    (least squares: the minimum-norm correction when fewer heights than freedoms)."""
    from .reference import axis_rot
    if not model.contacts:
        return R
    up = np.array([float(c) for c in model.ground.up])
    fwd = np.array([float(c) for c in model.ground.forward])
    left = np.cross(up, fwd)

    def moved(z):
        return axis_rot(left, z[1]) @ axis_rot(fwd, z[2]) @ R

    def heights(z):
        return np.array([z[0] + h for _, _, h in ref.contact_points(moved(z), r)])
    z = np.zeros(3)
    if not np.all(np.isfinite(heights(z))):
        raise ValueError("a contact point is undefined at the generic configuration")
    z[0] = -np.mean(heights(z))
    for _ in range(iterations):
        h = heights(z)
        if np.max(np.abs(h)) < 1e-13:
            break
        J = np.column_stack([(heights(z + 1e-7 * e) - heights(z - 1e-7 * e)) / 2e-7 for e in np.eye(3)])
        if not (np.all(np.isfinite(J)) and np.all(np.isfinite(h))):    # never NaN into LAPACK (it prints)
            raise ValueError("a contact point is undefined near the generic configuration")
        z -= np.linalg.lstsq(J, h, rcond=None)[0]
    return np.real(moved(z))


def _rotation_from_body_angles(model, angles):
    """Ground-from-body rotation: yaw about up, roll about forward, pitch about left (small angles)."""
    from .reference import axis_rot
    up = np.array([float(c) for c in model.ground.up])
    fwd = np.array([float(c) for c in model.ground.forward])
    left = np.cross(up, fwd)
    base = _base_rotation(model)
    Rg = axis_rot(up, angles[0]) @ axis_rot(fwd, angles[1]) @ axis_rot(left, angles[2])
    return Rg @ base


def _base_rotation(model):
    """Rotation taking the reference body's (up, forward) axes onto the ground's."""
    gu, gf = (np.array([float(c) for c in model.ground.up]), np.array([float(c) for c in model.ground.forward]))
    bu, bf = (np.array([float(c) for c in model.reference.up]), np.array([float(c) for c in model.reference.forward]))
    G = np.column_stack([gu, gf, np.cross(gu, gf)])
    B = np.column_stack([bu, bf, np.cross(bu, bf)])
    return G @ B.T


def independent_rows(C: np.ndarray, tol: float = 1e-9) -> list:
    """Rows of C kept when (A, B) loses rank (a cart on rigid axles has more rows than independent
    constraints): in file order, each row that does not follow from those kept before it (its
    part orthogonal to them is above tol of its norm). The order, not rounding, decides which of
    two equivalent rows goes, so the choice is the same on every machine."""
    kept, basis = [], []
    for i, row in enumerate(np.asarray(C, dtype=float)):
        norm = float(np.linalg.norm(row))
        r = row.copy()
        for _ in range(2):                  # Gram-Schmidt, twice for orthogonality
            for q in basis:
                r -= (r @ q) * q
        rn = float(np.linalg.norm(r))
        if norm > 0 and rn > tol * norm:
            kept.append(i)
            basis.append(r / rn)
    return kept


def choose_partition(model: Model, ref: Reference):
    """Independent velocities (declared, or the columns left by a pivoted QR of C at a sample
    configuration) and the kept constraint rows; returns (indep, dep, C, kept rows)."""
    R, r = sample_configuration(model, ref)
    C_all = ref.constraint_matrix(R, r)
    kept = independent_rows(C_all)
    C = C_all[kept]
    names = list(model.velocity_names)
    if model.independent:
        indep = [names.index(v) for v in model.independent]
        if len(indep) != len(names) - len(kept):
            raise ValueError(f"{len(indep)} independent velocities declared, but {len(names)} velocities and "
                             f"{len(kept)} independent constraints leave {len(names) - len(kept)}")
    else:
        import scipy.linalg
        _, _, perm = scipy.linalg.qr(C, pivoting=True)
        dep = sorted(perm[:C.shape[0]])
        indep = [i for i in range(len(names)) if i not in dep]
    dep = [i for i in range(len(names)) if i not in indep]
    CD = C[:, dep]
    cond = np.linalg.cond(CD) if CD.size else 1.0
    if not np.isfinite(cond) or cond > 1e10:
        raise ValueError(f"the independent velocities {', '.join(names[i] for i in indep)} leave a singular "
                         f"constraint block at a generic configuration (condition number {cond:.3g})")
    return indep, dep, C_all, kept


def _ground_axis_in_F0(scope, Re0, axis_e, name) -> list:
    """eR0^T axis_e as three symbols defined from the quaternion (their rates follow from Omega0)."""
    out = []
    for k, ax in enumerate("xyz"):
        s_ = scope._fresh(f"{name}_{ax}")
        scope.defs[s_] = sp.expand(sum(Re0[i][k] * axis_e[i] for i in range(3)))
        out.append(s_)
    return out


def derive(model: Model, spin_free: bool = True, progress=None, fold_parameters: bool = False,
           jacobians: bool = False) -> Dynamics:
    """Run the whole symbolic pipeline on ``model``."""
    t0 = time.perf_counter()
    timings = {}

    def stage(name):
        nonlocal t0
        now = time.perf_counter()
        timings[name] = now - t0
        t0 = now
        if progress:
            progress(name, timings[name])

    scope = Scope()
    names = list(model.velocity_names)
    ref = Reference(model)
    indep, dep, _, _ = choose_partition(model, ref)
    ref.independent = indep
    indep_names = [names[i] for i in indep]
    snames = state_names(model, indep_names)
    sym = {nm: sp.Symbol(nm, real=True) for nm in snames}
    symbol_names = {}
    for nm in snames:
        symbol_names[sym[nm]] = f"x_{nm}"
    for p in model.parameters:
        symbol_names[p.symbol] = f"p_{p.name}"
    taus = {c: sp.Symbol(f"tau_{c}", real=True) for c in model.coordinates}
    for c, s in taus.items():
        symbol_names[s] = f"u_tau_{c}"
    placeholders = {names[i]: sp.Symbol(f"v_{names[i]}", real=True) for i in dep}
    for nm, s in placeholders.items():
        symbol_names[s] = f"v_{nm}"
    scope.reserve(symbol_names.values())
    scope.reserve(s.name for s in symbol_names)
    v = [sym[nm] if nm in sym else placeholders[nm] for nm in names]
    q = [sym["quat_w"], sym["quat_x"], sym["quat_y"], sym["quat_z"]]
    pos = [sym["pos_x"], sym["pos_y"], sym["pos_z"]]
    coords = {c: sym[c] for c in model.coordinates}
    stage("load")

    # orientation of B0: the vertical seen in F0, sigma = eR0^T s_e (its rate is sigma x Omega0)
    Re0 = S.quat_to_R(q)
    up_e = tuple(model.ground.up)
    sigma = _ground_axis_in_F0(scope, Re0, up_e, "up0")
    height0 = scope.let("height0", S.dot(up_e, pos))
    qn2 = scope.let("quat_n2", sum(c * c for c in q))
    scope.require_positive(qn2 - sp.Rational(1, 4), "MMS_ERR_STATE", everywhere=True)
    scope.require_positive(4 - qn2, "MMS_ERR_STATE", everywhere=True)
    # on an incline, gravity leans towards the ground's forward axis: its F0 image phi joins sigma
    incline, lift0, phi = model.ground.incline, None, None
    if incline != 0:
        phi = _ground_axis_in_F0(scope, Re0, tuple(model.ground.forward), "fwd0")
        ca, sa = scope.let("incline_c", sp.cos(incline)), scope.let("incline_s", sp.sin(incline))
        lift0 = tuple(scope.lets("lift0", [ca * sigma[k] - sa * phi[k] for k in range(3)], "xyz"))
    states = ne.forward(scope, model, coords, v, tuple(sigma), spin_free=spin_free, lift0=lift0)
    free = ne.backward(scope, model, states)
    stage("recursions")

    # constraints (10) and the velocity of the contact points
    kin = [contact_models.build(scope, model, c, states, height0) for c in model.contacts]
    kin += [coupling_models.build(scope, model, cp, coords, v) for cp in model.couplings]
    C_all = [row for k in kin for row in k.rows]
    Cv = [e for k in kin for e in k.velocity]
    # the rows as emitted, at the sample configuration: which to keep, and the LU pivots
    R_s, r_s = sample_configuration(model, ref)
    sigma_s = R_s.T @ np.array([float(c) for c in model.ground.up])
    inputs = list(sigma) + [coords[c] for c in model.coordinates] + list(model.parameter_symbols)
    values = list(sigma_s) + list(r_s) + [p.default for p in model.parameters]
    C_sample = np.array(scope.numeric([e for row in C_all for e in row], inputs)(*values),
                        dtype=float).reshape(len(C_all), len(names))
    kept = independent_rows(C_sample)
    C = [C_all[i] for i in kept]        # redundant rows dropped: they follow from the kept ones
    m = len(C)
    pattern = np.array([[C[r][c] != 0 for c in dep] for r in range(m)])
    rows, cols = red.choose_pivots(C_sample[np.ix_(kept, dep)], pattern)
    CD = [[C[r][c] for c in dep] for r in range(m)]
    lu = red.lu_factor(scope, CD, rows, cols)
    v_ind = [sym[nm] for nm in indep_names]
    D, vD = red.velocity_split(scope, C, indep, dep, lu, v_ind)
    for k, i in enumerate(dep):
        scope.bind(placeholders[names[i]], vD[k])
    # Cdot v: time derivative of the contact-point velocity with v frozen; r moves with rdot and
    # the vertical with sigma x Omega0, so the contact point follows its motion over the rim
    Omega0 = states[0].frame_twist[1]      # the frame's rate: Omega0, less the spin of a non-spinning B0
    seeds = {coords[c]: v[6 + k] for k, c in enumerate(model.coordinates)}
    for k, s_ in enumerate(S.cross(sigma, Omega0)):
        seeds[sigma[k]] = s_
    for s_, rate in ne.motion_rates(states).items():      # kappa_j and the verticals' rates, reused
        seeds.setdefault(s_, rate)
    Cdot_v = [scope.derivative(Cv[i], seeds, "t") for i in kept]
    stage("constraints")

    passive = ne.passive_torques(model, coords, v[6:])      # joint springs and dampers
    tau = [sp.Integer(0)] * 6 + [taus[c] + f for c, f in zip(model.coordinates, passive)]
    reduced = red.reduce_dynamics(scope, free.M, free.F, tau, C, Cdot_v, indep, dep, lu, D, v)
    # multipliers in the axes of F0 (the paper's convention): each contact's rows -> F0
    # a dropped row's multiplier is 0: of the forces a redundant set allows, the one on the kept rows
    multipliers = [sp.Integer(0)] * len(C_all)
    for i, e in zip(kept, reduced.multipliers):
        multipliers[i] = e
    lambdas, k0 = [], 0
    for k in kin:
        n_rows = len(k.rows)
        local = multipliers[k0:k0 + n_rows]
        lambdas += list(S.matvec(k.to_reference, local)) if k.to_reference is not None else local
        k0 += n_rows
    lambdas = [scope.let(f"lambdaF0_{i + 1}", e) for i, e in enumerate(lambdas)]
    # reconstruction (14): quaternion and position rates
    half = scope.lets("half_Omega0", [w / 2 for w in Omega0], "xyz")   # exact: halving rounds nothing
    qdot = list(quat_mul(q, [0] + list(half)))
    posdot = S.matvec(Re0, v[0:3])
    xdot = list(qdot) + list(posdot) + v[6:] + reduced.nu_dot
    stage("reduction")

    T, Vg = ne.energy(scope, model, states, model.gravity, height0,
                      None if phi is None else (incline, S.dot(tuple(model.ground.forward), pos), tuple(phi)),
                      coords)
    holo = [h for k in kin for h in k.holonomic]

    # holonomic Jacobian w.r.t. the free coordinates used by the projection
    lat = _reference_axis(model, "left")
    fwd = _reference_axis(model, "forward")
    directions = {
        "height": {pos[i]: up_e[i] for i in range(3)},
        "pitch": {sigma[i]: e for i, e in enumerate(S.cross(sigma, lat))},
        "roll": {sigma[i]: e for i, e in enumerate(S.cross(sigma, fwd))},
    }
    directions.update({cp.follower: {coords[cp.follower]: sp.Integer(1)} for cp in model.couplings})
    free_coords = _choose_free_coordinates(model, ref)
    tags = {fc: fc if fc in FREE_COORDINATES else f"free{7 + model.coordinates.index(fc)}" for fc in free_coords}
    hjac = [[scope.derivative(h, directions[fc], tags[fc]) for fc in free_coords] for h in holo]

    # named outputs: yaw, roll, pitch (Meijaard's convention), model outputs, contact angles
    out_q, out_e = [], []
    G = np.array([[float(c) for c in model.ground.forward], [-float(c) for c in model.ground.left],
                  [-float(c) for c in model.ground.up]]).T
    B = np.array([[float(c) for c in model.reference.forward], [-float(c) for c in model.reference.left],
                  [-float(c) for c in model.reference.up]]).T
    Rs = [[sum(sp.Integer(int(G[a][i])) * Re0[a][b] * sp.Integer(int(B[b][j])) for a in range(3) for b in range(3))
           for j in range(3)] for i in range(3)]
    Rs = [[scope.let(f"Rsae{i}{j}", Rs[i][j]) for j in range(3)] for i in range(3)]
    out_e += [sp.atan2(-Rs[0][1], Rs[1][1]), sp.atan2(Rs[2][1], sp.sqrt(Rs[2][0] ** 2 + Rs[2][2] ** 2)),
              sp.atan2(-Rs[2][0], Rs[2][2])]
    out_q += [Quantity("yaw", "rad", "yaw of the reference body about the vertical, positive turning right"),
              Quantity("roll", "rad", "roll about the yawed forward axis, positive leaning right"),
              Quantity("pitch", "rad", "pitch about the rolled lateral axis, positive nose up")]
    for o in model.outputs:
        out_e.append(o.expr.xreplace(coords))
        out_q.append(Quantity(o.name, o.unit, o.description))
    for k in kin:
        if k.angle is not None:
            out_e.append(k.angle)
            out_q.append(Quantity(k.angle_name, "rad", f"angle of the contact point on the rim of '{k.name}'"))
    out_e += [S.dot(tuple(model.ground.forward), pos), S.dot(tuple(model.ground.left), pos)]
    out_q += [Quantity("x", "m", "position of O0 along the ground's forward axis"),
              Quantity("y", "m", "position of O0 along the ground's left axis")]
    for k, c in zip(kin, model.contacts):   # contact points on the ground (top views) and wheel headings
        g = S.add(pos, S.matvec(Re0, k.point0))
        out_e += [S.dot(tuple(model.ground.forward), g), S.dot(tuple(model.ground.left), g)]
        out_q += [Quantity(f"{k.name}_x", "m", f"contact point of '{k.name}' along the ground's forward axis"),
                  Quantity(f"{k.name}_y", "m", f"contact point of '{k.name}' along the ground's left axis")]
        if "axis" in c.data:
            axle = S.matvec(Re0, S.matvec(k.to_reference, tuple(c.data["axis"])))
            head = S.cross(axle, up_e)            # rolling direction: horizontal, in the wheel plane
            hx, hy = S.dot(tuple(model.ground.forward), head), S.dot(tuple(model.ground.left), head)
            n = sp.sqrt(hx * hx + hy * hy)
            out_e += [hx / n, hy / n]
            out_q += [Quantity(f"{k.name}_hx", "", f"heading of '{k.name}' on the ground, forward component"),
                      Quantity(f"{k.name}_hy", "", f"heading of '{k.name}' on the ground, left component")]
    for i, nm in enumerate(names):
        out_e.append(v[i])
        out_q.append(Quantity(nm, "m/s" if i < 3 else "rad/s", "full velocity"))
    stage("outputs")

    quantities = _state_quantities(model, snames, indep_names)
    dyn = Dynamics(
        model=model, scope=scope, states=quantities,
        inputs=[Quantity(f"tau_{c}", "N m", f"torque of joint {c}") for c in model.coordinates],
        params=[Quantity(p.name, p.unit, p.description) for p in model.parameters],
        lambdas=[Quantity(f"lambda{k + 1}", *_lambda_doc(kk, lab))
                 for k, (kk, lab) in enumerate((kk, lab) for kk in kin for lab in kk.row_labels)],
        holonomic=[_holonomic_quantity(k) for k in kin],
        velocity_rows=[_velocity_row_quantity(kk, lab) for kk in kin for lab in kk.row_labels],
        outputs=out_q, independent=indep, dependent=dep, free_coordinates=free_coords,
        symbol_names=symbol_names, timings=timings,
        spin_free=[b.name for b, st in zip(model.bodies, states) if st.spin_free],
        redundant=[lab for i, lab in enumerate(lab for kk in kin for lab in kk.row_labels) if i not in kept],
    )
    X, U, P = "x", "u", "p"
    dyn.functions = {
        "rhs": Function("rhs", "State derivative xdot = f(x, u, p): reduced dynamics and reconstruction",
                        "eqs. (13)-(16) for nu_dot, (14) for the quaternion, position and joint rates",
                        [X, U, P], [("xdot", "NX", xdot, quantities)]),
        "dynamics": Function("dynamics", "State derivative and the Lagrange multipliers of the contacts",
                             "eqs. (13)-(16), (14) and lambda from (9)",
                             [X, U, P], [("xdot", "NX", xdot, quantities),
                                         ("lambda", "NLAMBDA", lambdas, dyn.lambdas)]),
        "energy": Function("energy", "Kinetic, potential and total mechanical energy",
                           "T = sum 1/2 eta_j^T M_j eta_j, V = sum m_j g height(G_j)",
                           [X, P], [("energy", "3", [T, Vg, T + Vg],
                                     [Quantity("T", "J"), Quantity("V", "J"), Quantity("E", "J")])]),
        "residuals": Function("residuals", "Holonomic (heights) and velocity (C v) constraint residuals",
                              "eq. (10) and the heights of the contact points",
                              [X, P], [("holonomic", "NHOL", holo, dyn.holonomic),
                                       ("velocity", "NLAMBDA", Cv, dyn.velocity_rows)]),
        "holonomic_jacobian": Function("holonomic_jacobian",
                                       "Heights of the contact points and their derivatives with respect to "
                                       "the free coordinates of the projection",
                                       "d height / d (" + ", ".join(free_coords) + ")",
                                       [X, P], [("holonomic", "NHOL", holo, dyn.holonomic),
                                                ("jacobian", "NHOL_JAC", [e for row in hjac for e in row], [])]),
        "outputs": Function("outputs", "Named outputs: attitude, model outputs, contact angles, position, velocities",
                            "Euler angles yaw-roll-pitch (Meijaard 2007), eq. (17) for the contact angles",
                            [X, P], [("y", "NY", out_e, out_q)]),
    }
    if jacobians:
        # exact Jacobians of xdot by forward mode through every definition (one direction per state
        # and input component), for on-board linearisation, LQR or an extended Kalman filter
        state_syms = [sym[nm] for nm in snames]
        xdot_now = dyn.functions["rhs"].outputs[0][2]
        A, Bm = [], []
        for k, s_ in enumerate(state_syms):
            A.append([scope.derivative(e, {s_: sp.Integer(1)}, f"jx{k}", through_bound=True) for e in xdot_now])
        for k, c in enumerate(model.coordinates):
            Bm.append([scope.derivative(e, {taus[c]: sp.Integer(1)}, f"ju{k}", through_bound=True) for e in xdot_now])
        nx, nin = len(state_syms), len(model.coordinates)
        dyn.functions["jacobian"] = Function(
            "jacobian", "Exact Jacobians of the state derivative: A = d xdot / d x, B = d xdot / d u (row major)",
            "forward-mode differentiation of eqs. (13)-(16) and (14) through every intermediate",
            [X, U, P], [("A", "NX * " + "NX", [A[c][r] for r in range(nx) for c in range(nx)], []),
                        ("B", "NX * " + "NIN", [Bm[c][r] for r in range(nx) for c in range(nin)], [])])
        stage("jacobians")
    everything = [e for f in dyn.functions.values() for _, _, exprs, _ in f.outputs for e in exprs]
    if fold_parameters:
        # bake the default values in (firmware that never changes them). The values that cancel
        # terms (0, 1, -1) are substituted here, so those terms vanish and constants propagate
        # forwards; every other value stays a symbol through hoisting and CSE, and emit.render
        # prints each workspace entry as its literal. Substituting all values distributed each
        # number over the sums it multiplies (bicycle rhs 895 operations against 877).
        values = {p.symbol: sp.Integer(int(p.default)) for p in model.parameters
                  if float(p.default) in (0.0, 1.0, -1.0)}
        for sym in list(scope.defs):      # definition order: constants propagate forwards
            e = scope.defs[sym].xreplace(values)
            scope.defs[sym] = e
            if e.is_Number and sym not in scope.opaque:
                values[sym] = e
        scope.checks = [(c.xreplace(values), st) for c, st in scope.checks]
        scope.global_checks = [c.xreplace(values) for c in scope.global_checks]
        everything = [sp.sympify(e).xreplace(values) for e in everything]
        dyn.folded = True
    # every parameter-only subexpression gets a definition of its own (hoisted into <prefix>_prepare)
    rewritten = iter(scope.hoist_constants(model.parameter_symbols, everything))
    for f in dyn.functions.values():
        f.outputs = [(arg, size, [next(rewritten) for _ in exprs], qs) for arg, size, exprs, qs in f.outputs]
    stage("assembly")
    return dyn


def _lambda_doc(kin, label: str) -> tuple:
    """(unit, description) of the multiplier of one row."""
    contact, direction = label.rsplit("_", 1)
    if kin.kind == "coupling":
        return "", (f"multiplier of the coupling '{contact}': the joints receive d phi / d r times it "
                    "(a torque per unit of phi on a revolute joint)")
    if direction in ("x", "y", "z"):
        return "N", f"ground force on '{contact}' along the {direction} axis of F0"
    return "N", f"{direction} ground force on '{contact}'"


def _holonomic_quantity(kin) -> Quantity:
    if kin.kind == "coupling":
        return Quantity(f"phi_{kin.name}", "", f"residual of the coupling '{kin.name}' (phi = 0)")
    return Quantity(f"height_{kin.name}", "m", f"height of the contact point of '{kin.name}' above the ground")


def _velocity_row_quantity(kin, label) -> Quantity:
    if kin.kind == "coupling":
        return Quantity(f"cv_{label}", "", f"rate d phi / dt of the coupling '{kin.name}'")
    return Quantity(f"cv_{label}", "m/s", "velocity of the contact material point, wheel frame axes")


def _reference_axis(model, which):
    return tuple(getattr(model.reference, which))


def _choose_free_coordinates(model, ref: Reference):
    """Which of (height, pitch, roll) and the couplings' followers the projection adjusts: greedily,
    while the holonomic Jacobian at the nominal configuration gains rank."""
    nh = len(model.contacts) + len(model.couplings)
    if nh == 0:
        return []
    x0 = nominal_state_guess(model, ref, {})
    base = ref.heights(x0)
    cols = []
    chosen = []
    eps = 1e-6
    for fc in FREE_COORDINATES + tuple(cp.follower for cp in model.couplings):
        x1 = perturb(model, x0, fc, eps)
        col = (ref.heights(x1) - base) / eps
        trial = np.column_stack(cols + [col])
        if np.linalg.matrix_rank(trial, tol=1e-8) > len(cols):
            cols.append(col)
            chosen.append(fc)
        if len(chosen) == nh:
            break
    return chosen


def perturb(model, x, coordinate, delta):
    """Move a state along a free coordinate (height, a body rotation about left/forward, or a joint
    coordinate)."""
    x = np.array(x, dtype=float)
    if coordinate in model.coordinates:
        x[7 + list(model.coordinates).index(coordinate)] += delta
        return x
    if coordinate == "height":
        x[4:7] += delta * np.array([float(c) for c in model.ground.up])
        return x
    axis = np.array([float(c) for c in (model.reference.left if coordinate == "pitch" else model.reference.forward)])
    dq = np.concatenate([[math.cos(delta / 2)], math.sin(delta / 2) * axis])
    x[:4] = quat_mul(x[:4], dq)
    return x


def nominal_state_guess(model, ref, values):
    """Upright nominal configuration (reference axes on the ground's), before projection."""
    R = _base_rotation(model)
    q = rotation_to_quat(R)
    n = model.n_joints
    n_nu = len(ref.independent) if ref.independent is not None else \
        model.n_velocities - len(independent_rows(ref.constraint_matrix(*sample_configuration(model, ref))))
    x = np.zeros(7 + n + n_nu)
    x[:4] = q
    for k, c in enumerate(model.coordinates):
        x[7 + k] = values.get(c, model.nominal.get(c, 0.0))
    heights = ref.contact_heights(x)
    if len(heights):
        x[4:7] -= np.array([float(c) for c in model.ground.up]) * float(np.mean(heights))
    return x


def rotation_to_quat(R):
    R = np.asarray(R, float)
    tr = np.trace(R)
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q) * (1 if q[0] >= 0 else -1)


def _state_quantities(model, snames, indep_names):
    out = [Quantity("quat_w", "", "orientation of B0: unit quaternion eR0 (scalar part)"),
           Quantity("quat_x", "", "orientation of B0: quaternion x"),
           Quantity("quat_y", "", "orientation of B0: quaternion y"),
           Quantity("quat_z", "", "orientation of B0: quaternion z"),
           Quantity("pos_x", "m", "position of O0 in the ground frame, x"),
           Quantity("pos_y", "m", "position of O0 in the ground frame, y"),
           Quantity("pos_z", "m", "position of O0 in the ground frame, z")]
    for c in model.coordinates:
        out.append(Quantity(c, "rad", "joint angle"))
    names = list(model.velocity_names)
    for nm in indep_names:
        i = names.index(nm)
        out.append(Quantity(nm, "m/s" if i < 3 else "rad/s", "independent velocity"))
    return out
