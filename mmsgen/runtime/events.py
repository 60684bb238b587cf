"""Events of a run and the validity of the persistent-contact model (paper §2: every contact is
persistent).

The model is physics only while every contact pushes on the ground (its normal force, the
multiplier of (9) along the vertical, is positive) and, given a friction coefficient mu, while no
contact slips (its tangential force within the cone |T| <= mu N). Past either, the equations still
integrate, but they describe a vehicle glued to the ground: the run's report says when and where
that began, and ``--stop-at`` can end the run there.

An event is the first time t at which a guard g(t) reaches zero from the side it started on:

    an output reaching a bound     'roll=1'  g = roll - 1          '|roll|=1'  g = |roll| - 1
    lift-off of a contact          'liftoff' g = N_c               (each contact; with redundant
                                                                    rows, the best least N over the
                                                                    admissible loads: load_margin)
    slip onset                     'slip'    g = mu_c N_c - |T_c|  (each contact with a mu)

It is found between two recorded states (a sign change of g), then located by Brent's method on
g(x(t)), each x(t) integrated from the state before the change by the error-controlled integrator
(<prefix>_adaptive, at the run's tolerance, or 1e-12 for a fixed-step run): to about 1e-12 s
where g crosses zero transversally.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from mmsgen.core.layout import QUAT, joints
from mmsgen.core.errors import StatusError
from mmsgen.core.rotations import quat_to_R
from mmsgen.model.contact_types import contact_rows, redundant_contacts_of
from mmsgen.runtime.integrate import adaptive

KINDS = ("output", "liftoff", "slip")
TIME_TOL = 1e-12          # Brent's method on t
LOAD_TOL = 1e-9           # a normal force below this (N) at the start carries no load: no lift-off event


class EventError(ValueError):
    """An event that cannot be watched (unknown output, 'slip' without a friction coefficient)."""


@dataclass(frozen=True)
class EventSpec:
    """What to watch, as the user wrote it."""
    text: str
    kind: str                     # 'output', 'liftoff', 'slip'
    output: str | None = None
    level: float = 0.0
    absolute: bool = False


@dataclass
class Event:
    """A located event, in the user's terms."""
    spec: EventSpec
    t: float
    what: str                     # 'roll reached 1 rad', "the normal force on 'front' reached zero (lift-off)"
    contact: str | None = None
    state: np.ndarray | None = field(default=None, repr=False)

    def __str__(self) -> str:
        return f"{self.what} at t = {self.t:.10g} s"


def parse(text: str, outputs: list, friction: dict) -> EventSpec:
    """'liftoff', 'slip', 'NAME=VALUE' or '|NAME|=VALUE'; EventError names what is wrong."""
    t = text.strip()
    if t in ("liftoff", "slip"):
        if t == "slip" and not friction:
            raise EventError("'slip' needs a friction coefficient: give the contacts 'friction' in the model, or "
                             "--friction MU (or CONTACT=MU)")
        return EventSpec(t, t)
    m = re.fullmatch(r"(\|?)([A-Za-z_][A-Za-z0-9_]*)(\|?)\s*=\s*(.+)", t)
    if not m or m.group(1) != m.group(3):
        raise EventError(f"event {text!r}: expected liftoff, slip, NAME=VALUE or |NAME|=VALUE")
    name = m.group(2)
    if name not in outputs:
        raise EventError(f"event {text!r}: unknown output {name!r} (outputs: {', '.join(outputs)})")
    try:
        level = float(m.group(4))
    except ValueError:
        raise EventError(f"event {text!r}: {m.group(4)!r} is not a number") from None
    if not math.isfinite(level) or (m.group(1) and level < 0):
        raise EventError(f"event {text!r}: the bound must be a finite number" + (", at least 0" if m.group(1) else ""))
    return EventSpec(t, "output", name, level, bool(m.group(1)))


def contact_forces(cm, x, lam) -> tuple[np.ndarray, np.ndarray]:
    """Normal and tangential ground force (N) on each contact: for a contact of three rows (in F0's
    axes) N = lambda . up and T = |lambda - N up|, up the ground's vertical seen in F0; a skate's
    rows are its normal and lateral forces; a point support slides freely (T = 0)."""
    lam = np.asarray(lam, float)
    A, up0 = _normals_map(cm, x)
    normal = A @ lam
    tangential = []
    for (_, k, directions, n), N in zip(contact_rows(cm.model), normal):
        if directions == ("axes",):
            tangential.append(float(np.linalg.norm(lam[k:k + 3] - N * up0)))
        else:
            tangential.append(float(abs(lam[k + 1])) if n > 1 else 0.0)
    return normal, np.array(tangential)


