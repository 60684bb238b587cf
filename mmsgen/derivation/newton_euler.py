"""The Newton-Euler recursions of the paper (§3-§4, §6.1, Appendix A), symbolically.

``forward`` runs from B0 to the tips: poses (1), twists (2), Jacobians (§6.2), the velocity-product
accelerations zeta (5) accumulated into bias accelerations, and the vertical seen in every frame.
``backward`` runs from the tips to B0: composite inertias, bias wrenches and the columns of the
assembled inertia matrix, giving the free dynamics (9):

    [M0+  M0+^T; M0+  m+] (eta0_dot, r_ddot) + (F0+, Q+) = (f0, tau)        (lambda = 0)

Every quantity becomes a named symbol as it is produced (see :mod:`mmsgen.derivation.symbolic`).

Axisymmetric leaf wheels (centre of mass on the joint axis, inertia invariant under rotation about
it) are written in a frame that turns with the parent, not with the spin: the twist is still the
wheel's, the momentum is constant in that frame, and the spin angle vanishes from every
expression (pitfalls note 10).  The inertial wrench is then -ad_{eta_f}^T M eta with eta_f the
frame's own twist, and zeta = 0.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp
from typing import Any

from mmsgen.derivation.contacts.kinematics import is_round
from mmsgen.derivation import spatial as S
from mmsgen.derivation import equations as EQ
from mmsgen.derivation.symbolic import Scope


@dataclass
class BodyState:
    """What the forward recursion knows of body j, in its (kinematic) frame F_j."""
    index: int
    R: Any              # iR_j (fixed part times the joint rotation, a tuple or S.Factors), None for B0
    P: tuple | None     # iP_j
    R0: tuple           # 0R_j: the frame's axes in F0
    twist: tuple        # eta_j = (V_j, Omega_j)
    frame_twist: tuple  # twist of the frame itself (differs from eta_j for spin-free wheels)
    bias_acc: tuple     # acceleration of F_j when eta0_dot = 0 and r_ddot = 0, plus g * up
    jacobian: Any       # 6 rows x N columns: eta_j = J_j v (None where the rows are not explicit)
    up: tuple           # the vertical s_e seen in F_j
    height: sp.Expr     # height of O_j above O_0 along the vertical
    inertia: tuple      # (m, h, I_O) in F_j
    spin_free: bool = False
    origin0: tuple = (0, 0, 0)   # O_j in F0
    rate: sp.Expr = sp.Integer(0)  # rdot_j, the joint's rate
    lift: tuple = (0, 0, 0)  # the upward direction -gravity/g seen in F_j (the vertical, off an incline)


@dataclass
class FreeDynamics:
    """The free dynamics (9): M (N x N, symmetric) and the bias F (N), N = 6 + n."""
    M: list
    F: list
    bodies: list = field(default_factory=list)


def _coordinate_axis(axis):
    """The index k of a coordinate axis +-e_k, or None."""
    a = [sp.simplify(x) for x in axis]
    if sorted(a, key=str) not in (sorted([0, 0, 1], key=str), sorted([0, 0, -1], key=str)):
        return None
    return next(i for i in range(3) if a[i] != 0)


def _axisymmetric_about(model, body, axis) -> int | None:
    """k when ``body`` is unchanged by any turn about the coordinate axis ``axis`` = +-e_k: mass
    centre on it, inertia invariant about it, and every contact on it round about it (a wheel on
    that axle, a sphere on it: contacts.is_round); else None."""
    k = _coordinate_axis(axis)
    if k is None:
        return None
    others = [i for i in range(3) if i != k]
    I = body.inertia
    if any(sp.simplify(body.com[i]) != 0 for i in others) or any(sp.simplify(I[k][i]) != 0 for i in others):
        return None
    if sp.simplify(I[others[0]][others[1]]) != 0 or sp.simplify(I[others[0]][others[0]] - I[others[1]][others[1]]) != 0:
        return None
    if not all(is_round(c, axis) for c in model.contacts if c.body == body.index):
        return None                     # a skate or a point on it turns with it
    return k


def root_spin_axis(model):
    """The axis k (0, 1, 2) about which B0 may be written in a non-spinning frame, or None: B0 alone
    (no children), symmetric about the axle of its wheels. Its frame then turns with Omega0 minus
    the spin, and the spin angle never enters (a rolling disc, a coin). A lone disc's spinning
    frame would make steady rolling unsteady in the state."""
    if model.children(0) or not model.contacts or model.loops:
        return None
    axes = {tuple(sp.simplify(x) for x in c.data["axis"]) for c in model.contacts if "axis" in c.data}
    if len(axes) != 1:
        return None
    return _axisymmetric_about(model, model.bodies[0], next(iter(axes)))


def is_axisymmetric_leaf(model, body) -> bool:
    """True when B_j may be written in a non-spinning frame: a leaf on a revolute joint (with no
    spring: the angle would matter), symmetric about the joint's coordinate axis."""
    if body.joint is None or body.joint.type != "revolute" or model.children(body.index):
        return False
    if any(body.index in (lp.body, lp.other) for lp in model.loops):   # a loop's point turns with it
        return False
    if body.joint.stiffness != 0:
        return False
    return _axisymmetric_about(model, body, body.joint.axis) is not None


