"""The reduction of §5 by recursions over the tree: eqs. (11)-(16) and the multipliers of (9) with
no body Jacobian, no dense C_D and no assembled M, in operations linear in the number of bodies
for a fixed number k of degrees of freedom, and O(n k + k^3) in general (H^T M H by passes over
the tree from PASSES_FROM degrees of freedom on).

Every contact row is linear in one body's twist: C_r v = g_r . eta_b, g_r the unit force at the
contact point along the row's direction, a wrench in F_b (mmsgen.derivation.contacts.point_support). With
eta_j = Ad_j eta_i + A_j rdot_j (eq. 2), a row on eta_j reads (Ad_j^T g) . eta_i + (A_j^T g) rdot_j:
its wrench moves to the parent as a force does, and the joint's rate only sees A_j^T g. So:

  tip to root   the rows of each subtree, each a wrench on the subtree root's twist plus
                coefficients h on the independent velocities nu and its acceleration bias
                beta = (Cdot v)_r: a dependent joint rate is solved from one of them (the pivot,
                chosen at the generic configuration), the others lose it, all move to the parent;
                an independent rate joins h. At B0 the rows left solve its dependent components
                (a small LU).                                                      (eq. 11)
  root to tip   the twist of every body per unit nu_a (the columns of H, seen body by body) and
                its acceleration at nu_dot = 0 (Hdot nu, eq. 12), from the solved rates.
  projection    H^T M H = sum_j T_j^T M_j T_j, H^T (M Hdot nu + F - tau) = sum_j T_j^T f_j - H^T tau,
                with f_j body j's wrench at that acceleration, weight included (eqs. 13-16);
                for many degrees of freedom H^T M H column by column instead, as H^T of the
                generalised force of the wrenches M_j T_j^b: the transposed elimination below
                and one more pass, O(n) a column (reduced_inertia_by_passes).
  multipliers   C_D^T mu = (M a + F - tau)_D by the transposed elimination: the residual of each
                dependent joint against the constraint wrenches of its subtree, tip to root, then
                each pivot row's multiplier from those of the rows it modified, root to tip.

The same pivot order as a dense LU of C_D in the order tips first; each pivot is tested at run time
against its row (TOL_CHART2, a relative test), and below it the dynamics leave this chart for the
constrained system (9)-(10) as the dense reduction does (mmsgen.derivation.reduction).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from typing import Any

from mmsgen.derivation import equations as EQ
from mmsgen.derivation import spatial as S
from mmsgen.derivation.newton_euler import joint_component
from mmsgen.derivation.reduction import choose_pivots, ldlt_solve, lu_factor, lu_solve, lu_solve_transpose
from mmsgen.derivation.symbolic import Scope
from mmsgen.core.tolerances import TOL_CHART2

# degrees of freedom: from here, H^T M H by passes over the tree. The emitted rhs by the sums
# against the passes: a mobile manipulator (models/families.py, k = n + 3) 1,345 / 1,312 ops at
# k = 5, 4,083 / 3,916 at 9, 13,468 / 10,927 at 15; three snake modules (k = 2, rows on every body)
# 2,292 / 2,445. Where they cross depends on the tree's shape; 16 keeps every shipped model and the
# bench's trailers and snakes on the sums, whose C is measured (choosing by the count, as auto does
# between the dense and the tree reduction, is the better rule, not built)
PASSES_FROM = 16
TREE_ONLY_ABOVE = 64   # velocities: above, no Jacobian, no assembled M, no dense fallback (generation time)
ZERO = sp.Integer(0)
ZERO3 = (ZERO, ZERO, ZERO)


@dataclass
class Row:
    """A kept constraint row as the tip-to-root pass carries it."""
    index: int            # position among the kept rows
    g: tuple              # (force, moment) on the twist of the frame it is at
    h: list               # coefficients on nu
    beta: sp.Expr         # acceleration bias: the row's Cdot v, combined as the row is


@dataclass
class Solved:
    """A dependent joint rate, solved from its pivot row: rdot_j = -inv (gp . eta_i + h . nu)."""
    body: int
    row: int              # the pivot row's kept index
    gp: tuple | None      # the pivot row's wrench on the parent's twist (None until it is known)
    h: list
    beta: sp.Expr
    inv: sp.Expr          # 1 / (A_j^T g) of the pivot row
    updates: list = field(default_factory=list)   # (kept index, l) of the rows it was subtracted from


def tree_sized(model) -> bool:
    """A model reduced by the tree alone: more than TREE_ONLY_ABOVE velocities, every row a contact's.
    Its explicit rows (6 (6 + n) Jacobian entries a body), assembled M and the dense solve of
    (9)-(10) where the chart leaves would take the generation quadratic: they are not derived, and a
    chart test that fails returns MMS_ERR_SINGULAR."""
    return model.n_velocities > TREE_ONLY_ABOVE and not model.couplings and not model.loops


def tree_rows(cons, kept: list) -> list | None:
    """(body, wrench) of every kept row, or None when one is not linear in a single body's twist."""
    out: list[Any] = []
    for k in cons.kin:
        if k.wrenches is None:
            out += [None] * len(k.rows)          # a row not of one body: no plan
        else:
            out += [(k.wrenches[0], w) for w in k.wrenches[1]]
    out = [out[i] for i in kept]
    return None if any(r is None for r in out) else out


