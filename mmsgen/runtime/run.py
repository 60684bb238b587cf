"""The one run pipeline: integrate (:mod:`.integrate`), then the validity of the persistent-contact
model over the run (lift-off, slip: :mod:`.events`), then the recorded columns (energy, residuals,
multipliers, outputs, normal forces) with their ``valid`` flag, and the table written
(:mod:`.tables`). The CLI's simulate and run, the demo and the Python API all go
through it."""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from mmsgen.core.errors import RunFailed, StatusError, UsageError, ValidityWarning, status_text
from mmsgen.runtime import events
from mmsgen.runtime.integrate import adaptive, integrator, run_scenario, steps_for
from mmsgen.runtime.tables import ground_forces, run_description, write_csv


def simulate(cm, x0, t_end: float, dt: float, stepper: str = "rk4", u=None, p=None, record: bool = True,
             rtol: float | None = None, atol: float | None = None) -> dict:
    """Integrate with the emitted stepper in C.

    Parameters
    ----------
    x0 : numpy.ndarray
        The initial state (:func:`mmsgen.runtime.initial.initial_state`).
    t_end, dt : float
        Length of the run and step (s); ``dt`` must divide ``t_end``. With ``rtol``, ``dt`` is
        the output interval.
    stepper : {"rk4", "abm"}
        Classic Runge-Kutta, or the paper's Adams-Bashforth-Moulton predictor-corrector.
    u : numpy.ndarray, optional
        Constant inputs (joint torques; default zero).
    p : numpy.ndarray, optional
        Parameters (default: the model's).
    record : bool
        The CSV's columns (energy, residuals, multipliers, outputs...) if true, else only
        ``{"t", "x"}``.
    rtol, atol : float, optional
        Error-controlled integration (Dormand-Prince 5(4), dense output) to these tolerances.

    Returns
    -------
    dict
        Column name -> array over the samples; with ``record``, ``valid`` is 0 where the
        persistent-contact model is no longer physics, and a :class:`ValidityWarning` names
        where that began (the located events in ``cm.last_events``).

    Raises
    ------
    RunFailed
        A step the C refused; ``exc.t`` and ``exc.xs`` hold the steps before it.

    Examples
    --------
    >>> cm = open_model("models/rolling_disc.yaml")
    >>> run = cm.simulate(cm.initial_state({"Omega0z": 10.0, "roll": 0.05}), 1.0, 1e-3)
    >>> drift = abs(run["energy"][-1] - run["energy"][0]) / run["energy"][0]
    >>> bool(drift < 1e-12)
    True
    """
    p = cm.parameters() if p is None else np.asarray(p, float)
    u = np.zeros(cm.nin) if u is None else np.asarray(u, float)
    t, xs = integrated(cm, x0, t_end, dt, stepper, u, p, rtol, atol)
    if not record:
        return {"t": t, "x": xs}
    cols, lost, flags = recorded(cm, t, xs, u, p, rtol=rtol, atol=atol)
    cm.last_events = lost
    if lost:            # never a run past its validity without a word
        warnings.warn(ValidityWarning(events.report(lost, flags, "samples")), stacklevel=3)
    return cols


