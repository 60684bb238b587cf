"""From a checked model to the named symbolic outputs of every emitted function.

``derive`` composes the stages of the paper, each a function of its own module:

    partition.choose              rank of (A, B), independent velocities, pivots   (§5, eq. 11)
    newton_euler.free_dynamics    forward and backward recursions: M and F         (§3-§4, eqs. 1-9)
    constraints.constraint_rows   the contacts' and couplings' rows (A, B)         (§6.2, eq. 10)
    reduction.reduced_dynamics    v_D = D nu, Cdot v, H^T M H nu_dot = ...         (§5, eqs. 11-16)
    reduction.reconstruction      quaternion and position rates on SE(3)           (eq. 14)

then the energy, the constraint residuals, the holonomic Jacobian used to project states back on
the contact manifold and the named outputs, gathered into the table of emitted functions. It knows
trees, joints and contact models, never a particular vehicle.
"""
from __future__ import annotations

import time
import dataclasses
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from mmsgen.derivation import equations as EQ
from mmsgen.core import layout
from mmsgen.core.options import Options
from mmsgen.derivation import newton_euler as ne
from mmsgen.derivation import partition as partition_stage
from mmsgen.derivation import reduction as red
from mmsgen.derivation import tree_reduction as tree
from mmsgen.derivation import spatial as S
from mmsgen.derivation.constraints import Constraints, constraint_rows, multiplier_map, multipliers_in_F0
from mmsgen.model import validity
from mmsgen.model.schema import Model
from mmsgen.derivation.partition import FREE_COORDINATES, Partition
from mmsgen.derivation.symbolic import Scope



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
    internal: bool = False           # static in the C file: called by the template's own functions
    by_differences: bool = False     # written by the template from <prefix>_residuals, not derived
    optional: tuple = ()             # outputs a caller may leave out (NULL): computed after the others
    wrapper_of: str | None = None    # the function this one is, with its optional outputs left out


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
    reduction: str = "dense"         # how §5 was carried out: 'tree' (mmsgen.derivation.tree_reduction) or 'dense'


def state_names(model: Model, independent_names, dependent_names=()) -> list[str]:
    """The state layout (mmsgen.core.layout): quaternion, position of O0, joint coordinates, independent
    velocities, dependent velocities."""
    return layout.state_names(model.coordinates, independent_names, dependent_names)


@dataclass
class Symbols:
    """The inputs of the emitted functions as SymPy symbols, with their C names."""
    state: dict          # state name -> symbol
    names: dict          # symbol -> C name (x_*, u_tau_*, p_*)
    taus: dict           # joint coordinate -> torque symbol
    v: list              # the full velocity (eta0, rdot): state symbols, all of them
    dependent: list      # the state symbols of the dependent velocities
    coords: dict         # joint coordinate -> symbol
    q: list              # quaternion
    pos: list            # position of O0


def symbols(model: Model, part: Partition) -> Symbols:
    names = list(model.velocity_names)
    snames = state_names(model, [names[i] for i in part.independent], [names[i] for i in part.dependent])
    sym = {nm: sp.Symbol(nm, real=True) for nm in snames}
    c_names = {sym[nm]: f"x_{nm}" for nm in snames}
    for p in model.parameters:
        c_names[p.symbol] = f"p_{p.name}"
    for d in model.derived:
        c_names[d.symbol] = f"d_{d.name}"
    taus = {c: sp.Symbol(f"tau_{c}", real=True) for c in model.coordinates}
    for c, s in taus.items():
        c_names[s] = f"u_tau_{c}"
    v = [sym[nm] for nm in names]
    return Symbols(sym, c_names, taus, v, [sym[names[i]] for i in part.dependent],
                   {c: sym[c] for c in model.coordinates}, [sym[k] for k in layout.QUATERNION],
                   [sym[k] for k in layout.POSITION])


class _Clock:
    """Time spent in each stage (reported through ``progress``)."""

    def __init__(self, progress):
        self.progress, self.timings, self.t0 = progress, {}, time.perf_counter()

    def __call__(self, name):
        now = time.perf_counter()
        self.timings[name] = now - self.t0
        self.t0 = now
        if self.progress:
            self.progress(name, self.timings[name])