def redundant_contacts(cm) -> set:
    """Contacts with a dropped row: their forces are not unique, so slip is not decided for them
    (lift-off is, by :func:`load_margin`)."""
    return redundant_contacts_of(cm.model, cm.interface.redundant_rows)


GROUP = "*"                    # the guard of every contact at once, where the multipliers are not unique


def _normals_map(cm, x) -> tuple[np.ndarray, np.ndarray]:
    """A with N = A lambda, each contact's normal force from the multipliers, and the ground's
    vertical up0 seen in F0."""
    up0 = quat_to_R(np.asarray(x[QUAT], float)).T @ np.asarray(cm.interface.ground_up, float)
    up0 /= np.linalg.norm(up0)
    A = np.zeros((len(cm.model.contacts), len(cm.interface.lambdas)))
    for i, (_, k, directions, _) in enumerate(contact_rows(cm.model)):
        if directions == ("axes",):
            A[i, k:k + 3] = up0
        else:
            A[i, k] = 1.0
    return A, up0


def load_margin(cm, x, lam, p) -> tuple[float, str]:
    """Where the contacts' multipliers are not unique (redundant rows), the largest least normal
    force over every multiplier the constraints admit, and the contact that limits it.

    The C reports one solution lambda_p of (9), zero on the dropped rows; every lambda_p + Z s with
    G^T Z = 0 (G: the rows of (10) with the multipliers in F0's axes) exerts the same force on the
    vehicle, and the rigid model cannot tell them apart. Lift-off is that none of them has every
    normal force pushing: max over s of min_i N_i(lambda_p + Z s) < 0, a linear programme (closed
    form when the normals vary along one direction, as for four wheels on a plane)."""
    A, _ = _normals_map(cm, x)
    a = A @ np.asarray(lam, float)
    kin = _kinematics(cm)
    names = [c.name for c in cm.model.contacts]
    values = [float(p[cm.param_names.index(q.name)]) for q in cm.model.parameters]
    R = quat_to_R(np.asarray(x[QUAT], float))
    r = np.asarray(x[joints(cm.model.n_joints)], float)
    G = kin.rows_f0_at(R, r, values)
    U, S, _ = np.linalg.svd(G)
    rank = int(np.sum(S > S[0] * 1e-9)) if len(S) else 0
    B = A @ U[:, rank:]                                   # how each normal moves along the null directions
    scale = max(1.0, float(np.abs(a).max(initial=0.0)))
    if B.size == 0 or np.abs(B).max() <= 1e-12:
        i = int(np.argmin(a))
        return float(a[i]), names[i]
    u, sv, vt = np.linalg.svd(B, full_matrices=False)
    keep = sv > sv[0] * 1e-9
    B = u[:, keep] * sv[keep]                             # the directions that move the normals at all
    if B.shape[1] == 1:                                   # max_s min_i (a_i + b_i s): at a crossing
        b = B[:, 0]
        best, s_best = -np.inf, 0.0
        cands = [0.0] + [(a[j] - a[i]) / (b[i] - b[j]) for i in range(len(a)) for j in range(i)
                         if abs(b[i] - b[j]) > 1e-12 * max(1.0, abs(b[i]), abs(b[j]))]
        for s_ in cands:
            v = float(np.min(a + b * s_))
            if v > best:
                best, s_best = v, s_
        N = a + b * s_best
    else:
        k = B.shape[1]                                    # max t subject to a + B s >= t
        import scipy.optimize             # a third of a second to import: only where a load is judged
        res = scipy.optimize.linprog(np.r_[np.zeros(k), -1.0], A_ub=np.c_[-B, np.ones(len(a))], b_ub=a,
                                     bounds=[(None, None)] * k + [(None, 10 * scale)], method="highs")
        N = a + B @ res.x[:k] if res.status == 0 else a
    i = int(np.argmin(N))
    return float(N[i]), names[i]


def _kinematics(cm):
    """The numeric rows of (10) of cm's model (made once per compiled model; symbolic work)."""
    if getattr(cm, "_rows_kinematics", None) is None:
        from mmsgen.derivation.partition import kinematics
        cm._rows_kinematics = kinematics(cm.model)
    return cm._rows_kinematics