@dataclass
class BaseFrame:
    """The reference body B0 seen from the ground (paper §3): its quaternion eR0 and position, the
    vertical seen in F0 (sigma = eR0^T s_e, the forward recursion's input), the height of O0, and
    on an incline the direction -gravity/g seen in F0 (``lift0``) with the forward axis (``phi``)."""
    q: list
    pos: list
    Re0: tuple
    sigma: tuple
    height0: sp.Expr
    incline: object = 0
    phi: tuple | None = None
    lift0: tuple | None = None


def ground_axis_in_F0(scope: Scope, Re0, axis_e, name, eq=EQ.ORIENTATION) -> tuple:
    """eR0^T axis_e as three symbols defined from the quaternion (their rates follow from Omega0)."""
    out = []
    for k, ax in enumerate("xyz"):
        out.append(scope.define(f"{name}_{ax}", sp.expand(sum(Re0[i][k] * axis_e[i] for i in range(3))), eq))
    return tuple(out)


def base_frame(scope: Scope, model, q: list, pos: list) -> BaseFrame:
    """The orientation of B0 from its quaternion, with the state's validity (|q|^2 in (1/4, 4))
    checked by every emitted function."""
    Re0 = S.quat_to_R(q)
    up_e = tuple(model.ground.up)
    sigma = ground_axis_in_F0(scope, Re0, up_e, "up0")
    height0 = scope.let("height0", S.dot(up_e, pos), EQ.ORIENTATION)
    qn2 = scope.let("quat_n2", sum(c * c for c in q), EQ.ORIENTATION)
    scope.require_positive(qn2 - sp.Rational(1, 4), "MMS_ERR_STATE", everywhere=True)
    scope.require_positive(4 - qn2, "MMS_ERR_STATE", everywhere=True)
    base = BaseFrame(q, pos, Re0, sigma, height0)
    incline = model.ground.incline
    if incline != 0:      # gravity leans towards the ground's forward axis: its F0 image phi joins sigma
        base.incline = incline
        base.phi = ground_axis_in_F0(scope, Re0, tuple(model.ground.forward), "fwd0", EQ.INCLINE)
        ca, sa = scope.let("incline_c", sp.cos(incline), EQ.INCLINE), scope.let("incline_s", sp.sin(incline), EQ.INCLINE)
        base.lift0 = tuple(scope.lets("lift0", [ca * sigma[k] - sa * base.phi[k] for k in range(3)], "xyz", EQ.INCLINE))
    return base


def free_dynamics(scope: Scope, model, base: BaseFrame, coords: dict, v: list, spin_free: bool = True,
                  jacobians: bool = True) -> FreeDynamics:
    """The free dynamics (9): the forward recursion from B0 to the tips, then the backward one (the
    assembled M only with the Jacobians: the tree's reduction needs neither)."""
    states = forward(scope, model, coords, v, base.sigma, spin_free=spin_free, lift0=base.lift0, jacobians=jacobians)
    if not jacobians:
        return FreeDynamics([], [], states)
    return backward(scope, model, states)