def subtree_of(model) -> list[set]:
    """The bodies of each body's subtree (itself included)."""
    sub = [{b.index} for b in model.bodies]
    for b in reversed(model.bodies[1:]):
        sub[b.parent] |= sub[b.index]
    return sub


def tree_pivots(model, part, rows_body: list):
    """The pivots of :func:`pivots_at` at the nominal configuration, else at the generic one."""
    for rows in (part.nominal_rows, part.rows):
        if rows is not None:
            found = pivots_at(model, part, rows, rows_body)
            if found is not None:
                return found
    return None


def pivots_at(model, part, rows, rows_body: list):
    """The pivot of every dependent joint, tips first, and the root block's LU order, by the same
    elimination carried out on the numeric ``rows`` (partial pivoting: the largest coefficient,
    ties to the lowest row). None if a dependent joint has no usable row in
    its subtree there (the tree cannot solve this partition: the dense reduction does)."""
    C = np.array(rows, dtype=float)[part.kept]
    sub = subtree_of(model)
    left = list(range(len(part.kept)))
    scale = max(float(np.abs(C).max()), np.finfo(float).tiny) if C.size else 1.0
    pivots = {}
    for body in reversed(model.bodies[1:]):
        col = 6 + body.index - 1
        if col not in part.dependent:
            continue
        cands = [r for r in left if rows_body[r] in sub[body.index]]
        if not cands:
            return None
        big = max(abs(C[r, col]) for r in cands)
        if not big > 1e-9 * scale:
            return None
        p = min(cands, key=lambda r: (-round(abs(C[r, col]) / big, 9), r))
        pivots[body.index] = p
        left.remove(p)
        for r in cands:
            if r != p and C[r, col] != 0.0:
                C[r] -= C[r, col] / C[p, col] * C[p]
                C[r, col] = 0.0
    root_cols = [c for c in part.dependent if c < 6]
    if len(left) != len(root_cols):
        return None
    if not root_cols:
        return pivots, ([], [])
    block = C[np.ix_(left, root_cols)]
    try:
        order = choose_pivots(block, np.abs(block) > 1e-12 * scale)
    except ValueError:
        return None
    return pivots, order


@dataclass
class TreeReduced:
    nu_dot: list
    dependent_acc: list
    multipliers: list
    completion: list
    inertia: list        # H^T M H of (15)
    force: list          # the reduced forcing of (16): inertia nu_dot = -force


def _add_axis(joint, vec6, s):
    """vec6 + A_j s: along the axis of a prismatic joint's force part, a revolute one's moment part."""
    a = tuple(joint.axis)
    if joint.type == "prismatic":
        return (S.add(vec6[0], S.scale(s, a)), vec6[1])
    return (vec6[0], S.add(vec6[1], S.scale(s, a)))


def _pair(w, t) -> sp.Expr:
    """w . t of a wrench and a twist."""
    return S.dot(w[0], t[0]) + S.dot(w[1], t[1])


def _lets6(scope, name, v, eq):
    return (scope.lets(f"{name}v", v[0], "xyz", eq), scope.lets(f"{name}w", v[1], "xyz", eq))


