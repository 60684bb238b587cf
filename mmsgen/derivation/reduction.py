"""Reduction of the free dynamics on the kernel of the contact constraints (paper §5, eqs. 9-16).

The constraints (10) read C v = 0 with C = (A, B) and v = (eta0, rdot).  Instead of a symbolic SVD
null space (which swells), the velocities are split into independent ones nu (declared in the model
or chosen numerically) and dependent ones v_D, solved from the square block C_D:

    v_D = D nu,   D = -C_D^{-1} C_I,       so  v = H nu  with  H = [1; D]  (eq. 11, permuted)

and the acceleration-level constraint C a + Cdot v = 0 gives Hdot nu = [0; e] with
e = -C_D^{-1} (Cdot v)  (eq. 12).  The reduced dynamics (13)-(16) are then

    (H^T M H) nu_dot = -H^T (F + M Hdot nu - tau),

and the Lagrange multipliers of (9) follow from the dependent rows of M a + F - tau = C^T lambda:
lambda = C_D^{-T} (M a + F - tau)_D.

C_D is factored once by a step-by-step LU with a fresh symbol per step and structural zeros skipped,
with a static pivot order chosen at a sample configuration. The generated code tests every pivot
against its constraint row's norm (a relative test) and, below TOL_CHART2, leaves this chart for
the constrained system (9)-(10) solved as it stands (the emitted <prefix>_unreduced), so that the
dynamics stay regular wherever (A, B) keeps its rank.  H^T M H is solved by LDL^T.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from mmsgen.derivation import equations as EQ
from mmsgen.derivation import spatial as S
from mmsgen.derivation.symbolic import Scope
from mmsgen.core.tolerances import TOL_CHART2



@dataclass
class LU:
    """P_r C_D P_c = L U with unit lower L; ``inv`` are the reciprocal pivots."""
    rows: list
    cols: list
    L: list
    U: list
    inv: list


PIVOT_THRESHOLD = 0.1   # u of threshold pivoting: the usual default of sparse LU codes (MA48, UMFPACK)


def choose_pivots(values: np.ndarray, pattern: np.ndarray) -> tuple[list, list]:
    """Static pivot order for a square block: among the entries within PIVOT_THRESHOLD of the
    largest of the remaining block (each step's growth stays below 1 + 1/u), the one of least
    Markowitz count in the structural pattern, so that the symbolic factorisation stays sparse and
    well conditioned at the sample configuration. A wheel's contact row is then eliminated with
    its own velocities, whose coefficients (the radius, 1) are smaller than the other wheels'."""
    A = np.array(values, dtype=float)
    pat = np.array(pattern, dtype=bool)
    m = A.shape[0]
    rows, cols = list(range(m)), list(range(m))
    order_r, order_c = [], []
    # magnitudes are compared to 9 digits and near-zeros dropped, so that rounding (which differs
    # between BLAS builds and machines) never decides a tie: the lowest index does
    scale = max(float(np.abs(A).max()), np.finfo(float).tiny)
    for _ in range(m):
        sub = np.abs(A[np.ix_(rows, cols)])
        big = sub.max()
        if not big > 1e-12 * scale:
            raise ValueError("the dependent constraint block is singular at the sample configuration")
        best = None
        for a, r in enumerate(rows):
            for b, c in enumerate(cols):
                if sub[a, b] >= PIVOT_THRESHOLD * big * (1 - 1e-9):
                    mark = (pat[r, cols].sum() - 1) * (pat[rows, c].sum() - 1)
                    key = (mark, -round(float(sub[a, b] / big), 9), r, c)
                    if best is None or key < best[0]:
                        best = (key, r, c)
        assert best is not None      # the block has full rank: a pivot above the threshold exists
        _, r, c = best
        order_r.append(r)
        order_c.append(c)
        rows.remove(r)
        cols.remove(c)
        for rr in rows:
            if abs(A[rr, c]) > 1e-12 * scale:
                f = A[rr, c] / A[r, c]
                A[rr, :] -= f * A[r, :]
                pat[rr, :] |= pat[r, :]
            A[rr, c] = 0.0
    return order_r, order_c


def lu_factor(scope: Scope, C, rows, cols, name="lu", eq=EQ.LU, full_rows=None, sample=None) -> LU:
    """P_r C P_c = L U of the square block C (static pivot order ``rows``, ``cols``). Each pivot that
    is not a constant is tested against the norm of its row of ``full_rows`` (the whole constraint
    row, C_I's part included: a row of C_D that vanishes entirely is as singular as a small pivot),
    taken at the generic configuration ``sample`` (configuration symbol -> value) for the current
    parameters: a parameter-only scale that <prefix>_prepare computes, so the test costs the rhs two
    operations. A row's norm moves little with the configuration (its entries are directions and
    lever arms of the vehicle's own size), and the test only chooses between two exact solves."""
    m = len(rows)
    a = [[C[rows[i]][cols[j]] for j in range(m)] for i in range(m)]
    L = [[sp.Integer(1 if i == j else 0) for j in range(m)] for i in range(m)]
    full = [full_rows[r] for r in rows] if full_rows is not None else a
    row_norm2 = [sum((e * e for e in row if e != 0), sp.Integer(0)) for row in full]
    if sample is not None:
        row_norm2 = at_configuration(scope, row_norm2, sample)
    inv = []
    for k in range(m):
        piv = a[k][k]
        if piv == 0:
            raise ValueError("structurally zero pivot in the dependent constraint block")
        if not piv.is_number:           # a constant pivot (a unit coefficient) is never singular
            # relative: the pivot against its row of C_D, so that the test means the same in any
            # units; below it the chart nu is left for the constrained system itself (MMS_ERR_SINGULAR
            # here asks the caller for that fallback)
            inv.append(scope.let(f"{name}_inv{k}", 1 / piv, eq))
            scope.guard(piv * piv - TOL_CHART2 * scope.let(f"{name}_row{k}", row_norm2[k], eq),
                        "MMS_ERR_SINGULAR", inv[-1])
        else:
            inv.append(scope.let(f"{name}_inv{k}", 1 / piv, eq))
        for i in range(k + 1, m):
            if a[i][k] == 0:
                continue
            L[i][k] = scope.let(f"{name}_L{i}_{k}", a[i][k] * inv[k], eq)
            for j in range(k + 1, m):
                if a[k][j] == 0:
                    continue
                if _cancels(a[i][j], a[i][k] * a[k][j], piv):
                    a[i][j] = sp.Integer(0)     # the rows are proportional there: no fill
                else:
                    a[i][j] = scope.let(f"{name}_a{i}_{j}_{k}", a[i][j] - L[i][k] * a[k][j], eq)
            a[i][k] = sp.Integer(0)
    U = [[a[i][j] if j >= i else sp.Integer(0) for j in range(m)] for i in range(m)]
    return LU(list(rows), list(cols), L, U, inv)


def at_configuration(scope: Scope, exprs: list, sample: dict) -> list:
    """``exprs`` with the configuration symbols at the values of ``sample``, through every
    definition they read (one pass over them all): expressions of the parameters alone."""
    env = dict(sample)
    for s, e in scope.program(list(exprs)):
        env[s] = e.xreplace(env)
    return [sp.sympify(e).xreplace(env) for e in exprs]


def _cancels(x, y, piv) -> bool:
    """x - y / piv is exactly zero (in the symbols the entries are written with)? The reciprocal
    of a pivot is a symbol of its own, so an exact cancellation, such as two contact rows of one
    wheel sharing the factor (Omega_z + rdot), would otherwise survive as a rounding-level entry."""
    return sp.expand(x * piv - y) == 0


def _unit_ratio(u, piv):
    """u / piv when it is a number (an entry of U equal to its row's pivot, up to a constant)."""
    q = sp.cancel(u / piv)
    return q if q.is_Number else None


def _divide_out(lu: LU, i, rhs, known):
    """(rhs - sum u z) / U_ii over the (u, z) of ``known``, a substitution step of either
    triangular solve: a coefficient equal to the pivot up to a constant is taken as that constant
    instead of being multiplied by the reciprocal."""
    known = [(u, z) for u, z in known if u != 0]
    ratio = [_unit_ratio(u, lu.U[i][i]) for u, _ in known]
    rest = rhs - sum((u * z for (u, z), q in zip(known, ratio) if q is None), sp.Integer(0))
    return rest * lu.inv[i] - sum((q * z for (_, z), q in zip(known, ratio) if q is not None), sp.Integer(0))


def lu_solve(scope: Scope, lu: LU, b, name, eq=None) -> list:
    """x with C_D x = b."""
    m = len(lu.rows)
    y: list = []
    for i in range(m):
        s = b[lu.rows[i]] - sum((lu.L[i][k] * y[k] for k in range(i) if lu.L[i][k] != 0), sp.Integer(0))
        y.append(scope.let(f"{name}_y{i}", s, eq))
    z = [sp.Integer(0)] * m
    for i in reversed(range(m)):
        z[i] = scope.let(f"{name}_z{i}", _divide_out(lu, i, y[i], [(lu.U[i][k], z[k]) for k in range(i + 1, m)]), eq)
    x = [sp.Integer(0)] * m
    for i in range(m):
        x[lu.cols[i]] = z[i]
    return x


def lu_solve_transpose(scope: Scope, lu: LU, c, name, eq=None) -> list:
    """z with C_D^T z = c (for the multipliers)."""
    m = len(lu.rows)
    cp = [c[lu.cols[i]] for i in range(m)]
    w = [sp.Integer(0)] * m
    for i in range(m):       # U^T w = cp
        w[i] = scope.let(f"{name}_w{i}", _divide_out(lu, i, cp[i], [(lu.U[k][i], w[k]) for k in range(i)]), eq)
    u = [sp.Integer(0)] * m
    for i in reversed(range(m)):   # L^T u = w
        s = w[i] - sum((lu.L[k][i] * u[k] for k in range(i + 1, m) if lu.L[k][i] != 0), sp.Integer(0))
        u[i] = scope.let(f"{name}_u{i}", s, eq)
    z = [sp.Integer(0)] * m
    for i in range(m):
        z[lu.rows[i]] = u[i]
    return z


def ldlt_solve(scope: Scope, A, b, name, eq=None) -> list:
    """x with A x = b for a symmetric positive definite A (the reduced inertia of eq. 15)."""
    p = len(A)
    L = [[sp.Integer(0)] * p for _ in range(p)]
    E = [[sp.Integer(0)] * p for _ in range(p)]     # E_ij = L_ij D_j, kept (Crout): no D_k products
    D, Dinv = [], []
    for j in range(p):
        dj = A[j][j] - sum((E[j][k] * L[j][k] for k in range(j)), sp.Integer(0))
        D.append(scope.let(f"{name}_D{j}", dj, eq))
        scope.require_positive(D[j], "MMS_ERR_MASS")
        Dinv.append(scope.let(f"{name}_Dinv{j}", 1 / D[j], eq))
        for i in range(j + 1, p):
            E[i][j] = scope.let(f"{name}_E{i}_{j}", A[i][j] - sum((E[i][k] * L[j][k] for k in range(j)), sp.Integer(0)),
                                eq)
            L[i][j] = scope.let(f"{name}_L{i}_{j}", E[i][j] * Dinv[j], eq)
    y: list = []
    for i in range(p):
        y.append(scope.let(f"{name}_y{i}", b[i] - sum((L[i][k] * y[k] for k in range(i)), sp.Integer(0)), eq))
    x = [sp.Integer(0)] * p
    for i in reversed(range(p)):
        s = y[i] * Dinv[i] - sum((L[k][i] * x[k] for k in range(i + 1, p)), sp.Integer(0))
        x[i] = scope.let(f"{name}_x{i}", s, eq)
    return x


@dataclass
class Reduced:
    """The reduced model: the reduced accelerations nu_dot (13), the dependent ones, the multipliers
    of the kept rows (9), and what the constrained system (9)-(10) is made of, for the solve that
    needs no chart."""
    nu_dot: list       # reduced accelerations (13)
    dependent_acc: list  # v_D dot = e + D nu_dot (the derivative of eq. 11)
    multipliers: list  # lambda of (9), one per kept row
    completion: list   # v_D = D nu (11): the dependent velocities that the state's nu gives
    C: list | None     # the kept rows of (A, B) (None: reduced by the tree alone)
    Cdot_v: list       # Cdot v (12)
    M: list | None     # the mass matrix of (9)
    g: list | None     # F - tau of (9)
    inertia: list | None = None   # the reduced inertia H^T M H of (15), p x p
    force: list | None = None     # H^T (F - tau) + (M H)^T Hdot nu of (16): inertia nu_dot = -force


def velocity_split(scope: Scope, C, independent, dependent, lu: LU, v_ind):
    """D = -C_D^{-1} C_I (H of eq. 11) and v_D = D nu."""
    m, p = len(dependent), len(independent)
    D = [[sp.Integer(0)] * p for _ in range(m)]
    for c, ic in enumerate(independent):
        col = [-C[r][ic] for r in range(m)]
        if all(x == 0 for x in col):
            continue
        x = lu_solve(scope, lu, col, f"H{c}", EQ.KERNEL)
        for r in range(m):
            D[r][c] = x[r]
    vD = [scope.let(f"vD{r}", sum((D[r][c] * v_ind[c] for c in range(p)), sp.Integer(0)), EQ.KERNEL) for r in range(m)]
    return D, vD


def reduce_dynamics(scope: Scope, M, F, tau, Cdot_v, independent, dependent, lu: LU, D):
    """Eqs. (12)-(16) and the multipliers of (9): (nu_dot, the dependent accelerations, lambda,
    F - tau, H^T M H, and the reduced forcing fr with H^T M H nu_dot = -fr)."""
    N, m, p = len(M), len(dependent), len(independent)
    # Hdot nu = [0; e], e = -C_D^{-1} Cdot v   (eq. 12 with the contact point moving on the rim)
    e = lu_solve(scope, lu, [-x for x in Cdot_v], "Hd", EQ.HDOT)
    # X = M H (N x p), g = F - tau (N)
    X = [[scope.let(f"MH{r}_{c}", M[r][independent[c]] + sum((M[r][dependent[k]] * D[k][c] for k in range(m)
                                                             if D[k][c] != 0), sp.Integer(0)), EQ.MH)
          for c in range(p)] for r in range(N)]
    g = [scope.let(f"g{r}", F[r] - tau[r], EQ.MH) for r in range(N)]
    # eqs. (15), (16): H^T M H and H^T (g + M Hdot nu)
    Mr = [[None] * p for _ in range(p)]
    for a in range(p):
        for b in range(a, p):
            val = X[independent[a]][b] + sum((D[k][a] * X[dependent[k]][b] for k in range(m) if D[k][a] != 0),
                                             sp.Integer(0))
            Mr[a][b] = Mr[b][a] = scope.let(f"Mr{a}_{b}", val, EQ.PROJECTION)
    # H^T M Hdot nu = (M H)^T [0; e]: the columns of M H already formed, not M times e again
    fr = [scope.let(f"fr{a}", g[independent[a]] + sum((D[k][a] * g[dependent[k]] for k in range(m) if D[k][a] != 0),
                                                       sp.Integer(0))
                    + sum((X[dependent[k]][a] * e[k] for k in range(m)), sp.Integer(0)), EQ.PROJECTION) for a in range(p)]
    nu_dot = ldlt_solve(scope, Mr, [-x for x in fr], "nud", EQ.REDUCED)   # eq. (13)
    acc = [sp.Integer(0)] * N
    for a in range(p):
        acc[independent[a]] = nu_dot[a]
    for k in range(m):
        acc[dependent[k]] = scope.let(f"aD{k}", e[k] + sum((D[k][a] * nu_dot[a] for a in range(p)), sp.Integer(0)),
                                      EQ.DEPENDENT_ACCELERATIONS)
    # multipliers: (M a + g - M Hdot nu)_D = (M a + F - tau)_D = C_D^T lambda
    res = [scope.let(f"res{k}", sum((M[r][c] * acc[c] for c in range(N) if M[r][c] != 0), sp.Integer(0))
                     + F[r] - tau[r], EQ.MULTIPLIERS) for k, r in enumerate(dependent)]
    lam = lu_solve_transpose(scope, lu, res, "lam", EQ.MULTIPLIERS)
    return nu_dot, [acc[r] for r in dependent], [scope.let(f"lambda{k + 1}", x, EQ.MULTIPLIERS)
                                                  for k, x in enumerate(lam)], g, Mr, fr


def reduced_dynamics(scope: Scope, free, cons, part, v: list, dependent_symbols: list, seeds: dict,
                     tau: list, sample: dict | None = None) -> Reduced:
    """§5 on the kept rows of (10): C_D factored with the partition's pivots, D = -C_D^-1 C_I (11),
    Cdot v by forward mode along the motion (``seeds``: the rate of every configuration symbol, so
    the contact point follows its motion over the rim), then (12)-(16) and the multipliers. The
    velocity v is the state's, whole: v_D = D nu is only the completion of a state given by nu."""
    indep, dep = part.independent, part.dependent
    C = [cons.rows[i] for i in part.kept]       # redundant rows dropped: they follow from the kept ones
    pivots = part.pivots
    if pivots is None:          # a model the tree would reduce, reduced densely after all
        block = np.array(part.rows, dtype=float)[np.ix_(part.kept, dep)]
        pivots = choose_pivots(block, block != 0.0)
    pivot_rows, pivot_cols = pivots
    lu = lu_factor(scope, [[row[c] for c in dep] for row in C], pivot_rows, pivot_cols, full_rows=C, sample=sample)
    D, vD = velocity_split(scope, C, indep, dep, lu, [v[i] for i in indep])
    Cdot_v = [scope.derivative(cons.velocity[i], seeds, "t", eq=EQ.TIME_DERIVATIVES) for i in part.kept]
    nu_dot, dep_acc, multipliers, g, Mr, fr = reduce_dynamics(scope, free.M, free.F, tau, Cdot_v, indep, dep, lu, D)
    return Reduced(nu_dot, dep_acc, multipliers, vD, C, Cdot_v, free.M, g, inertia=Mr, force=fr)


def unreduced_terms(scope: Scope, free, cons, part, seeds: dict, tau: list, explicit: bool = True) -> Reduced:
    """What the constrained system (9)-(10) is made of (the kept rows, their Cdot v, M and F - tau),
    for a reduction that is not this module's; its own fields are filled by that one. Without the
    explicit rows (``explicit`` false) only Cdot v: C, M and g are None."""
    Cdot_v = [scope.derivative(cons.velocity[i], seeds, "t", eq=EQ.TIME_DERIVATIVES) for i in part.kept]
    if not explicit:
        return Reduced([], [], [], [], None, Cdot_v, None, None)
    C = [cons.rows[i] for i in part.kept]
    g = [scope.let(f"g{r}", f - t, EQ.MH) for r, (f, t) in enumerate(zip(free.F, tau))]
    return Reduced([], [], [], [], C, Cdot_v, free.M, g)


def reconstruction(scope: Scope, base, Omega0, v: list, nu_dot: list) -> list:
    """The state derivative: eq. (14) on SE(3), quaternion rate q (0, Omega0)/2 and position rate
    eR0 V0, then the joint rates and the reduced accelerations."""
    half = scope.lets("half_Omega0", [w / 2 for w in Omega0], "xyz", EQ.RECONSTRUCTION)   # exact: halving rounds nothing
    qdot = list(S.quat_mul(base.q, [0] + list(half)))
    posdot = S.matvec(base.Re0, v[0:3])
    return qdot + list(posdot) + v[6:] + nu_dot