def forward(scope: Scope, model, q: dict, v: list, up0: tuple, spin_free: bool = True,
            lift0: tuple | None = None, jacobians: bool = True) -> list[BodyState]:
    """Forward recursion from B0 (eqs. 1, 2, 4, 5 and the Jacobians of §6.2).

    ``q`` maps joint coordinates to symbols, ``v`` is the full velocity (eta0, rdot) as symbols,
    ``up0`` the vertical seen in F0.  The bias acceleration kappa_j is the
    velocity-product part alone. Gravity, an upward acceleration of the base (g up0, or g lift0 on
    an incline, lift0 being -gravity/g seen in F0), is seen in every frame as ``lift`` and applied
    to the composite bodies by :func:`backward`.
    """
    N = model.n_velocities
    zero = sp.Integer(0)
    I3 = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    b0 = model.bodies[0]
    twist0 = (tuple(v[0:3]), tuple(v[3:6]))
    J0 = [[sp.Integer(1 if r == c else 0) for c in range(N)] for r in range(6)] if jacobians else None
    # gravity is an upward acceleration g * up of the base (Featherstone), the f_ext,j of eq. (6):
    # being the same for the whole tree, it acts on composite bodies (backward), not body by body
    acc0 = ((zero,) * 3, (zero,) * 3)
    k0 = root_spin_axis(model) if spin_free else None
    frame0 = twist0
    if k0 is not None:        # B0's frame does not spin about its axle: Omega0 minus its spin
        frame0 = (twist0[0], tuple(zero if i == k0 else w for i, w in enumerate(twist0[1])))
    states = [BodyState(0, None, None, I3, twist0, frame0, acc0, J0, tuple(up0), zero,
                        _inertia(scope, 0, b0), k0 is not None, lift=tuple(up0 if lift0 is None else lift0))]
    for body in model.bodies[1:]:
        j, par = body.index, states[body.parent]
        joint = body.joint
        col = 6 + j - 1
        rdot = v[col]
        a = tuple(joint.axis)
        prismatic = joint.type == "prismatic"
        sf = spin_free and is_axisymmetric_leaf(model, body)
        P = tuple(joint.origin)
        R: Any
        if sf:
            R = tuple(tuple(row) for row in joint.rotation)
        elif prismatic:        # iR_j = R0, iP_j(r) = P0 + r R0 a: the child slides along a
            R = tuple(tuple(row) for row in joint.rotation)
            P = scope.lets(f"b{j}_P", S.add(P, S.scale(q[joint.coordinate], S.matvec(R, a))), "xyz",
                           EQ.JOINT_TRANSLATIONS)
        else:
            r = q[joint.coordinate]
            cr, sr = scope.let(f"c{j}", sp.cos(r), EQ.JOINT_ROTATIONS), scope.let(f"s{j}", sp.sin(r), EQ.JOINT_ROTATIONS)
            R = S.Factors(tuple(tuple(row) for row in joint.rotation), S.axis_rotation(a, cr, sr))
        Rm = R.matrix() if isinstance(R, S.Factors) else R    # R: a tuple, or S.Factors of a joint's turn
        R0 = tuple(scope.lets(f"b{j}_R0{i}", row, eq=EQ.FRAME_ORIENTATIONS) for i, row in enumerate(S.matmul(par.R0, Rm)))
        # eq. (2): eta_j = Ad eta_i + rdot_j A_j
        Vp, Wp = S.twist_to_child(R, P, par.twist)
        Vp, Wp = scope.lets(f"b{j}_Vp", Vp, "xyz", EQ.TWISTS), scope.lets(f"b{j}_Wp", Wp, "xyz", EQ.TWISTS)
        if prismatic:          # eq. (2) with A_j = (a, 0)
            twist = (scope.lets(f"b{j}_V", S.add(Vp, S.scale(rdot, a)), "xyz", EQ.TWISTS), Wp)
        else:                  # A_j = (0, a)
            twist = (Vp, scope.lets(f"b{j}_W", S.add(Wp, S.scale(rdot, a)), "xyz", EQ.TWISTS))
        frame_twist = (Vp, Wp) if sf else twist
        # eqs. (4)-(5): bias acceleration kappa_j = Ad kappa_i + zeta_j, zeta_j = ad_eta(A_j) rdot
        kv, kw = S.twist_to_child(R, P, par.bias_acc)
        if prismatic:
            kv = S.add(kv, S.scale(rdot, S.cross(Wp, a)))
        elif not sf:
            zv, zw = S.twist_cross_axis((Vp, Wp), a)
            kv, kw = S.add(kv, S.scale(rdot, zv)), S.add(kw, S.scale(rdot, zw))
        bias_acc = (scope.lets(f"b{j}_kv", kv, "xyz", EQ.BIAS_ACCELERATIONS),
                    scope.lets(f"b{j}_kw", kw, "xyz", EQ.BIAS_ACCELERATIONS))
        # Jacobian: J_j = Ad J_i + A_j e_j^T (6 (6 + n) entries a body: only where rows are explicit)
        J: Any = [[zero] * N for _ in range(6)] if jacobians else None
        for c in range(N if jacobians else 0):
            colv = (tuple(par.jacobian[r][c] for r in range(3)), tuple(par.jacobian[r][c] for r in range(3, 6)))
            if all(e == 0 for e in colv[0] + colv[1]):
                jv, jw = (zero,) * 3, (zero,) * 3
            else:
                jv, jw = S.twist_to_child(R, P, colv)
            if c == col and prismatic:
                jv = S.add(jv, a)
            elif c == col:
                jw = S.add(jw, a)
            for r in range(3):
                J[r][c] = scope.let(f"b{j}_J{r}_{c}", jv[r], EQ.JACOBIANS)
                J[r + 3][c] = scope.let(f"b{j}_J{r + 3}_{c}", jw[r], EQ.JACOBIANS)
        up = scope.lets(f"b{j}_up", S.rot_t(R, par.up), "xyz", EQ.FRAMES)
        height = scope.let(f"b{j}_z", par.height + S.dot(par.up, P), EQ.FRAMES)
        origin0 = scope.lets(f"b{j}_O0", S.add(par.origin0, S.matvec(par.R0, P)), "xyz", EQ.FRAMES)
        lift = up if lift0 is None else scope.lets(f"b{j}_lift", S.rot_t(R, par.lift), "xyz", EQ.LIFT)
        states.append(BodyState(j, R, P, R0, twist, frame_twist, bias_acc, J, up, height,
                                _inertia(scope, j, body), sf, origin0, rdot, lift))
    return states