def eliminate(scope: Scope, model, states, rows_body, wrenches, cdv, part, pivots, nind: int):
    """Tip to root: each dependent joint rate solved from its pivot row (eq. 11 by the tree).
    Returns the solved joints and the rows left at B0."""
    ind = {c: a for a, c in enumerate(part.independent)}
    pending: list[list] = [[] for _ in model.bodies]
    for r, (b, w) in enumerate(zip(rows_body, wrenches)):
        pending[b].append(Row(r, w, [ZERO] * nind, cdv[r]))
    solved = {}
    for body in reversed(model.bodies[1:]):
        j, st, joint = body.index, states[body.index], body.joint
        col = 6 + j - 1
        rows = pending[j]
        coef = {r.index: scope.let(f"t{j}_c{r.index}", joint_component(joint, r.g), EQ.TREE_ROWS) for r in rows}
        if col in ind:
            for r in rows:
                r.h = list(r.h)
                r.h[ind[col]] = r.h[ind[col]] + coef[r.index]
        elif col in part.dependent:
            piv = next(r for r in rows if r.index == pivots[j])
            c = coef[piv.index]
            inv = scope.let(f"t{j}_inv", 1 / c, EQ.TREE_ROWS)
            if not sp.sympify(c).is_number:      # relative: against the row it pivots (both units)
                norm2 = sum((e * e for e in piv.g[0] + piv.g[1] + tuple(piv.h) if e != 0), ZERO)
                scope.guard(c * c - TOL_CHART2 * scope.let(f"t{j}_n2", norm2, EQ.TREE_ROWS), "MMS_ERR_SINGULAR",
                            inv)
            sv = Solved(j, piv.index, None, piv.h, piv.beta, inv)
            rest = []
            for r in rows:
                if r is piv:
                    continue
                if coef[r.index] != 0:
                    l_ = scope.let(f"t{j}_l{r.index}", coef[r.index] * inv, EQ.TREE_ROWS)
                    sv.updates.append((r.index, l_))
                    r.g = _lets6(scope, f"t{j}_g{r.index}",
                                 (S.sub(r.g[0], S.scale(l_, piv.g[0])), S.sub(r.g[1], S.scale(l_, piv.g[1]))),
                                 EQ.TREE_ROWS)
                    r.h = [scope.let(f"t{j}_h{r.index}_{a}", x - l_ * y, EQ.TREE_ROWS) if y != 0 else x
                           for a, (x, y) in enumerate(zip(r.h, piv.h))]
                    r.beta = scope.let(f"t{j}_b{r.index}", r.beta - l_ * piv.beta, EQ.TREE_ROWS)
                rest.append(r)
            sv.gp = _lets6(scope, f"t{j}_gp", S.wrench_to_parent(st.R, st.P, piv.g), EQ.TREE_ROWS)
            solved[j] = sv
            rows = rest
        for r in rows:      # on to the parent's twist
            r.g = _lets6(scope, f"t{j}_m{r.index}", S.wrench_to_parent(st.R, st.P, r.g), EQ.TREE_ROWS)
        pending[body.parent].extend(rows)
    root = sorted(pending[0], key=lambda r: r.index)     # the order pivots_at gives its block
    for r in root:           # B0's independent components join h
        flat = r.g[0] + r.g[1]
        for c, a in ind.items():
            if c < 6 and flat[c] != 0:
                r.h = list(r.h)
                r.h[a] = r.h[a] + flat[c]
    return solved, root