DENSE_BELOW = 16       # velocities: below, the dense reduction (a few bodies: its LU and M are the cheaper)
COMPARE_BELOW = 32     # velocities: from DENSE_BELOW to here both are derived and the cheaper rhs kept


def derive(model: Model, options: Options = Options(), progress=None) -> Dynamics:
    """Run the whole symbolic pipeline on ``model``: the paper's stages, then the emitted functions,
    as ``options`` asks (:class:`~mmsgen.core.options.Options`: the wheel frames, the parameters
    folded, the Jacobians, the reduction).

    ``options.reduction``: 'tree' (recursions over the tree, linear in the bodies: mmsgen.derivation.tree_reduction;
    models whose rows are all contacts), 'dense' (an LU of C_D and the assembled M: any model), or
    'auto': the dense one for a handful of bodies (the bicycle's 884 operations against the
    tree's 1,304; no shipped model of fewer than 16 velocities gains more than 9 by the tree),
    the tree for a large model, and in between whichever of the two gives the rhs fewer operations
    (the bicycle with 4 trailers, 21 velocities: the tree's 5,184 against 5,715)."""
    if options.reduction == "auto":
        if model.couplings or model.loops or model.n_velocities < DENSE_BELOW:
            options = options.replace(reduction="dense")
        elif model.n_velocities >= COMPARE_BELOW:
            options = options.replace(reduction="tree")
        else:
            both = [derive(model, options.replace(reduction=r), progress) for r in ("dense", "tree")]
            return min(both, key=lambda d: (rhs_operations(d), d.reduction == "tree"))   # a tie: dense
    spin_free, fold_parameters, jacobians, reduction = (options.spin_free, options.fold_parameters,
                                                        options.jacobians, options.reduction)
    clock = _Clock(progress)
    part = partition_stage.choose(model, spin_free)
    sy = symbols(model, part)
    scope = Scope()
    scope.reserve(sy.names.values())
    scope.reserve(s.name for s in sy.names)
    scope.adopt_derived(model.derived, EQ.PARAMETERS)     # first: everything else may name them
    for expr in validity.conditions(model):         # prepare refuses what the loader would
        scope.require_positive(expr, "MMS_ERR_PARAMETER", prepare=True)
    clock("load")
    base = ne.base_frame(scope, model, sy.q, sy.pos)
    explicit = reduction == "dense" or not tree.tree_sized(model)     # Jacobians, rows and M, or the tree alone
    free = ne.free_dynamics(scope, model, base, sy.coords, sy.v, spin_free, jacobians=explicit)
    clock("recursions")
    cons = constraint_rows(scope, model, free.bodies, base.height0, sy.coords, sy.v)
    clock("constraints")
    passive = ne.passive_torques(model, sy.coords, sy.v[6:])      # joint springs and dampers
    tau = [sp.Integer(0)] * 6 + [sy.taus[c] + f for c, f in zip(model.coordinates, passive)]
    Omega0 = free.bodies[0].frame_twist[1]   # the frame's rate: Omega0, less the spin of a non-spinning B0
    sample = dict(zip(sy.q, part.sample[0])) | dict(zip((sy.coords[c] for c in model.coordinates), part.sample[1]))
    seeds = ne.configuration_rates(free.bodies, base.sigma, sy.coords, sy.v, Omega0)
    plan = tree.plan_for(model, cons, part) if reduction == "tree" else None
    if plan is None and not explicit:      # the tree cannot carry this partition: the dense way, slowly
        return derive(model, options.replace(reduction="dense"), progress)
    if plan is not None:       # by recursions over the tree: linear in the bodies (mmsgen.derivation.tree_reduction)
        reduced = red.unreduced_terms(scope, free, cons, part, seeds, tau, explicit)
        tr = tree.tree_reduced_dynamics(scope, model, free, part, sy.v, tau, reduced.Cdot_v, model.gravity, plan)
        reduced.nu_dot, reduced.dependent_acc, reduced.multipliers, reduced.completion = \
            tr.nu_dot, tr.dependent_acc, tr.multipliers, tr.completion
        reduced.inertia, reduced.force = tr.inertia, tr.force
    else:                      # by a dense LU of C_D and the assembled M (mmsgen.derivation.reduction)
        reduced = red.reduced_dynamics(scope, free, cons, part, sy.v, sy.dependent, seeds, tau, sample)
    lambdas = multipliers_in_F0(scope, cons, part.kept, reduced.multipliers)
    xdot = red.reconstruction(scope, base, Omega0, sy.v, reduced.nu_dot) + reduced.dependent_acc
    clock("reduction")
    T, Vg = ne.energy(scope, model, free.bodies, model.gravity, base.height0,
                      None if base.phi is None else (base.incline, S.dot(tuple(model.ground.forward), sy.pos),
                                                     base.phi), sy.coords)
    # above 64 velocities the heights' derivatives are central differences in the C: the Jacobian
    # is dense (a trailer's heights depend on every hitch before it), so derived it is quadratic
    hjac = holonomic_jacobian(scope, model, base, sy.coords, cons.holonomic, part.free_coordinates) \
        if explicit else None
    out_e, out_q = named_outputs(scope, model, base, cons, sy)
    clock("outputs")
    dyn = Dynamics(
        model=model, scope=scope, states=_state_quantities(model, [model.velocity_names[i] for i in part.independent],
                                                           [model.velocity_names[i] for i in part.dependent]),
        inputs=[Quantity(f"tau_{c}", "N m", f"torque of joint {c}") for c in model.coordinates],
        params=[Quantity(p.name, p.unit, p.description) for p in model.parameters],
        lambdas=[Quantity(f"lambda{k + 1}", *_lambda_doc(model, kk, lab))
                 for k, (kk, lab) in enumerate((kk, lab) for kk in cons.kin for lab in kk.row_labels)],
        holonomic=[q for k in cons.kin for q in _holonomic_quantities(k)],
        velocity_rows=[_velocity_row_quantity(kk, lab) for kk in cons.kin for lab in kk.row_labels],
        outputs=out_q, independent=part.independent, dependent=part.dependent,
        free_coordinates=part.free_coordinates, symbol_names=sy.names, timings=clock.timings,
        spin_free=[b.name for b, st in zip(model.bodies, free.bodies) if st.spin_free],
        redundant=part.redundant, reduction="tree" if plan is not None else "dense",
    )
    dyn.functions = emitted_functions(dyn, xdot, lambdas, (T, Vg), cons, hjac, out_e)
    dyn.functions.update(unreduced_functions(dyn, xdot, reduced, multiplier_map(cons, part.kept)))
    dyn.functions.update(structure_functions(dyn, reduced, sy))
    if jacobians:
        add_state_jacobians(dyn, sy)
        clock("jacobians")
    if fold_parameters:
        fold_default_parameters(dyn)
    hoist_parameter_expressions(dyn)
    clock("assembly")
    return dyn


