"""Linearisation of the reduced dynamics about steady motion, eigenvalues and stability boundaries.

The state is taken in a local chart of the configuration space SE(3) x T^n and the independent
velocities: z = (theta, dp, dr, dnu) with the orientation R = R* exp(hat(theta)) (body-fixed
rotation vector), the position p* + dp, the joints r* + dr and nu* + dnu.  In this chart the
linearisation about steady straight running is time invariant (the dynamics do not depend on the
position, the heading, or the spin of an axisymmetric wheel).

Derivatives are 8th-order central differences of the compiled rhs.  Their truncation error is
O(h^8) with h = 1e-2 (below 1e-15 here) and their rounding error about 1e-13 (machine epsilon times
|f| times the stencil's sum of |weights| over h); ``tests/test_meijaard.py`` checks the step
independence and the published eigenvalues to 1e-10.

The holonomic constraints (contact heights) are eliminated through their Jacobian: dependent
configuration coordinates (chosen by a column-pivoted QR) follow the independent ones, and
coordinates on which nothing depends (zero columns: position, heading, wheel spins, then the
forward speed) are deflated; each carries one zero eigenvalue.  What remains is the non-trivial
block (for the bicycle: Meijaard's lean and steer, with their rates).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from mmsgen.core.rotations import quat_mul, quat_to_R
from mmsgen.core.layout import POS, QUAT

STENCIL = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
OFFSETS = np.arange(-4, 5)
STEP = 1e-2


@dataclass
class Linearisation:
    A: np.ndarray             # chart dynamics (12 + ... square)
    H: np.ndarray             # holonomic Jacobian in the chart (configuration columns)
    names: list               # chart coordinate names
    reduced: np.ndarray       # the non-trivial block
    reduced_names: list
    removed: list             # coordinates deflated (each a zero eigenvalue)
    dependent: list           # configuration coordinates fixed by the holonomic constraints
    x0: object = None         # the steady state linearised about
    B: object = None          # input matrix of the reduced block
    basis: dict | None = None        # reduced coordinate -> its direction in the full chart


def chart_names(cm) -> list:
    return (["rot_x", "rot_y", "rot_z", "pos_x", "pos_y", "pos_z"] + list(cm.interface.coordinates)
            + list(cm.interface.independent))


def chart_size(cm) -> int:
    """The chart's dimension: the state's, less the quaternion's norm and the dependent velocities
    (which follow from nu through the contacts, eq. 11)."""
    return cm.nx - 1 - cm.interface.sizes.nd


def _end(cm) -> int:
    """Where the independent velocities end in the state."""
    return cm.interface.sizes.nq + cm.interface.sizes.nv


def completed(cm, X, p):
    """The states (rows) with their dependent velocities from nu (<prefix>_complete)."""
    X = np.array(X, dtype=float)
    if cm.interface.sizes.nd == 0:
        return X
    for k in range(len(X)):
        X[k] = cm.complete(X[k], p)
    return X


def retract(cm, x0, z, p=None):
    x = np.array(x0, dtype=float)
    th = z[:3]
    a = math.sqrt(float(th @ th))
    if a > 0:
        dq = np.concatenate([[math.cos(a / 2)], math.sin(a / 2) * th / a])
        x[QUAT] = quat_mul(x[QUAT], dq)
    x[POS.start:_end(cm)] += z[3:]
    return completed(cm, x[None], cm.parameters() if p is None else p)[0]


def chart_rate(cm, x, xdot):
    """(Omega0, pdot, rdot, nudot) from the state derivative: Omega0 = 2 vec(conj(q) qdot); x and xdot
    may be single states or stacks of them (rows)."""
    x, xdot = np.asarray(x, float), np.asarray(xdot, float)
    qc = x[..., QUAT] * np.array([1.0, -1.0, -1.0, -1.0])
    w = 2 * quat_mul(qc, xdot[..., QUAT])[..., 1:] / np.sum(x[..., QUAT] ** 2, axis=-1, keepdims=True)
    return np.concatenate([w, xdot[..., POS.start:_end(cm)]], axis=-1)


def stencil_states(cm, x0, step=STEP, p=None):
    """x0, then the states retract(x0, o * step * e_j) of every stencil tap o along every chart
    coordinate j, in that order (rotations about B0's axes, then additive coordinates), each with
    the dependent velocities its nu and configuration give."""
    n = chart_size(cm)
    offs = OFFSETS[STENCIL != 0] * step
    X = np.tile(np.asarray(x0, float), (1 + n * len(offs), 1))
    for j in range(n):
        rows = slice(1 + j * len(offs), 1 + (j + 1) * len(offs))
        if j < 3:
            dq = np.zeros((len(offs), 4))
            dq[:, 0] = np.cos(offs / 2)
            dq[:, 1 + j] = np.sin(offs / 2)
            X[rows, QUAT] = quat_mul(X[rows, QUAT], dq)
        else:
            X[rows, j + 1] += offs
    return completed(cm, X, cm.parameters() if p is None else p)


def _batch_rates(cm, X, u, pw):
    """Chart rates and holonomic residuals at the rows of X, in one call of each batch entry point."""
    (xd,), st = cm.batch("rhs", [X, u], pw)
    (hol, _), st_h = cm.batch("residuals", [X], pw)
    bad = np.flatnonzero(st | st_h)
    if len(bad):
        from mmsgen.core.errors import StatusError
        raise StatusError("rhs_batch (linearisation stencil)", int((st | st_h)[bad[0]]))
    return chart_rate(cm, X, xd), hol


def linearise(cm, x0, u=None, p=None, step=STEP):
    """A (chart dynamics) and H (heights) at the state x0, by 8th-order central differences; the
    whole stencil is evaluated by one call of <prefix>_rhs_batch and one of <prefix>_residuals_batch."""
    p = cm.parameters() if p is None else p
    u = np.zeros(cm.nin) if u is None else u
    n = chart_size(cm)
    taps = [(w, o) for w, o in zip(STENCIL, OFFSETS) if w != 0]
    rates, hol = _batch_rates(cm, stencil_states(cm, x0, step, p), u, cm.workspace(p))
    f0 = rates[0]
    A = np.zeros((n, n))
    H = np.zeros((hol.shape[1], n))
    for j in range(n):
        rows = 1 + j * len(taps) + np.arange(len(taps))
        df, dh = np.zeros(n), np.zeros(hol.shape[1])
        for (w, _), r in zip(taps, rows):
            df += w * rates[r]
            dh += w * hol[r]
        A[:, j] = df / step
        H[:, j] = dh / step
    # theta_dot = Omega + theta x Omega / 2 + O(theta^2): the chart's own term
    W = f0[:3]
    A[:3, :3] -= 0.5 * np.array([[0, -W[2], W[1]], [W[2], 0, -W[0]], [-W[1], W[0], 0]])
    return A, H


def dependent_coordinates(H, prefer=()):
    """Configuration columns of H made dependent: those in ``prefer`` first (a coupling's follower
    follows its leader), each while it adds rank, then the columns of a pivoted QR of what H has
    left beyond them."""
    rank = np.linalg.matrix_rank(H, tol=1e-8)
    dep = []
    for j in prefer:
        if np.linalg.matrix_rank(H[:, dep + [j]], tol=1e-8) > len(dep):
            dep.append(j)
    rest = [j for j in range(H.shape[1]) if j not in dep]
    R = H[:, rest]
    if dep:      # the part of H's other columns that the preferred ones do not explain
        Q = np.linalg.qr(H[:, dep])[0]
        R = R - Q @ (Q.T @ R)
    _, _, perm = scipy.linalg.qr(R, pivoting=True)
    return sorted(dep + [rest[k] for k in perm[:rank - len(dep)]])


def reduce(A, H, names, n_config, tol=1e-9, B=None, prefer=()):
    """Eliminate holonomic-dependent coordinates (``prefer``: names to make dependent first), then
    deflate ignorable ones (B: input matrix, rows reduced alike)."""
    n = A.shape[0]
    dep = []
    if H.shape[0]:
        dep = dependent_coordinates(H[:, :n_config], [names.index(nm) for nm in prefer])
    ind = [i for i in range(n) if i not in dep]
    T = np.zeros((n, len(ind)))
    for k, i in enumerate(ind):
        T[i, k] = 1.0
    if dep:
        Hd, Hi = H[:, dep], H[:, ind]
        sol = -np.linalg.lstsq(Hd, Hi, rcond=None)[0]
        for a, i in enumerate(dep):
            T[i] = sol[a]
    Ar = A[ind] @ T
    keep = list(range(len(ind)))
    removed = []
    scale = max(np.max(np.abs(Ar)), 1.0)
    changed = True
    while changed:
        changed = False
        for k in list(keep):
            col = Ar[np.ix_(keep, [k])]
            if np.max(np.abs(col)) < tol * scale:
                keep.remove(k)
                removed.append(names[ind[k]])
                changed = True
    red = Ar[np.ix_(keep, keep)]
    if B is not None:
        return red, [names[ind[k]] for k in keep], removed, [names[i] for i in dep], B[ind][keep]
    return red, [names[ind[k]] for k in keep], removed, [names[i] for i in dep]


def input_matrix(cm, x0, p=None, step=STEP):
    """d (chart rates) / d u by the same 8th-order differences."""
    p = cm.parameters() if p is None else p
    n = chart_size(cm)
    B = np.zeros((n, cm.nin))
    for j in range(cm.nin):
        df = np.zeros(n)
        for w, o in zip(STENCIL, OFFSETS):
            if w:
                u = np.zeros(cm.nin)
                u[j] = o * step
                df += w * chart_rate(cm, x0, cm.rhs(x0, u, p))
        B[:, j] = df / step
    return B


def state_space(cm, speed, p=None):
    """(A, B, state names, input names) of the non-trivial linear block about steady running."""
    lin = analyse(cm, speed, p, with_inputs=True)
    return lin.reduced, lin.B, lin.reduced_names, list(cm.interface.inputs)


def discrete_step(cm, speed, dt, p=None, stepper="rk4"):
    """(x0, Ad, Bd): the steady state at ``speed`` and the exact derivative of one fixed step of
    ``dt`` of the emitted stepper from it, in the full state (CompiledModel.step_jacobian: from the
    exact Jacobians, the projection included). For the predictor-corrector, its history holds the
    steady state's own rate (as after steps along the steady motion, whose rate is constant)."""
    p = cm.parameters() if p is None else p
    x0 = steady_state(cm, speed, p)
    u = np.zeros(cm.nin)
    history = None
    if stepper == "abm":
        history = cm.abm_history()
        x = x0
        for _ in range(3):
            x = cm.abm_step(history, x, u, p, dt)
        x0 = x
    _, Ad, Bd = cm.step_jacobian(x0, u, p, dt, stepper, history)
    return x0, Ad, Bd


def output_map(cm, lin: Linearisation, names, p=None, step=STEP):
    """d(named outputs)/dz on the reduced coordinates of ``lin`` (8th-order differences)."""
    p = cm.parameters() if p is None else p
    idx = [cm.outputs.index(nm) for nm in names]
    C = np.zeros((len(names), len(lin.reduced_names)))
    assert lin.basis is not None          # linearise always gives the reduced coordinates' directions
    for k, nm in enumerate(lin.reduced_names):
        dy = np.zeros(len(names))
        for w, o in zip(STENCIL, OFFSETS):
            if w:
                dy += w * cm.named_outputs(retract(cm, lin.x0, o * step * lin.basis[nm], p), p)[idx]
        C[:, k] = dy / step
    return C


def restricted_state_space(cm, speed, p=None, outputs=("roll", "steer")):
    """(A, B) in (y, ydot) for two named outputs y, e.g. Meijaard's (roll, steer, rates)."""
    lin = analyse(cm, speed, p, with_inputs=True)
    A, B = lin.reduced, lin.B
    if A.shape[0] != 2 * len(outputs):
        raise ValueError(f"it needs {2 * len(outputs)} reduced states, and this model's reduced block about "
                         f"this motion has {A.shape[0]} ({', '.join(lin.reduced_names) or 'none'})")
    C = output_map(cm, lin, list(outputs), p)
    T = np.vstack([C, C @ A])
    Ti = np.linalg.inv(T)
    return T @ A @ Ti, T @ B, list(outputs) + [f"{o}_rate" for o in outputs], list(cm.interface.inputs)


def steady_state(cm, speed, p=None, values=None):
    """Upright straight-ahead motion at the forward ``speed``: the model's speed velocity is speed
    over its scale (rest, for a model that declares none)."""
    name = cm.interface.speed
    vals = dict(values or {})
    if name is None:
        if speed != 0:
            raise ValueError("the model declares no 'speed' velocity")
    else:
        vals[name] = speed / cm.speed_scale(p)
    return cm.initial_state(vals, p)


class UnsteadyWarning(UserWarning):
    """The state linearised about is not a steady motion (its velocities change there): the
    linearisation describes the motion only for the instant, and its eigenvalues are not those of
    a steady motion's stability (nominal angles that are no equilibrium, a speed that one wheel
    alone is given)."""


def unsteadiness(cm, x0, speed, p) -> str | None:
    """None for a steady state x0, else what changes there, in the user's terms."""
    xd = cm.rhs(x0, np.zeros(cm.nin), p)
    first = cm.states.index(cm.interface.independent[0])
    acc = xd[first:]
    k = int(np.argmax(np.abs(acc)))
    scale = max(1.0, float(np.max(np.abs(xd[:first]))))
    if abs(acc[k]) <= 1e-8 * scale:
        return None
    return (f"the upright motion at speed {speed:g} from the nominal angles is not steady: {cm.states[first + k]} "
            f"changes at {acc[k]:.3g} per second there, so the linearisation holds for that instant only (give "
            "nominal angles of an equilibrium)")


def analyse(cm, speed, p=None, with_inputs=False) -> Linearisation:
    p = cm.parameters() if p is None else p
    x0 = steady_state(cm, speed, p)
    why = unsteadiness(cm, x0, speed, p)
    if why:
        warnings.warn(why, UnsteadyWarning, stacklevel=2)
    A, H = linearise(cm, x0, p=p)
    names = chart_names(cm)
    n_config = 6 + len(cm.interface.coordinates)
    B = input_matrix(cm, x0, p) if with_inputs else None
    S, names = heading_chart(cm, x0, names)
    if S is not None:            # the chart's rotations about the vertical and two horizontal axes
        A, H = S.T @ A @ S, H @ S
        B = None if B is None else S.T @ B
    out = reduce(A, H, names, n_config, B=B, prefer=cm.followers())
    red, rnames, removed, dep = out[:4]
    # each reduced coordinate as a direction of the chart: dependent ones follow the constraints
    n = A.shape[0]
    ind = [i for i in range(n) if names[i] not in dep]
    sol = -np.linalg.lstsq(H[:, [names.index(d) for d in dep]], H[:, ind], rcond=None)[0] if dep else np.zeros((0, 0))
    basis = {}
    for nm in rnames:
        j = ind.index(names.index(nm))
        direction = np.zeros(n)
        direction[ind[j]] = 1.0
        for a, d in enumerate(dep):
            direction[names.index(d)] = sol[a, j]
        basis[nm] = direction if S is None else S @ direction       # back in the chart of B0's axes
    return Linearisation(A, H, names, red, rnames, removed, dep, x0, out[4] if with_inputs else None, basis)


def heading_chart(cm, x0, names):
    """(S, names): the chart's rotation block turned so that its first coordinate is the turn about
    the ground's vertical, the heading, which a steady motion ignores and :func:`reduce` then
    deflates as for any cyclic coordinate; S is None where the vertical is already one of B0's
    axes (the chart's rotations are about B0's axes, so a reference body pitched at rest, such as
    Moore's bicycle frame along its steer axis, would otherwise keep the heading as a zero
    eigenvalue and call a stable motion neutral)."""
    up = np.asarray(cm.interface.ground_up, float)
    sigma = quat_to_R(np.asarray(x0[QUAT], float)).T @ (up / np.linalg.norm(up))
    if np.max(np.abs(sigma)) > 1 - 1e-12:
        return None, names
    k = int(np.argmin(np.abs(sigma)))                  # B0's axis the most nearly level
    e = np.eye(3)[k]
    level = e - (e @ sigma) * sigma
    level /= np.linalg.norm(level)
    Q = np.column_stack([sigma, level, np.cross(sigma, level)])
    S = np.eye(len(names))
    S[:3, :3] = Q
    return S, ["rot_heading", f"rot_{'xyz'[k]}", "rot_horizontal"] + list(names[3:])


def eigenvalues(cm, speed, p=None) -> np.ndarray:
    lin = analyse(cm, speed, p)
    ev = np.linalg.eigvals(lin.reduced)
    return ev[np.lexsort((ev.imag, ev.real))]


def _growth(cm, speed, p):
    ev = eigenvalues(cm, speed, p)
    return float(np.max(ev.real)) if len(ev) else 0.0


NEUTRAL = 1e-9     # |real part| below this (relative to the largest |eigenvalue|, at least 1) is zero


def _status(ev) -> str:
    """'unstable', 'stable', or 'neutral' (the largest real part zero: a conservative system's
    oscillations, such as a rolling disc's above its critical speed; and a model whose reduced
    block is empty: every mode a deflated zero eigenvalue)."""
    if len(ev) == 0:
        return "neutral"
    g, scale = float(np.max(ev.real)), max(1.0, float(np.max(np.abs(ev))))
    return "unstable" if g > NEUTRAL * scale else "stable" if g < -NEUTRAL * scale else "neutral"


def _boundary(cm, a, b, sa, sb, p):
    """The speed in (a, b) where the status changes from sa to sb: the root of the largest real
    part where it changes sign (it crosses zero linearly), else bisection on the status (where a
    real pair meets at zero and turns imaginary, the real part goes as sqrt(v_c - v), so the status
    changes within 1e-15 of v_c)."""
    if "neutral" not in (sa, sb):
        return scipy.optimize.brentq(lambda v: _growth(cm, v, p), a, b, xtol=1e-15, rtol=1e-15, maxiter=200)
    for _ in range(200):
        m = 0.5 * (a + b)
        if m in (a, b):
            break
        if _status(eigenvalues(cm, m, p)) == sa:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def _at_neutral_end(cm, root, a, b, sa, p) -> float:
    """``root``, or the end of (a, b) with the neutral status when the change found there is a mode
    whose eigenvalue is zero at that end and grows linearly from it (a car's yaw mode, -v/L: it is
    deflated at rest). Bisection stops where |lambda| reaches the NEUTRAL threshold, a few 1e-9 from
    the end, and said "stability changes at 0.0000000087"; the change is at the end itself."""
    edge = a if sa == "neutral" else b
    d = root - edge
    if d == 0 or abs(d) > 1e-6 * max(1.0, abs(b - a)) or not a <= edge + 4 * d <= b:
        return root
    g1, g2 = (_growth(cm, edge + k * d, p) for k in (2, 4))     # the deciding mode's real part
    return edge if g1 != 0 and abs(g2 / g1 - 2.0) < 0.1 else root


def _matched(ea, eb):
    """The eigenvalues eb reordered to follow ea (the assignment of least total distance)."""
    from scipy.optimize import linear_sum_assignment
    cost = np.abs(ea[:, None] - eb[None, :])
    _, cols = linear_sum_assignment(cost)
    return eb[cols]


def _sign(values, scale):
    return np.where(values > NEUTRAL * scale, 1, np.where(values < -NEUTRAL * scale, -1, 0))


def _mode_crossings(cm, a, b, ea, eb, p):
    """The speeds in (a, b) where a single mode's real part changes sign: each mode followed from a
    to b by its nearest eigenvalue to the straight line between its two ends, its crossing found by
    Brent's method on that real part."""
    eb = _matched(ea, eb)
    scale = max(1.0, float(np.max(np.abs(ea))), float(np.max(np.abs(eb))))
    sa, sb = _sign(ea.real, scale), _sign(eb.real, scale)
    out = []
    for i in np.flatnonzero(sa != sb):          # the ends are ea[i] and eb[i], matched
        def real_part(v, i=i):
            guess = ea[i] + (v - a) / (b - a) * (eb[i] - ea[i])
            ev = eigenvalues(cm, v, p)
            return float(ev[np.argmin(np.abs(ev - guess))].real)
        if ea[i].real * eb[i].real < 0:
            out.append(scipy.optimize.brentq(real_part, a, b, xtol=1e-12, rtol=1e-14, maxiter=200))
        else:
            out.append(0.5 * (a + b))
    return sorted(set(out))


def refined_grid(cm, speeds, evs, p):
    """The speeds and their eigenvalues, with a point added between every two successive crossings
    of single modes inside a grid interval: where one mode turns stable and another unstable
    between two unstable grid points, the stable window between them (narrower than the grid) has
    a point of its own, so its boundaries are found."""
    grid, out = [speeds[0]], [evs[0]]
    for k in range(len(speeds) - 1):
        a, b = speeds[k], speeds[k + 1]
        crossings = _mode_crossings(cm, a, b, evs[k], evs[k + 1], p) if len(evs[k]) and len(evs[k + 1]) else []
        for c0, c1 in zip(crossings[:-1], crossings[1:]):
            m = 0.5 * (c0 + c1)
            if a < m < b:
                grid.append(m)
                out.append(eigenvalues(cm, m, p))
        grid.append(b)
        out.append(evs[k + 1])
    return grid, out


def stability(cm, speeds, p=None):
    """Eigenvalues on the grid, the speeds where stability changes (by root finding), the
    (asymptotically) stable ranges and the neutral ones (every real part zero)."""
    p = cm.parameters() if p is None else p
    evs = [eigenvalues(cm, v, p) for v in speeds]
    grid_evs = evs
    speeds, evs = refined_grid(cm, list(speeds), evs, p)
    status = [_status(e) for e in evs]
    boundaries = []
    edges, sides = [speeds[0]], [status[0]]
    for k in range(len(speeds) - 1):
        if status[k] != status[k + 1]:
            root = _boundary(cm, speeds[k], speeds[k + 1], status[k], status[k + 1], p)
            if "neutral" in (status[k], status[k + 1]):
                root = _at_neutral_end(cm, root, speeds[k], speeds[k + 1], status[k], p)
            # the mode that turns unstable, seen just on its unstable side: a complex pair (weave)
            # or a real eigenvalue (capsize; or a real pair that meets at zero, as a disc's does)
            side = -1.0 if status[k] == "unstable" else 1.0 if status[k + 1] == "unstable" else 0.0
            # between stable and neutral: seen on the stable side if the neutral one is an end where
            # every mode is deflated (the car's yaw at rest), else at the change itself
            probe = side or (0.0 if len(eigenvalues(cm, root, p)) else 1.0 if status[k] == "neutral" else -1.0)
            ev = eigenvalues(cm, root + probe * 1e-6 * max(1.0, abs(root)), p)
            crit = ev[np.argmax(ev.real)] if side else ev[np.argmin(np.abs(ev.real))]
            kind = "oscillatory" if abs(crit.imag) > 1e-6 else "real"
            boundaries.append({"speed": root, "kind": kind, "above": status[k + 1]})
            edges.append(root)
            sides.append(status[k + 1])
    edges.append(speeds[-1])
    ranges = [[a, b] for a, b, s_ in zip(edges[:-1], edges[1:], sides) if s_ == "stable"]
    neutral = [[a, b] for a, b, s_ in zip(edges[:-1], edges[1:], sides) if s_ == "neutral"]
    return grid_evs, boundaries, ranges, neutral



def span(a: float, b: float, label: str) -> str:
    """'for a <= label <= b', or 'at label = a' for a single speed."""
    return f"at {label} = {a:g}" if a == b else f"for {a:g} <= {label} <= {b:g}"


def state_space_report(result: dict) -> list[str]:
    """What ``mmsgen linearize`` prints of its result (the blocks ``minimal``, ``restricted`` and
    ``discrete`` of its JSON, each states, inputs, A and B): the matrices row by row."""
    out = []
    for key in ("minimal", "restricted", "discrete"):
        block = result.get(key)
        if block is None:
            continue
        if key == "discrete":
            out.append(f"discrete step ({block['stepper']}, {block['dt']:g} s) from the steady state, in the full "
                       f"state: x = ({', '.join(block['states'])}), u = ({', '.join(block['inputs'])})")
        else:
            out.append(f"{key} coordinates: x = ({', '.join(block['states'])}), u = ({', '.join(block['inputs'])})")
        if not block["states"]:
            out.append("  (none: every coordinate is a deflated one -- position, heading, spins, speed -- so about "
                       "this steady motion the linear dynamics have no non-trivial mode; A and B are empty)")
            continue
        for name in ("A", "B"):
            out.append(f"{name} =")
            out += ["  " + " ".join(f"{v:+.10e}" for v in row) for row in block[name]]
    return out


def stability_report(speeds, evs, boundaries, ranges, neutral, label: str) -> list[str]:
    """What ``mmsgen eig`` prints of :func:`stability`'s results: the eigenvalues at each speed, the
    changes of stability, the stable and neutral ranges, and the one-line summary."""
    out = [f"eigenvalues of the reduced linear dynamics (speed = {label}):"]
    for v, ev in zip(speeds, evs):
        out.append(f"  {v:8.4f}  " + ("  ".join(f"{e.real:+.10f}{e.imag:+.10f}i" for e in ev) if len(ev) else
                                      "(none: every eigenvalue is a deflated zero, the motion neutral here)"))
    for b in boundaries:
        out.append(f"stability changes at {b['speed']:.14f} ({b['kind']}; {b['above']} above)")
    for a, b in ranges:
        if a != b:             # a single speed has only its summary line
            out.append(f"stable for {a:.14f} < {label} < {b:.14f}")
    for a, b in neutral:
        if a != b:
            out.append(f"neutral for {a:.14f} < {label} < {b:.14f} (every real part zero)")
    out.append(stability_summary(speeds, evs, boundaries, ranges, neutral, label))
    return out


def stability_summary(speeds, evs, boundaries, ranges, neutral, label: str) -> str:
    """One line that says what the grid found, whatever it found."""
    a, b = speeds[0], speeds[-1]
    where = span(a, b, label)
    if all(len(e) == 0 for e in evs):
        return (f"summary: no non-trivial mode {where}: every eigenvalue is a deflated zero "
                "(the steady motion is neutral)")
    if ranges:
        width = sum(hi - lo for lo, hi in ranges)
        if a == b:
            return f"summary: stable {where}"
        return (f"summary: stable on {len(ranges)} range(s) of {label} between {a:g} and {b:g} "
                f"({width:.6g} in all); {len(boundaries)} change(s) of stability")
    if neutral and not boundaries:
        return f"summary: neutral (every real part zero) {where}"
    if not boundaries and _status(evs[0]) == "unstable":
        return f"summary: unstable {'at every speed ' if a != b else ''}{where} (no stable range)"
    return f"summary: no stable range {where}; {len(boundaries)} change(s) of stability"