def tree_reduced_dynamics(scope: Scope, model, free, part, v, tau, cdv, gravity, plan,
                          passes: bool | None = None) -> TreeReduced:
    """§5 by the recursions of this module (see its docstring), for the kept rows whose Cdot v is
    ``cdv``. ``plan`` is (rows' bodies, their wrenches, pivots, root LU order) from :func:`plan_for`.
    ``passes``: H^T M H by passes over the tree, O(n k), rather than the sums over the bodies,
    O(n k^2) (default: from PASSES_FROM degrees of freedom on)."""
    rows_body, wrenches, pivots, root_order = plan
    states = free.bodies
    nind = len(part.independent)
    adjoint = nind >= PASSES_FROM if passes is None else passes
    ind = {c: a for a, c in enumerate(part.independent)}
    solved, root = eliminate(scope, model, states, rows_body, wrenches, cdv, part, pivots, nind)
    root_cols = [c for c in part.dependent if c < 6]
    lu = None
    if root_cols:
        block = [[sp.sympify((r.g[0] + r.g[1])[c]) for c in root_cols] for r in root]
        full = [list(r.g[0] + r.g[1]) + list(r.h) for r in root]
        order_rows, order_cols = root_order
        lu = lu_factor(scope, block, order_rows, order_cols, name="tlu", eq=EQ.TREE_ROWS, full_rows=full)

    def root_twist(per_row, unit_col):
        """eta_0 for the rows' constant parts ``per_row`` (the independent component ``unit_col``
        set to 1, or none)."""
        x = lu_solve(scope, lu, [-e for e in per_row], f"tr{unit_col}", EQ.KERNEL) if lu is not None else []
        flat = [ZERO] * 6
        for k, c in enumerate(root_cols):
            flat[c] = x[k]
        if unit_col is not None and unit_col < 6:
            flat[unit_col] = sp.Integer(1)
        return (tuple(flat[:3]), tuple(flat[3:]))

    # root to tip: T_j^a (a column of H, body by body), psi_j (acceleration at nu_dot = 0 from the
    # dependent accelerations alone), and the completion's twists for the state's nu
    nu = [v[c] for c in part.independent]
    T: list[list[Any]] = [[None] * nind for _ in model.bodies]
    rate = [[ZERO] * nind for _ in model.bodies]          # H: rdot_j per unit nu_a
    for a, c in enumerate(part.independent):
        T[0][a] = root_twist([r.h[a] for r in root], c)
    psi: list[Any] = [root_twist([r.beta for r in root], None)]
    psi += [None] * (len(model.bodies) - 1)
    acc = [ZERO] * (len(model.bodies) - 1)                # rddot_j at nu_dot = 0
    comp0 = root_twist([_dotn(r.h, nu) for r in root], None)
    flat = list(comp0[0] + comp0[1])
    for c in part.independent:
        if c < 6:
            flat[c] = v[c]
    comp: list[Any] = [(tuple(flat[:3]), tuple(flat[3:]))] + [None] * (len(model.bodies) - 1)
    comp_rate = {}
    for body in model.bodies[1:]:
        j, st, joint, i = body.index, states[body.index], body.joint, body.parent
        col = 6 + j - 1

        def down(tw, s, name, eq):
            return _lets6(scope, name, _add_axis(joint, S.twist_to_child(st.R, st.P, tw), s), eq)
        sv = solved.get(j)
        for a in range(nind):
            if sv is not None:
                rate[j][a] = scope.let(f"H{j}_{a}", -sv.inv * (_pair(sv.gp, T[i][a]) + sv.h[a]), EQ.KERNEL)
            elif ind.get(col) == a:
                rate[j][a] = sp.Integer(1)
            T[j][a] = down(T[i][a], rate[j][a], f"T{j}_{a}", EQ.KERNEL)
        if sv is not None:
            acc[j - 1] = scope.let(f"rdd{j}", -sv.inv * (_pair(sv.gp, psi[i]) + sv.beta), EQ.HDOT)
            comp_rate[j] = scope.let(f"vc{j}", -sv.inv * (_pair(sv.gp, comp[i]) + _dotn(sv.h, nu)), EQ.KERNEL)
        psi[j] = down(psi[i], acc[j - 1], f"psi{j}", EQ.HDOT)
        comp[j] = down(comp[i], comp_rate.get(j, v[col] if col in ind else ZERO), f"tc{j}", EQ.KERNEL)

    # projection: H^T M H and H^T (F + M Hdot nu - tau), body by body (eqs. 15, 16)
    Mr = [[ZERO] * nind for _ in range(nind)]
    fr = [ZERO] * nind
    wrench0, IT = [], []
    for st in states:
        j = st.index
        I = st.inertia
        lift = S.scale(gravity, st.lift)
        alpha = (S.add(S.add(st.bias_acc[0], psi[j][0]), lift), S.add(st.bias_acc[1], psi[j][1]))
        if st.frame_twist is st.twist:
            w = S.body_wrench(I, st.twist, alpha)
        else:
            fin = S.bias_wrench_inertial(I, st.frame_twist, st.twist)
            fa = S.inertia_times_twist(I, alpha)
            w = (S.add(fin[0], fa[0]), S.add(fin[1], fa[1]))
        w = _lets6(scope, f"f{j}_", w, EQ.BODY_WRENCHES)
        wrench0.append(w)
        ITj = [_lets6(scope, f"MT{j}_{a}_", S.inertia_times_twist(I, T[j][a]), EQ.MH) for a in range(nind)]
        IT.append(ITj)
        # running sums, one named partial sum a body (a sum over the bodies would grow with them)
        col = 6 + j - 1
        for a in range(nind):
            term = _pair(w, T[j][a])
            if j > 0 and tau[col] != 0 and rate[j][a] != 0:
                term = term - rate[j][a] * tau[col]
            fr[a] = scope.let(f"fr{a}_{j}_", fr[a] + term, EQ.PROJECTION)
            if not adjoint:
                for b in range(a, nind):
                    Mr[a][b] = scope.let(f"Mr{a}_{b}_{j}_", Mr[a][b] + _pair(ITj[b], T[j][a]), EQ.PROJECTION)
    if adjoint:
        Mr = reduced_inertia_by_passes(scope, model, states, solved, root, lu, root_cols, part, plan, IT)
    for a in range(nind):
        for b in range(a, nind):
            Mr[a][b] = Mr[b][a] = scope.let(f"Mr{a}_{b}", Mr[a][b], EQ.PROJECTION)
        fr[a] = scope.let(f"fr{a}", fr[a], EQ.PROJECTION)
    nu_dot = ldlt_solve(scope, Mr, [-x for x in fr], "nud", EQ.REDUCED)     # eq. (13)

    # the dependent accelerations, in the state's order
    dep_acc = []
    for c in part.dependent:
        if c < 6:
            base = (psi[0][0] + psi[0][1])[c]
            per = [(T[0][a][0] + T[0][a][1])[c] for a in range(nind)]
        else:
            j = c - 5
            base, per = acc[j - 1], rate[j]
        dep_acc.append(scope.let(f"aD{c}", base + sum((p * x for p, x in zip(per, nu_dot) if p != 0), ZERO),
                                 EQ.DEPENDENT_ACCELERATIONS))
    completion = []
    for c in part.dependent:
        completion.append(scope.let(f"vD{c}", (comp[0][0] + comp[0][1])[c] if c < 6 else comp_rate[c - 5],
                                    EQ.KERNEL))

    # multipliers: the residual (M a + F - tau) of each dependent velocity against the constraint
    # wrenches, by the transposed elimination (eq. 9)
    resw = [_lets6(scope, f"fa{st.index}_", (S.add(wrench0[st.index][0], _sum_scaled([x[0] for x in IT[st.index]], nu_dot)),
                                             S.add(wrench0[st.index][1], _sum_scaled([x[1] for x in IT[st.index]], nu_dot))),
                   EQ.MULTIPLIERS) for st in states]
    mu = transposed_elimination(scope, model, states, solved, root, lu, root_cols, len(part.kept), resw, tau, "",
                                EQ.MULTIPLIERS)
    multipliers = [scope.let(f"lambda{k + 1}", x, EQ.MULTIPLIERS) for k, x in enumerate(mu)]
    return TreeReduced(nu_dot, dep_acc, multipliers, completion, Mr, fr)