def rhs_operations(dyn: Dynamics) -> int:
    """Operations of the rhs after CSE, the parameter-only ones left out (prepare computes them):
    what decides between the reductions."""
    from mmsgen.derivation.cse import count_ops, optimise
    outputs = list(dyn.functions["rhs"].outputs[0][2])
    hoisted = dyn.scope.constant_defs(dyn.model.parameter_symbols)
    prog = [(s_, e) for s_, e in dyn.scope.program(outputs) if s_ not in hoisted]
    opt = optimise(prog, outputs, [])
    return count_ops([e for _, e in opt.statements] + opt.outputs)


def holonomic_jacobian(scope, model, base, coords, holonomic, free_coords) -> list:
    """d (heights, phi) / d (free coordinates), by forward mode: height moves O0 along the vertical,
    pitch and roll turn B0 about its left and forward axes (the vertical seen in F0 turns the
    other way), a coupling's follower and a loop's solved coordinates are joint coordinates. Rows:
    one per holonomic residual."""
    up_e = tuple(model.ground.up)
    sigma = base.sigma
    directions = {
        "height": {base.pos[i]: up_e[i] for i in range(3)},
        "pitch": {sigma[i]: e for i, e in enumerate(S.cross(sigma, tuple(model.reference.left)))},
        "roll": {sigma[i]: e for i, e in enumerate(S.cross(sigma, tuple(model.reference.forward)))},
    }
    directions.update({c: {coords[c]: sp.Integer(1)} for c in model.coordinates})   # a follower, solved
    tags = {fc: fc if fc in FREE_COORDINATES else f"free{layout.joint_index(model.coordinates, fc)}"
            for fc in free_coords}
    return [[scope.derivative(h, directions[fc], tags[fc], eq=EQ.HOLONOMIC_DERIVATIVES) for fc in free_coords]
            for h in holonomic]