def motion_rates(states) -> dict:
    """Rates along the motion, with the velocities held, of what the forward recursion named:
    the twist of each frame changes by its bias acceleration (kappa_j = Jdot_j v, eqs. 4-5, in the
    frame's own axes, as the twist is), and the vertical seen in a frame by up_j x Omega_j (it is
    fixed in the ground). Seeds for the time derivative of C v (eq. 12): it then reuses kappa
    instead of differentiating every rotation again. B0's twist is the velocity itself (held)."""
    rates = {}
    for st in states[1:]:      # the frame's and the body's twist change alike (rdot is held)
        pairs = list(zip(st.twist[0] + st.frame_twist[0], st.bias_acc[0] * 2))
        pairs += list(zip(st.twist[1] + st.frame_twist[1], st.bias_acc[1] * 2))
        pairs += list(zip(st.up, S.cross(st.up, st.frame_twist[1])))
        for sym, rate in pairs:
            if isinstance(sym, sp.Symbol) and sym not in rates:
                rates[sym] = rate
    return rates


def configuration_rates(states, sigma, coords: dict, v: list, Omega0) -> dict:
    """The rate of every configuration symbol along the motion, with the velocities held: each joint
    coordinate moves with its rate, the vertical seen in F0 with sigma x Omega0, and what the
    forward recursion named with :func:`motion_rates`. The seeds of Cdot v (eq. 12)."""
    seeds = {c: v[6 + k] for k, c in enumerate(coords.values())}
    for k, rate in enumerate(S.cross(sigma, Omega0)):
        seeds[sigma[k]] = rate
    for s_, rate in motion_rates(states).items():      # kappa_j and the verticals' rates, reused
        seeds.setdefault(s_, rate)
    return seeds


def _inertia(scope, j, body):
    m, h, I = S.inertia_at_origin(body.mass, body.com, body.inertia)
    return (m, scope.lets(f"b{j}_h", h, "xyz", EQ.INERTIAS), _symmetric(scope, f"b{j}_I", I, EQ.INERTIAS))


def _symmetric(scope, name, I, eq):
    """A symmetric 3x3 matrix as six symbols, I_rc = I_cr: the entries below the diagonal are those
    above it, not the same value computed again in another order."""
    upper = {(r, c): scope.let(f"{name}{r}{c}", I[r][c], eq) for r in range(3) for c in range(r, 3)}
    return tuple(tuple(upper[min(r, c), max(r, c)] for c in range(3)) for r in range(3))