def transposed_elimination(scope: Scope, model, states, solved, root, lu, root_cols, nrows, resw, tau, tag, eq) -> list:
    """mu with C_D^T mu = Q_D, for the generalised force Q of the body wrenches ``resw`` (each in
    its body's frame; summed over the subtrees in place, so that resw[j] ends as subtree j's) less
    the joint torques ``tau``: the elimination of :func:`eliminate` transposed. Tip to root, each
    dependent joint's residual against the constraint wrenches of its subtree gives its pivot row's
    multiplier in the eliminated basis; B0's rows solve the transposed LU; root to tip, each pivot
    row's multiplier from those of the rows it modified. Returns mu by row."""
    Wc = [None] * len(states)        # the constraint wrench pivoted below, at each frame
    w_of = {}
    for body in reversed(model.bodies[1:]):
        j, st, joint = body.index, states[body.index], body.joint
        col = 6 + j - 1
        Wj = Wc[j] if Wc[j] is not None else (ZERO3, ZERO3)
        sv = solved.get(j)
        up = (ZERO3, ZERO3)
        if Wc[j] is not None:
            up = S.wrench_to_parent(st.R, st.P, Wj)
        if sv is not None:
            resid = joint_component(joint, resw[j]) - tau[col]
            w_of[j] = scope.let(f"{tag}mw{j}", (resid - joint_component(joint, Wj)) * sv.inv, eq)
            up = (S.add(up[0], S.scale(w_of[j], sv.gp[0])), S.add(up[1], S.scale(w_of[j], sv.gp[1])))
        # the residual wrench of the subtree moves up too
        rp = S.wrench_to_parent(st.R, st.P, resw[j])
        i = body.parent
        resw[i] = _lets6(scope, f"{tag}fa{i}_{j}_", (S.add(resw[i][0], rp[0]), S.add(resw[i][1], rp[1])), eq)
        if Wc[j] is not None or sv is not None:
            prev = Wc[i] if Wc[i] is not None else (ZERO3, ZERO3)
            Wc[i] = _lets6(scope, f"{tag}Wc{i}_{j}_", (S.add(prev[0], up[0]), S.add(prev[1], up[1])), eq)
    mu = [None] * nrows
    if root_cols:
        W0 = Wc[0] if Wc[0] is not None else (ZERO3, ZERO3)
        r0 = [(resw[0][0] + resw[0][1])[c] - (W0[0] + W0[1])[c] for c in root_cols]
        z = lu_solve_transpose(scope, lu, r0, f"{tag}tlam", eq)
        for r, x in zip(root, z):
            mu[r.index] = x
    for body in model.bodies[1:]:          # root to tip: each pivot row's from the rows it modified
        sv = solved.get(body.index)
        if sv is None:
            continue
        mu[sv.row] = scope.let(f"{tag}mu{sv.row}", w_of[body.index] - sum((l_ * mu[r] for r, l_ in sv.updates), ZERO),
                               eq)
    return mu