def integrated(cm, x0, t_end: float, dt: float, stepper: str, u, p, rtol: float | None = None,
               atol: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(t, states) of a run with constant inputs u: the fixed-step stepper, or with ``rtol`` the
    error-controlled one sampled every dt. A step the C refuses raises :class:`RunFailed` holding
    the steps before it, the cause said for this model."""
    steps = steps_for(t_end, dt)
    if rtol is not None:
        xs, st, cm.last_stats = adaptive(cm, x0, t_end, dt, rtol, atol, u, p)
        stepper = "adaptive"
    else:
        xs, st = integrator(cm, stepper, p, u)(np.asarray(x0, float), steps, dt)
    if st:
        where = f"{stepper}_step from t = {(len(xs) - 1) * dt:g} s"
        raise RunFailed(where, st, np.arange(len(xs)) * dt, xs,
                        message=f"{where} returned status {st}: {status_text(st, cm.interface)}")
    return np.arange(steps + 1) * dt, xs


def recorded(cm, t, xs, u, p, friction: dict | None = None, rtol: float | None = None, atol: float | None = None,
             located: bool = True, rows=None) -> tuple[dict, list, np.ndarray]:
    """The run's table: (columns, the events that end the persistent-contact model's validity,
    the valid flag of every sample). The multipliers are computed once, for the validity and for
    the columns; ``u`` is one input vector or one row per sample (then ``located=False``: the first
    flagged sample is the event); ``rows``, the samples written (all by default), the flags being
    taken on every sample."""
    us = np.asarray(u, float)
    per_row = us.ndim == 2
    lams = [cm.dynamics(x, us[k] if per_row else us, p)[1] for k, x in enumerate(xs)]
    lost, flags = validity(cm, t, xs, friction, None if per_row else us, p, rtol, atol, lams=lams, located=located)
    rows = list(range(len(t))) if rows is None else list(rows)
    cols = record(cm, t[rows], xs[rows], us[rows] if per_row else us, p, lams=[lams[i] for i in rows])
    cols["valid"] = flags[rows]
    return cols, lost, flags


@dataclass
class Simulation:
    """A recorded run with constant inputs: its table, the events that end the persistent-contact
    model's validity and the flag of every sample, the event it was stopped at (if any), the step
    the C refused (None: none), the time it reached, the steps integrated and the seconds they took."""
    cols: dict
    lost: list
    flags: np.ndarray
    stopped: list
    failure: RunFailed | None
    end: float
    steps: int                        # steps taken: to the stop, the failure or the end
    seconds: float
    planned: int = 0                  # steps the run was asked for


def simulation(cm, x0, t_end: float, dt: float, stepper: str, u, p, rtol: float | None = None,
               atol: float | None = None, stop_at=(), friction: dict | None = None, every: int = 1) -> Simulation:
    """What ``mmsgen simulate`` computes: the run integrated (a step the C refuses keeps the steps
    before it, and the failure), ended at the first event of ``stop_at`` (parsed EventSpecs, located
    to ~1e-12 s; the event's state is the last row), then recorded every ``every`` samples (and at
    the stop), with the validity over every sample."""
    import time
    t0 = time.perf_counter()
    try:
        t, xs = integrated(cm, x0, t_end, dt, stepper, u, p, rtol, atol)
        failure = None
    except RunFailed as exc:          # the steps before the failure are kept, and the cause
        t, xs, failure = exc.t, exc.xs, exc
    seconds = time.perf_counter() - t0
    planned = max(int(round(t_end / dt)), 0)       # what the run was asked for (outputs, with rtol)
    stopped = locate_events(cm, t, xs, list(stop_at), friction, u, p, rtol, atol) if stop_at and len(t) > 1 else []
    if stopped:                       # the run ends at the first event: its state is the last row
        ev = stopped[0]
        keep = int(np.searchsorted(t, ev.t, side="left"))
        t, xs = np.append(t[:keep], ev.t), np.vstack([xs[:keep], ev.state])
        failure = None
    steps = len(t) - 1                # the event's partial step counts as one
    rows = list(range(0, len(t), every)) + ([len(t) - 1] if stopped and (len(t) - 1) % every else [])
    cols, lost, flags = recorded(cm, t, xs, u, p, friction, rtol, atol, rows=rows)
    return Simulation(cols, lost, flags, stopped, failure, float(t[-1]), steps, seconds, planned)


def balance(cm, cols: dict, u, p) -> tuple[str, float, float]:
    """(what is measured, its value, the largest holonomic residual) of a recorded run: the energy
    drift, or with torques or dampers at work the balance |E - E0 - W| of the energy against their
    work W, relative to the larger of |E0| and |W|."""
    E = cols["energy"]
    W = input_work(cm, cols, u, p)
    hol = max((float(np.max(np.abs(cols[h]))) for h in cm.interface.holonomic), default=0.0)
    value = float(np.max(np.abs(E - E[0] - W)) / max(abs(E[0]), float(np.max(np.abs(W))), 1e-300))
    what = "energy drift" if not np.any(W) else "energy balance |E - E0 - work of torques and dampers|"
    return what, value, hol


def scenario_run(cm, scenario, p) -> tuple[dict, list, np.ndarray, float]:
    """A scenario run entirely in C (its input laws and stepper, ``<prefix>_simulate``), recorded:
    (columns with each contact's force in the ground frame, validity events, flags, seconds the C
    took)."""
    import time
    x0 = cm.initial_state(scenario.initial, p)
    t0 = time.perf_counter()
    t, xs, us = run_scenario(cm, x0, scenario.duration, scenario.step, scenario.stepper, p)
    elapsed = time.perf_counter() - t0
    cols, lost, flags = recorded(cm, t, xs, us, p, located=False)
    cols.update(ground_forces(cols, cm.interface.ground_up, cm.interface.ground_forward))
    return cols, lost, flags, elapsed


def written(path, cm, p, cols: dict, force: bool = False) -> dict:
    """Write the run's table and its description (:mod:`.tables`); the description is returned."""
    description = run_description(cm, p)
    write_csv(path, cols, description, force=force)
    return description