def named_outputs(scope, model, base, cons: Constraints, sy: Symbols) -> tuple[list, list]:
    """yaw, roll, pitch (Meijaard's convention), the model's outputs, the contact angles, the
    position on the ground, each contact point and wheel heading (top views), the full velocity."""
    Re0, pos, v = base.Re0, sy.pos, sy.v
    up_e = tuple(model.ground.up)
    out_q, out_e = [], []
    G = np.array([[float(c) for c in model.ground.forward], [-float(c) for c in model.ground.left],
                  [-float(c) for c in model.ground.up]]).T
    B = np.array([[float(c) for c in model.reference.forward], [-float(c) for c in model.reference.left],
                  [-float(c) for c in model.reference.up]]).T
    Rs = [[sum(sp.Integer(int(G[a][i])) * Re0[a][b] * sp.Integer(int(B[b][j])) for a in range(3) for b in range(3))
           for j in range(3)] for i in range(3)]
    Rs = [[scope.let(f"Rsae{i}{j}", Rs[i][j], EQ.ATTITUDE) for j in range(3)] for i in range(3)]
    out_e += [sp.atan2(-Rs[0][1], Rs[1][1]), sp.atan2(Rs[2][1], sp.sqrt(Rs[2][0] ** 2 + Rs[2][2] ** 2)),
              sp.atan2(-Rs[2][0], Rs[2][2])]
    out_q += [Quantity("yaw", "rad", "yaw of the reference body about the vertical, positive turning right"),
              Quantity("roll", "rad", "roll about the yawed forward axis, positive leaning right"),
              Quantity("pitch", "rad", "pitch about the rolled lateral axis, positive nose up")]
    for o in model.outputs:
        out_e.append(o.expr.xreplace(sy.coords))
        out_q.append(Quantity(o.name, o.unit, o.description))
    for k in cons.kin:
        if k.angle is not None:
            out_e.append(k.angle)
            out_q.append(Quantity(k.angle_name, "rad", f"angle of the contact point on the rim of '{k.name}'"))
    out_e += [S.dot(tuple(model.ground.forward), pos), S.dot(tuple(model.ground.left), pos)]
    out_q += [Quantity("x", "m", "position of O0 along the ground's forward axis"),
              Quantity("y", "m", "position of O0 along the ground's left axis")]
    for k, c in zip(cons.kin, model.contacts):   # contact points on the ground (top views) and wheel headings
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
    for i, nm in enumerate(model.velocity_names):
        out_e.append(v[i])
        out_q.append(Quantity(nm, "m/s" if i < 3 else "rad/s", f"velocity {nm} (eta_0, then the joint rates)"))
    return out_e, out_q