def reduced_inertia_by_passes(scope: Scope, model, states, solved, root, lu, root_cols, part, plan, IT) -> list:
    """H^T M H in O(n k) operations: its column b is H^T Q^b, Q^b = M H e_b the generalised force of
    the body wrenches I_j T_j^b. H^T Q = Q_I - C_I^T mu with C_D^T mu = Q_D (H = [1; -C_D^-1 C_I],
    eq. 11): mu and Q's subtree sums by the transposed elimination, then C_I^T mu from the subtree
    sums of the constraint wrenches sum_r mu_r g_r, tip to root. Three passes over the tree a
    column against the k (k + 1) / 2 body sums of T_j^a . I_j T_j^b, so it pays for large k only
    (PASSES_FROM)."""
    rows_body, wrenches = plan[0], plan[1]
    by_body: list[list] = [[] for _ in model.bodies]
    for r, b in enumerate(rows_body):
        by_body[b].append(r)
    nind = len(part.independent)
    Mr = [[ZERO] * nind for _ in range(nind)]
    for b in range(nind):
        acc = [IT[j][b] for j in range(len(states))]     # summed over the subtrees by the elimination
        mu = transposed_elimination(scope, model, states, solved, root, lu, root_cols, len(part.kept), acc,
                                    [ZERO] * (6 + len(model.bodies) - 1), f"p{b}_", EQ.PROJECTION)
        G = [(ZERO3, ZERO3) for _ in states]       # the constraint wrenches sum_r mu_r g_r, subtree by subtree
        for st in states:
            for r in by_body[st.index]:
                G[st.index] = (S.add(G[st.index][0], S.scale(mu[r], wrenches[r][0])),
                               S.add(G[st.index][1], S.scale(mu[r], wrenches[r][1])))
        for body in reversed(model.bodies[1:]):
            j, st, i = body.index, states[body.index], body.parent
            G[j] = _lets6(scope, f"p{b}_G{j}_", G[j], EQ.PROJECTION)
            up = S.wrench_to_parent(st.R, st.P, G[j])
            G[i] = (S.add(G[i][0], up[0]), S.add(G[i][1], up[1]))
        for a, c in enumerate(part.independent[:b + 1]):      # (Q - C^T mu)_I: the upper triangle
            if c < 6:
                Mr[a][b] = (acc[0][0] + acc[0][1])[c] - (G[0][0] + G[0][1])[c]
            else:
                joint = model.bodies[c - 5].joint
                Mr[a][b] = joint_component(joint, acc[c - 5]) - joint_component(joint, G[c - 5])
    return Mr


def _dotn(a, b) -> sp.Expr:
    """a . b of two lists of any length (the coefficients on nu)."""
    return sum((x * y for x, y in zip(a, b) if x != 0 and y != 0), ZERO)


def _sum_scaled(vectors, weights):
    """sum_a weights[a] vectors[a] of 3-vectors."""
    out = ZERO3
    for vec, w in zip(vectors, weights):
        out = S.add(out, S.scale(w, vec))
    return out


def plan_for(model, cons, part):
    """What :func:`tree_reduced_dynamics` needs decided beforehand, or None when the tree cannot
    carry this model's rows (a coupling or a loop) or partition."""
    rows = tree_rows(cons, part.kept)
    if rows is None:
        return None
    rows_body = [b for b, _ in rows]
    found = tree_pivots(model, part, rows_body)
    if found is None:
        return None
    pivots, order = found
    return rows_body, [w for _, w in rows], pivots, order