def friction_coefficients(cm, overrides: dict | None = None) -> dict:
    """Coulomb coefficient of each contact that has one: the model's, then ``overrides``
    (contact name -> mu; the key '*' gives every contact)."""
    out = {c.name: c.friction for c in cm.model.contacts if c.friction is not None}
    names = [c.name for c in cm.model.contacts]
    for k, mu in (overrides or {}).items():
        if k != "*" and k not in names:
            raise UsageError(f"unknown contact '{k}' for --friction (contacts: {', '.join(names)})")
        if not (mu > 0 and np.isfinite(mu)):
            raise UsageError(f"friction of '{k}' must be a positive number, not {mu:g}")
    given = overrides or {}
    if "*" in given:
        out.update({n: float(given["*"]) for n in names})
    out.update({k: float(v) for k, v in given.items() if k != "*"})
    return out


def locate_events(cm, t, xs, specs, friction=None, u=None, p=None, rtol=None, atol=None) -> list:
    """The events of ``specs`` ('liftoff', 'slip', 'roll=1', '|roll|=1' or EventSpec) on the run
    (t, xs), each located to ~1e-12 s by re-integrating from the sample before it (mmsgen.runtime.events)."""
    p = cm.parameters() if p is None else p
    friction = friction_coefficients(cm) if friction is None else friction
    parsed = []
    for sp_ in specs:
        try:
            parsed.append(sp_ if isinstance(sp_, events.EventSpec) else events.parse(sp_, cm.outputs, friction))
        except events.EventError as e:
            raise UsageError(str(e)) from None
    return events.locate(cm, np.asarray(t), np.asarray(xs), parsed, friction, p, u, rtol, atol)


def validity(cm, t, xs, friction: dict | None = None, u=None, p=None, rtol: float | None = None,
             atol: float | None = None, lams=None, located: bool = True) -> tuple[list, np.ndarray]:
    """(events that end the persistent-contact model's validity, flag per sample: 1 valid):
    a normal force reaching zero (lift-off) or, with friction coefficients, a contact force
    leaving its cone (slip). ``lams``: the multipliers at the samples, if already computed;
    ``located=False`` for inputs that vary in time (the first flagged sample is the event)."""
    p = cm.parameters() if p is None else p
    friction = friction_coefficients(cm) if friction is None else friction
    return events.validity(cm, np.asarray(t), np.asarray(xs), friction, p, u, lams=lams, rtol=rtol, atol=atol,
                           located=located)