def emitted_functions(dyn: Dynamics, xdot, lambdas, energy, cons: Constraints, hjac, out_e) -> dict:
    """The table of emitted functions: each one's arguments, outputs and the equations it implements."""
    X, U, P = "x", "u", "p"
    T, Vg = energy
    quantities = dyn.states
    return {
        "rhs": Function("rhs", "State derivative xdot = f(x, u, p): reduced dynamics and reconstruction",
                        "eqs. (13)-(16) for nu_dot, (14) for the quaternion, position and joint rates",
                        [X, U, P], [("xdot", "NX", xdot, quantities)], wrapper_of="dynamics"),
        "dynamics": Function("dynamics", "State derivative and the Lagrange multipliers of the contacts "
                             "(lambda may be NULL: then the state derivative alone is computed, as the rhs does)",
                             "eqs. (13)-(16), (14) and lambda from (9)",
                             [X, U, P], [("xdot", "NX", xdot, quantities),
                                         ("lambda", "NLAMBDA", lambdas, dyn.lambdas)], optional=("lambda",)),
        "energy": Function("energy", "Kinetic, potential and total mechanical energy",
                           "T = sum 1/2 eta_j^T M_j eta_j, V = sum m_j g height(G_j)",
                           [X, P], [("energy", "3", [T, Vg, T + Vg],
                                     [Quantity("T", "J"), Quantity("V", "J"), Quantity("E", "J")])]),
        "residuals": Function("residuals", "Holonomic (heights) and velocity (C v) constraint residuals",
                              "eq. (10) and the heights of the contact points",
                              [X, P], [("holonomic", "NHOL", cons.holonomic, dyn.holonomic),
                                       ("velocity", "NLAMBDA", cons.velocity, dyn.velocity_rows)]),
        "holonomic_jacobian": Function("holonomic_jacobian",
                                       "Heights of the contact points and their derivatives with respect to "
                                       "the free coordinates of the projection",
                                       "d height / d (" + ", ".join(dyn.free_coordinates) + ")"
                                       + (" by central differences of the heights" if hjac is None else ""),
                                       [X, P], [("holonomic", "NHOL", cons.holonomic, dyn.holonomic),
                                                ("jacobian", "NHOL_JAC",
                                                 [] if hjac is None else [e for row in hjac for e in row], [])],
                                       by_differences=hjac is None),
        "outputs": Function("outputs", "Named outputs: attitude, model outputs, contact angles, position, velocities",
                            "Euler angles yaw-roll-pitch (Meijaard 2007), eq. (17) for the contact angles",
                            [X, P], [("y", "NY", out_e, dyn.outputs)]),
    }


def structure_functions(dyn: Dynamics, reduced: red.Reduced, sy: Symbols) -> dict:
    """The reduced dynamics as a controller designer uses it (§8's "closed form suited to nonlinear
    control"): M(q) nu_dot = f(q, nu) + B(q) u with the rhs's own nu_dot, M = H^T M H (eq. 15), f the
    reduced forcing at u = 0 and B = -d f_r / d u (eq. 16), all row major; the template's
    <prefix>_inverse_dynamics solves it for u."""
    scope = dyn.scope
    M, fr = reduced.inertia, reduced.force
    assert M is not None and fr is not None
    taus = [sy.taus[c] for c in dyn.model.coordinates]
    f = [-e for e in scope.substituted(fr, {t: sp.Integer(0) for t in taus}, "u0")]
    f = [scope.let(f"bias{a}", e, EQ.BIAS) for a, e in enumerate(f)]
    B = [[scope.let(f"B{a}_{k}", -scope.derivative(fr[a], {t: sp.Integer(1)}, f"bu{k}", through_bound=True,
                                                      eq=EQ.INPUT_MAP), EQ.INPUT_MAP)
          for k, t in enumerate(taus)] for a in range(len(fr))]
    X, P = "x", "p"
    inputs: tuple = ("B", "NV * NIN", [e for row in B for e in row], [])
    input_map = Function("input_map", "The input map B(q) of M nu_dot = f + B u (row major, NV x NIN): the "
                                      "generalised force of each joint torque on the independent velocities",
                         "-d f_r / d u (eq. 16)", [X, P], [inputs])
    completion = dyn.functions.get("velocity_completion")
    if completion is not None:       # B is the kernel's D at the joints' rows: from the same statements
        dyn.functions["velocity_completion"] = dataclasses.replace(
            completion, outputs=list(completion.outputs) + [inputs], optional=("B",))
        input_map = dataclasses.replace(input_map, wrapper_of="velocity_completion")
    return {
        "input_map": input_map,
        "mass_matrix": Function("mass_matrix", "The reduced mass matrix M(q) of M nu_dot = f + B u (row major, NV x NV)",
                                "H^T M H (eq. 15)", [X, P], [("M", "NV * NV", [e for row in M for e in row], [])]),
        "bias": Function("bias", "The reduced forcing f(q, nu) of M nu_dot = f + B u: gravity, springs, dampers, "
                                 "velocity products, the contacts' Hdot nu",
                         "-H^T (F - tau(0)) - (M H)^T Hdot nu (eq. 16)", [X, P], [("f", "NV", f, [])]),
    }