def guards(cm, spec: EventSpec, friction: dict, x, lam, y, p=None) -> list:
    """(label, contact, g) of each guard of ``spec`` at one state (``p``: the run's parameters)."""
    if spec.kind == "output":
        v = float(y[cm.outputs.index(spec.output)])
        return [(None, None, (abs(v) if spec.absolute else v) - spec.level)]
    skip = redundant_contacts(cm)
    if spec.kind == "liftoff" and skip:                  # one guard: can the contacts all push?
        return [("liftoff", GROUP, load_margin(cm, x, lam, cm.parameters() if p is None else p)[0])]
    N, T = contact_forces(cm, x, lam)
    out = []
    for (name, *_), n, t in zip(contact_rows(cm.model), N, T):
        if name in skip:
            continue
        if spec.kind == "liftoff":
            out.append(("liftoff", name, n))
        elif name in friction:
            out.append(("slip", name, friction[name] * n - t))
    return out


def describe(cm, spec: EventSpec, contact) -> str:
    if spec.kind == "output":
        unit = dict(zip(cm.outputs, cm.interface.output_units)).get(spec.output, "")
        name = f"|{spec.output}|" if spec.absolute else spec.output
        return f"{name} reached {spec.level:g}" + (f" {unit}" if unit else "")
    if spec.kind == "liftoff":
        return f"the normal force on '{contact}' reached zero (lift-off: the contact stops pushing)"
    return f"the ground force on '{contact}' left its friction cone (slip onset)"


def _sample(cm, x, u, p):
    _, lam = cm.dynamics(x, u, p)
    return lam, cm.named_outputs(x, p)


def locate(cm, t, xs, specs, friction, p, u, rtol=None, atol=None, lams=None, ys=None) -> list:
    """Every event of ``specs`` on the recorded run (t, xs), each at its first occurrence, sorted by
    time. ``lams``, ``ys``: the multipliers and outputs at the samples, if already computed."""
    u = np.zeros(cm.nin) if u is None else np.asarray(u, float)
    n = len(t)
    if n < 2:
        return []
    if lams is None or ys is None:
        lams, ys = zip(*[_sample(cm, x, u, p) for x in xs])
    rt = rtol if rtol is not None else 1e-12
    at = atol if atol is not None else rt
    events = []
    for spec in specs:
        first = {}
        g0 = None
        for k in range(n):
            gs = guards(cm, spec, friction, xs[k], lams[k], ys[k], p)
            if g0 is None:
                g0 = {(lab, c): g for lab, c, g in gs}
                continue
            for lab, c, g in gs:
                start = g0[(lab, c)]
                if (lab, c) in first:
                    continue
                if spec.kind != "output" and start <= LOAD_TOL:
                    continue         # carried no load (or slid) from the start: the flags say so
                if spec.kind != "output" and g >= -LOAD_TOL * max(1.0, abs(start)):
                    continue         # rounding about zero is not a crossing
                if start == 0 or np.sign(g) != np.sign(start):
                    first[(lab, c)] = k
        for (lab, c), k in first.items():
            events.append(_refine(cm, spec, friction, lab, c, t, xs, k, u, p, rt, at))
    return sorted(events, key=lambda e: e.t)


def _refine(cm, spec, friction, lab, contact, t, xs, k, u, p, rtol, atol) -> Event:
    """The zero of the guard between samples k-1 and k, by Brent's method on states integrated from
    sample k-1."""
    t0, x0 = float(t[k - 1]), xs[k - 1]

    def state_at(tau):
        if tau <= t0:
            return np.asarray(x0, float)
        out, st, _ = adaptive(cm, x0, tau - t0, tau - t0, rtol, atol, u, p)
        if st:
            raise StatusError("adaptive (locating an event)", st)
        return out[-1]

    def g(tau):
        x = state_at(tau)
        lam, y = _sample(cm, x, u, p)
        for lb, c, v in guards(cm, spec, friction, x, lam, y, p):
            if lb == lab and c == contact:
                return v
        raise AssertionError("guard vanished")

    a, b = t0, float(t[k])
    ga, gb = g(a), g(b)
    what = describe(cm, spec, contact)
    if ga == 0:
        te = a
    elif np.sign(ga) == np.sign(gb):
        # the recorded samples changed sign, the re-integration at the tolerance did not: the run is
        # too coarse there to place the event better than its sample, and the report says so
        te = b
        what += f" (not located: the run's samples bracket it, the re-integration does not; within {b - a:.3g} s)"
    else:
        import scipy.optimize
        te = scipy.optimize.brentq(g, a, b, xtol=TIME_TOL, rtol=4 * np.finfo(float).eps, maxiter=200)
    xe = state_at(te)
    if contact == GROUP:        # name the contact that can no longer push, however the load is shared
        suffix = what[len(describe(cm, spec, GROUP)):]
        contact = load_margin(cm, xe, _sample(cm, xe, u, p)[0], p)[1]
        what = describe(cm, spec, contact) + " (however the redundant contacts share the load)" + suffix
    return Event(spec, te, what, contact, xe)