def record(cm, t, xs, u, p, lams=None) -> dict:
    """The CSV's columns at the states xs; ``lams``: their multipliers, if already computed."""
    cols = {"t": t}
    for i, nm in enumerate(cm.states):
        cols[nm] = xs[:, i]
    us = np.asarray(u, float)
    us = np.broadcast_to(us, (len(xs), cm.nin)) if us.ndim == 1 else us
    for i, nm in enumerate(cm.interface.inputs):
        cols[nm] = us[:, i]
    energies, holonomic, velocity, multipliers, outputs = [], [], [], [], []
    for k, (x, uk) in enumerate(zip(xs, us)):
        energies.append(cm.energy(x, p))
        h, v = cm.residuals(x, p)
        holonomic.append(h)
        velocity.append(v)
        multipliers.append(cm.dynamics(x, uk, p)[1] if lams is None else lams[k])
        outputs.append(cm.named_outputs(x, p))
    E, H, V, L, Y = (np.array(a) for a in (energies, holonomic, velocity, multipliers, outputs))
    cols["energy"] = E[:, 2]
    cols["kinetic"] = E[:, 0]
    cols["potential"] = E[:, 1]
    for i, nm in enumerate(cm.interface.holonomic):
        cols[nm] = H[:, i]
    for i, nm in enumerate(cm.interface.velocity_rows):
        cols[nm] = V[:, i]
    for i, nm in enumerate(cm.interface.lambdas):
        cols[nm] = L[:, i]
    if cm.model.contacts and len(xs):
        N = np.array([events.contact_forces(cm, x, lam)[0] for x, lam in zip(xs, L)])
        for i, c in enumerate(cm.model.contacts):
            cols[f"normal_{c.name}"] = N[:, i]
    for i, nm in enumerate(cm.outputs):
        if nm not in cols:
            cols[nm] = Y[:, i]
    return cols


def input_work(cm, cols: dict, u, p) -> np.ndarray:
    """The work done since t = 0 by the joint torques u and the joint dampers (which only take
    energy out), sum_j int (u_j - c_j rdot_j) rdot_j dt, by cumulative Simpson's rule over the
    recorded samples: the balance E(t) - E(0) - W(t) is then zero up to the stepper's error."""
    from scipy.integrate import cumulative_simpson
    import sympy as sp
    t = np.asarray(cols["t"], float)
    model = cm.model
    values = model.substitutions({q.name: float(v) for q, v in zip(model.parameters, p)})
    us = np.broadcast_to(np.asarray(u, float), (len(t), cm.nin)) if np.ndim(u) == 1 else np.asarray(u, float)
    power = np.zeros(len(t))
    for k, b in enumerate(model.bodies[1:]):
        rate = np.asarray(cols[b.joint.rate], float)
        c = float(sp.sympify(b.joint.damping).xreplace(values))
        power += (us[:, k] - c * rate) * rate
    if len(t) < 3:
        return np.concatenate([[0.0], np.cumsum(np.diff(t) * (power[1:] + power[:-1]) / 2)])
    return cumulative_simpson(power, x=t, initial=0.0)


def describe_state(cm, x, p) -> str:
    """Where a state is, in the user's terms: the reference body's roll and pitch, and the joint
    coordinates."""
    try:
        y = dict(zip(cm.outputs, cm.named_outputs(x, p)))
    except StatusError:
        y = {}
    parts = [f"{k} {y[k]:.3g} rad" for k in ("roll", "pitch") if k in y]
    n = cm.model.n_joints
    parts += [f"{c} {v:.3g}" for c, v in zip(cm.interface.coordinates, x[7:7 + n])]
    fallen = " (it has fallen: roll beyond 1 rad)" if abs(y.get("roll", 0.0)) > 1.0 else ""
    return ", ".join(parts) + fallen