def unreduced_functions(dyn: Dynamics, xdot, reduced: red.Reduced, lam_map) -> dict:
    """What the emitted C needs besides the reduced dynamics: the completion v_D = D nu of a state
    given by nu (eq. 11), the kept rows C of (10) (the projection of a velocity on their kernel), and
    the constrained system (9)-(10) itself, M a + F - tau = C^T lambda with C a = -Cdot v, from
    which <prefix>_rhs and <prefix>_dynamics get a and lambda where the chart nu leaves them (a block
    C_D near singularity). Internal: the template's own functions call them."""
    n_conf = layout.n_configuration(dyn.model.n_joints)
    if not reduced.completion:
        return {}
    q: list = []
    completion = {
        "velocity_completion": Function(
            "velocity_completion", "The dependent velocities that the independent ones give (eq. 11)",
            "v_D = -C_D^-1 C_I nu (eq. 11)", ["x", "p"], [("vD", "ND", reduced.completion, q)], internal=True)}
    if reduced.M is None or reduced.C is None:   # the tree alone (tree_reduction.tree_sized): no dense solve
        return completion
    return completion | {
        "constraint_matrix": Function(
            "constraint_matrix", "The kept rows C = (A, B) of the velocity constraints (row major, ND x NVEL)",
            "eq. (10)", ["x", "p"], [("C", "ND * NVEL", [e for row in reduced.C for e in row], q)], internal=True),
        "motion_terms": Function(
            "motion_terms", "The constrained system (9)-(10): M, F - tau, C, Cdot v and the configuration rates",
            "eqs. (9), (10), (12) and (14)", ["x", "u", "p"],
            [("M", "NVEL * NVEL", [e for row in reduced.M for e in row], q), ("g", "NVEL", reduced.g, q),
             ("C", "ND * NVEL", [e for row in reduced.C for e in row], q), ("cdv", "ND", reduced.Cdot_v, q),
             ("rates", "NQ", xdot[:n_conf], q)], internal=True),
        "multiplier_map": Function(
            "multiplier_map", "The map T from the kept rows' multipliers to lambda (per row, F0's axes)",
            "lambda = T mu", ["x", "p"], [("T", "NLAMBDA * ND", [e for row in lam_map for e in row], q)],
            internal=True),
    }


def add_state_jacobians(dyn: Dynamics, sy: Symbols) -> None:
    """Exact Jacobians of xdot by forward mode through every definition (one direction per state
    and input component), for on-board linearisation, LQR or an extended Kalman filter."""
    model, scope = dyn.model, dyn.scope
    state_syms = [sy.state[q.name] for q in dyn.states]
    xdot = dyn.functions["rhs"].outputs[0][2]
    A = [[scope.derivative(e, {s_: sp.Integer(1)}, f"jx{k}", through_bound=True, eq=EQ.STATE_JACOBIANS) for e in xdot]
         for k, s_ in enumerate(state_syms)]
    Bm = [[scope.derivative(e, {sy.taus[c]: sp.Integer(1)}, f"ju{k}", through_bound=True, eq=EQ.STATE_JACOBIANS)
           for e in xdot]
          for k, c in enumerate(model.coordinates)]
    nx, nin = len(state_syms), len(model.coordinates)
    dyn.functions["jacobian"] = Function(
        "jacobian", "Exact Jacobians of the state derivative: A = d xdot / d x, B = d xdot / d u (row major)",
        "forward-mode differentiation of eqs. (13)-(16) and (14) through every intermediate",
        ["x", "u", "p"], [("A", "NX * " + "NX", [A[c][r] for r in range(nx) for c in range(nx)], []),
                          ("B", "NX * " + "NIN", [Bm[c][r] for r in range(nx) for c in range(nin)], [])])
    add_step_jacobian_parts(dyn, state_syms)
    add_output_jacobians(dyn, sy, state_syms)