def _rotor_split(scope, model, states):
    """The inertias the body wrenches are computed with, and the rotors.

    A rotor is an axisymmetric leaf written in a non-spinning frame (a wheel on its axle): its frame
    is fixed to the parent, its twist is eta_f + rdot A with eta_f = Ad eta_i, and its bias
    acceleration is Ad kappa_i. Its wrench M kappa - ad_{eta_f}^T M (eta_f + rdot A) (eq. 8) is
    then that of a body rigidly fixed to the parent, plus the spin's share -rdot ad_{eta_f}^T M A.
    The first part is the parent's, with the rotor's inertia Ad^T M Ad (constant: the frame does not
    turn) added to the parent's: the two wrenches are summed anyway (Appendix A). Returns the
    inertia per body (the parent's own plus its rotors') and the set of rotor indices."""
    carried = [st.inertia for st in states]
    rotors = set()
    for st in states[1:]:
        if not st.spin_free:
            continue
        i = model.bodies[st.index].parent
        moved = S.inertia_to_parent(st.R, st.P, st.inertia)
        m, h, I = S.inertia_add(carried[i], moved)
        carried[i] = (m, scope.lets(f"b{i}_{st.index}_h", h, "xyz", EQ.ROTOR_INERTIAS),
                      _symmetric(scope, f"b{i}_{st.index}_I", I, EQ.ROTOR_INERTIAS))
        rotors.add(st.index)
    return carried, rotors


def _rotor_wrench(scope, body, st):
    """The spin's share of a rotor's wrench, -rdot ad_{eta_f}^T M A with A = (0, a): M A = (a x h,
    I a) = (0, I_a a) for a mass centre on the axle, so the share is the gyroscopic torque
    (0, rdot Omega_f x I a) alone. Its axial component is zero, and so is the axial component of
    the inertial wrench of the rigid part: the joint force is a^T M kappa alone (see backward)."""
    Ia = S.matvec(st.inertia[2], tuple(body.joint.axis))
    return ((sp.Integer(0),) * 3, scope.lets(f"b{st.index}_fw", S.scale(st.rate, S.cross(st.frame_twist[1], Ia)), "xyz",
                                            EQ.BODY_WRENCHES))


def joint_component(joint, wrench):
    """A_j^T f: the moment about the axis of a revolute joint, the force along a prismatic one."""
    return S.dot(tuple(joint.axis), wrench[0] if joint.type == "prismatic" else wrench[1])


def backward(scope: Scope, model, states: list[BodyState]) -> FreeDynamics:
    """Backward recursion (eq. 6, Appendix A): composite inertias, bias wrenches, M and F of (9)."""
    N = model.n_velocities
    n = len(states)
    comp = [st.inertia for st in states]
    carried, rotors = _rotor_split(scope, model, states)
    wrench = []
    for st in states:
        if st.index in rotors:      # only the spin's share: the rest moves with the parent
            wrench.append(_rotor_wrench(scope, model.bodies[st.index], st))
            continue
        # M_j kappa_j + f_in,j, with the rotors it carries (f_ext,j, the weight, acts on the subtrees)
        if st.frame_twist is st.twist:
            w = S.body_wrench(carried[st.index], st.twist, st.bias_acc)
        else:                       # a lone wheel in a non-spinning frame (root_spin_axis)
            fin = S.bias_wrench_inertial(carried[st.index], st.frame_twist, st.twist)
            fa = S.inertia_times_twist(carried[st.index], st.bias_acc)
            w = (S.add(fin[0], fa[0]), S.add(fin[1], fa[1]))
        wrench.append((scope.lets(f"b{st.index}_fv", w[0], "xyz", EQ.BODY_WRENCHES),
                       scope.lets(f"b{st.index}_fw", w[1], "xyz", EQ.BODY_WRENCHES)))
    M = [[sp.Integer(0)] * N for _ in range(N)]
    F = [sp.Integer(0)] * N
    for j in range(n - 1, 0, -1):
        st, body = states[j], model.bodies[j]
        i = body.parent
        col = 6 + j - 1
        a = tuple(body.joint.axis)
        m, h, I = comp[j]
        # Q+_j: the bias wrench of the subtree projected on the joint's motion A_j (a rotor's own:
        # its axial inertia times the axial bias acceleration, see _rotor_wrench)
        qj = wrench[j] if j not in rotors else S.inertia_times_twist(st.inertia, st.bias_acc)
        # and the weight of the subtree: its composite inertia times the upward acceleration
        weight = S.inertia_times_twist(comp[j], (st.lift, (0, 0, 0)))
        F[col] = scope.let(f"Q{j}", joint_component(body.joint, qj) + model.gravity * joint_component(body.joint, weight),
                           EQ.COMPOSITE_WRENCHES)
        # column of M for joint j: the subtree's wrench for a unit joint acceleration, carried up
        if body.joint.type == "prismatic":    # M+ (a, 0) = (m a, h x a)
            w = (S.scale(m, a), S.cross(h, a))
        else:                                 # M+ (0, a) = (a x h, I a)
            w = (S.cross(a, h), S.matvec(I, a))
        M[col][col] = scope.let(f"M{col}_{col}", joint_component(body.joint, w), EQ.INERTIA_COLUMNS)
        k = j
        while k != 0:
            stk = states[k]
            w = S.wrench_to_parent(stk.R, stk.P, w)
            w = (scope.lets(f"w{j}_{model.bodies[k].parent}v", w[0], "xyz", EQ.INERTIA_COLUMNS),
                 scope.lets(f"w{j}_{model.bodies[k].parent}w", w[1], "xyz", EQ.INERTIA_COLUMNS))
            k = model.bodies[k].parent
            if k != 0:
                ck = 6 + k - 1
                M[ck][col] = M[col][ck] = scope.let(f"M{ck}_{col}", joint_component(model.bodies[k].joint, w),
                                                    EQ.INERTIA_COLUMNS)
        for r in range(6):
            M[r][col] = M[col][r] = (w[0] + w[1])[r]
        # accumulate into the parent: composite inertia and bias wrench
        ci = S.inertia_to_parent(st.R, st.P, comp[j])
        ci = S.inertia_add(comp[i], ci)
        comp[i] = (ci[0], scope.lets(f"c{i}_{j}_h", ci[1], "xyz", EQ.COMPOSITE_INERTIAS),
                   _symmetric(scope, f"c{i}_{j}_I", ci[2], EQ.COMPOSITE_INERTIAS))
        wp = S.wrench_to_parent(st.R, st.P, wrench[j])
        wrench[i] = (scope.lets(f"c{i}_{j}_fv", S.add(wrench[i][0], wp[0]), "xyz", EQ.COMPOSITE_WRENCHES),
                     scope.lets(f"c{i}_{j}_fw", S.add(wrench[i][1], wp[1]), "xyz", EQ.COMPOSITE_WRENCHES))
    m, h, I = comp[0]
    hh = S.hat(h)
    for r in range(3):
        for c in range(3):
            M[r][c] = m if r == c else sp.Integer(0)
            M[r][c + 3] = -hh[r][c]
            M[r + 3][c] = hh[r][c]
            M[r + 3][c + 3] = I[r][c]
    weight = S.inertia_times_twist(comp[0], (S.scale(model.gravity, states[0].lift), (0, 0, 0)))
    for r in range(6):
        F[r] = (wrench[0][0] + wrench[0][1])[r] + (weight[0] + weight[1])[r]
    return FreeDynamics(M, F, states)