def validity(cm, t, xs, friction, p, u, lams=None, rtol=None, atol=None, located=True) -> tuple[list, np.ndarray]:
    """The events that end the model's validity (lift-off always, slip given mu) and a flag per
    sample: 1 while every normal force pushes and every contact with mu keeps in its cone. Without
    ``located`` (inputs that vary in time, which the re-integration cannot follow), the first
    flagged sample is the event."""
    specs = [EventSpec("liftoff", "liftoff")] + ([EventSpec("slip", "slip")] if friction else [])
    u = np.zeros(cm.nin) if u is None else np.asarray(u, float)
    if lams is None:
        lams = [cm.dynamics(x, u, p)[1] for x in xs]
    ys = [None] * len(xs)        # contact guards need no outputs
    flags = np.ones(len(xs), dtype=int)
    skip = redundant_contacts(cm)
    for k, (x, lam) in enumerate(zip(xs, lams)):
        N, T = contact_forces(cm, x, lam)
        tol = LOAD_TOL * max(1.0, float(np.abs(N).max(initial=0.0)))     # rounding of a contact without load
        if skip and N.min(initial=0.0) < -tol and load_margin(cm, x, lam, p)[0] < -tol:
            flags[k] = 0        # not one of the multipliers the redundant rows admit has every contact pushing
        for (name, *_), nk, tk in zip(contact_rows(cm.model), N, T):
            if name in skip:
                continue
            if (nk < -tol and not skip) or (name in friction and tk > friction[name] * nk + tol):
                flags[k] = 0
    events = locate(cm, t, xs, specs, friction, p, u, rtol, atol, lams, ys) if located and not flags.all() else []
    if not flags.all() and (not events or events[0].t > t[int(np.argmin(flags))]):
        events.insert(0, _flagged(cm, t, xs, lams, flags, friction, p, located))
    return events, flags


def report(events: list, flags: np.ndarray, where: str) -> str:
    """The one line that says a run went past the model's validity: the first events and how many
    of ``where`` ("rows in run.csv", "samples") are flagged."""
    return (f"the persistent-contact model stops being physics: {events[0]}"
            + (f" (then {'; '.join(str(e) for e in events[1:3])})" if len(events) > 1 else "")
            + f"; {int((flags == 0).sum())} of {len(flags)} {where} have valid = 0")


def _flagged(cm, t, xs, lams, flags, friction, p, located=True) -> Event:
    """The first flagged sample as an event, where no guard crossed zero before it (a contact that
    pulled, or slid, from the start of the run, or from a sample on), or where events are not
    located."""
    k = int(np.argmin(flags))
    x, lam = xs[k], lams[k]
    N, T = contact_forces(cm, x, lam)
    spec = EventSpec("liftoff", "liftoff")
    when = ("from the start of the run" if k == 0 else "from this sample on" + (
        " (no guard crossed zero before it)" if located else " (not located: the inputs vary in time)"))
    names = [c.name for c in cm.model.contacts]
    slipping = [n for n, nk, tk in zip(names, N, T) if n in friction and tk > friction[n] * nk]
    if N.min(initial=0.0) >= 0 and slipping:
        spec, contact = EventSpec("slip", "slip"), slipping[0]
        what = f"the ground force on '{contact}' is outside its friction cone {when} (slip)"
    else:
        shared = bool(redundant_contacts(cm))
        contact = load_margin(cm, x, lam, p)[1] if shared else names[int(np.argmin(N))]
        what = (f"the normal force on '{contact}' is below zero {when} (lift-off: the contact pulls on the ground"
                + (", however the redundant contacts share the load)" if shared else ")"))
    return Event(spec, float(t[k]), what, contact, np.asarray(x, float))