def add_output_jacobians(dyn: Dynamics, sy: Symbols, state_syms: list) -> None:
    """Exact Jacobians of what an FMU outputs besides the state derivative: the named outputs and
    the energy by the state, the multipliers (eq. 9) by the state and the inputs, by forward mode
    through the same definitions as <prefix>_jacobian (its directions' derivatives are shared).
    Row major. The FMU's fmi2GetDirectionalDerivative is built on them and on A and B."""
    model, scope = dyn.model, dyn.scope
    nx = len(state_syms)

    def by_state(exprs):
        J = [[scope.derivative(e, {s_: sp.Integer(1)}, f"jx{k}", through_bound=True, eq=EQ.STATE_JACOBIANS)
              for e in exprs] for k, s_ in enumerate(state_syms)]
        return [J[c][r] for r in range(len(exprs)) for c in range(nx)]
    y = dyn.functions["outputs"].outputs[0][2]
    energy = dyn.functions["energy"].outputs[0][2]
    lam = dict((arg, exprs) for arg, _, exprs, _ in dyn.functions["dynamics"].outputs)["lambda"]
    lam_u = [[scope.derivative(e, {sy.taus[c]: sp.Integer(1)}, f"ju{k}", through_bound=True, eq=EQ.STATE_JACOBIANS)
              for e in lam] for k, c in enumerate(model.coordinates)]
    dyn.functions["output_jacobian"] = Function(
        "output_jacobian", "Exact Jacobians of the named outputs, the energy and the Lagrange multipliers: "
                           "d y / d x, d energy / d x, d lambda / d x and d lambda / d u (row major)",
        "forward-mode differentiation of the outputs, the energy and lambda from (9)", ["x", "u", "p"],
        [("Y_x", "NY * NX", by_state(y), []), ("E_x", "3 * NX", by_state(energy), []),
         ("L_x", "NLAMBDA * NX", by_state(lam), []),
         ("L_u", "NLAMBDA * NIN", [lam_u[c][r] for r in range(len(lam)) for c in range(len(model.coordinates))], [])])


def add_step_jacobian_parts(dyn: Dynamics, state_syms: list) -> None:
    """What the derivative of one step of a fixed-step stepper needs besides d xdot / d (x, u)
    (the template's <prefix>_rk4_step_jacobian and <prefix>_abm_step_jacobian): the derivative of
    the completion v_D(q, nu) of eq. (11), which each stage and the projection apply, and of the
    contact heights, whose kernel the projection's Newton iteration moves the state onto. Both by
    forward mode, with respect to every state entry (row major). Not emitted where the heights'
    Jacobian is central differences (a model too large for it derived): there the steps have none."""
    scope = dyn.scope
    completion = dyn.functions.get("velocity_completion")
    hjac = dyn.functions.get("holonomic_jacobian")
    if hjac is None or hjac.by_differences:
        return
    parts = {}
    if completion is not None:
        vD = completion.outputs[0][2]
        J = [[scope.derivative(e, {s_: sp.Integer(1)}, f"jc{k}", through_bound=True, eq=EQ.STATE_JACOBIANS)
              for e in vD] for k, s_ in enumerate(state_syms)]
        parts["completion_jacobian"] = Function(
            "completion_jacobian", "The derivative of the dependent velocities v_D(q, nu) by the state (row major, ND x NX)",
            "d/dx of eq. (11), forward mode", ["x", "p"],
            [("Jc", "ND * NX", [J[c][r] for r in range(len(vD)) for c in range(len(state_syms))], [])], internal=True)
    heights = dyn.functions["residuals"].outputs[0][2]
    if heights:
        J = [[scope.derivative(e, {s_: sp.Integer(1)}, f"jh{k}", through_bound=True, eq=EQ.STATE_JACOBIANS)
              for e in heights] for k, s_ in enumerate(state_syms)]
        parts["height_jacobian"] = Function(
            "height_jacobian", "The derivative of the contact heights by the state (row major, NHOL x NX)",
            "d/dx of the holonomic constraints, forward mode", ["x", "p"],
            [("Jh", "NHOL * NX", [J[c][r] for r in range(len(heights)) for c in range(len(state_syms))], [])],
            internal=True)
    dyn.functions.update(parts)