def passive_torques(model, coords: dict, rates: list) -> list:
    """Torque of each joint's spring and damper on its child: -k (r - r0) - c rdot."""
    return [-b.joint.stiffness * (coords[b.joint.coordinate] - b.joint.rest) - b.joint.damping * rd
            for b, rd in zip(model.bodies[1:], rates)]


def spring_energy(model, coords: dict):
    """Potential energy of the joint springs: sum 1/2 k (r - r0)^2."""
    return sum((b.joint.stiffness * (coords[b.joint.coordinate] - b.joint.rest) ** 2 / 2 for b in model.bodies[1:]),
               sp.Integer(0))


def energy(scope: Scope, model, states, g, height0, incline=None, coords=None):
    """Kinetic and potential energy: sum 1/2 eta^T M eta and sum m g (height of G_j); on an incline
    (``incline`` = (alpha, forward position of O0, forward axis seen in F0)) the potential is
    m g (cos(alpha) height - sin(alpha) forward position) of each G_j."""
    T = sum((S.kinetic_energy(st.inertia, st.twist) for st in states), sp.Integer(0))
    V = sum((g * (st.inertia[0] * (height0 + st.height) + S.dot(st.inertia[1], st.up)) for st in states),
            sp.Integer(0))
    if incline is not None:
        alpha, fwd0, fwd_axis0 = incline
        # forward position of G_j: that of O0, plus (origin_j + R0_j c_j) along the forward axis
        Vf = sum((st.inertia[0] * (fwd0 + S.dot(fwd_axis0, st.origin0))
                  + S.dot(fwd_axis0, S.matvec(st.R0, st.inertia[1])) for st in states), sp.Integer(0))
        V = sp.cos(alpha) * V - sp.sin(alpha) * g * Vf
    if coords is not None:
        V = V + spring_energy(model, coords)
    return scope.let("T", T, EQ.ENERGY), scope.let("V", V, EQ.ENERGY)