def fold_default_parameters(dyn: Dynamics) -> None:
    """Bake the default values in (firmware that never changes them). The values that cancel terms
    (0, 1, -1) are substituted here, so those terms vanish and constants propagate forwards; every
    other value stays a symbol through hoisting and CSE, and emit.render prints each workspace entry
    as its literal. Substituting all values distributed each number over the sums it multiplies
    (bicycle rhs 895 operations against 877)."""
    scope = dyn.scope
    values = {p.symbol: sp.Integer(int(p.default)) for p in dyn.model.parameters
              if float(p.default) in (0.0, 1.0, -1.0)}
    for s_ in list(scope.defs):      # definition order: constants propagate forwards
        e = scope.defs[s_].xreplace(values)
        scope.defs[s_] = e
        if e.is_Number and s_ not in scope.opaque:
            values[s_] = e
    scope.checks = [(c.xreplace(values), st) for c, st in scope.checks]
    scope.global_checks = [c.xreplace(values) for c in scope.global_checks]
    scope.guarded = [(c.xreplace(values), g) for c, g in scope.guarded]
    for f in dyn.functions.values():
        f.outputs = [(arg, size, [sp.sympify(e).xreplace(values) for e in exprs], qs)
                     for arg, size, exprs, qs in f.outputs]
    dyn.folded = True


def hoist_parameter_expressions(dyn: Dynamics) -> None:
    """Every parameter-only subexpression gets a definition of its own (hoisted into <prefix>_prepare)."""
    everything = [e for f in dyn.functions.values() for _, _, exprs, _ in f.outputs for e in exprs]
    rewritten = iter(dyn.scope.hoist_constants(dyn.model.parameter_symbols, everything, EQ.PARAMETERS))
    for f in dyn.functions.values():
        f.outputs = [(arg, size, [next(rewritten) for _ in exprs], qs) for arg, size, exprs, qs in f.outputs]


def _lambda_doc(model, kin, label: str) -> tuple:
    """(unit, description) of the multiplier of one row."""
    contact, direction = label.rsplit("_", 1)
    if kin.kind == "loop":
        lp = next(lp for lp in model.loops if lp.name == contact)
        a, b = model.bodies[lp.body].name, model.bodies[lp.other].name
    if kin.kind == "coupling":
        return "", (f"multiplier of the coupling '{contact}': the joints receive d phi / d r times it "
                    "(a torque per unit of phi on a revolute joint)")
    if kin.kind == "loop" and direction in ("x", "y", "z"):
        return "N", f"force of '{b}' on '{a}' at the loop '{contact}', along the {direction} axis of F0"
    if kin.kind == "loop":
        return "N m", (f"moment of '{b}' on '{a}' at the hinge '{contact}' about u x w{direction[1]} ({a}'s axis "
                       f"times {b}'s normal w{direction[1]}, in F0)")
    if direction in ("x", "y", "z"):
        return "N", f"ground force on '{contact}' along the {direction} axis of F0"
    return "N", f"{direction} ground force on '{contact}'"


def _holonomic_quantities(kin) -> list:
    if kin.kind == "coupling":
        return [Quantity(f"phi_{kin.name}", "", f"residual of the coupling '{kin.name}' (phi = 0)")]
    if kin.kind == "loop":
        return [Quantity(f"gap_{kin.name}_{a}", "m", f"gap of the loop '{kin.name}' along the {a} axis of F0")
                for a in "xyz"] + \
               [Quantity(f"psi_{kin.name}_{k}", "", f"the hinge axis of '{kin.name}' along the other body's normal w{k}")
                for k in range(1, len(kin.holonomic) - 2)]
    return [Quantity(f"height_{kin.name}", "m", f"height of the contact point of '{kin.name}' above the ground")]


def _velocity_row_quantity(kin, label) -> Quantity:
    if kin.kind == "coupling":
        return Quantity(f"cv_{label}", "", f"rate d phi / dt of the coupling '{kin.name}'")
    if kin.kind == "loop":
        return Quantity(f"cv_{label}", "m/s", f"rate of the gap of the loop '{kin.name}'")
    return Quantity(f"cv_{label}", "m/s", "velocity of the contact material point, wheel frame axes")


def _state_quantities(model, indep_names, dep_names=()):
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
    for nm in dep_names:
        i = names.index(nm)
        out.append(Quantity(nm, "m/s" if i < 3 else "rad/s",
                            "dependent velocity: follows from the independent ones through the contacts (eq. 11)"))
    return out
