"""Integration with the emitted steppers: fixed steps (RK4, the paper's Adams-Bashforth-Moulton
predictor-corrector) and error-controlled steps (Dormand-Prince 5(4) with dense output) in one C
call each, and a scenario's input laws with its stepper (``<prefix>_simulate``)."""
from __future__ import annotations

import numpy as np

from mmsgen.core.errors import StatusError, UsageError


def steps_for(t_end: float, dt: float, names: tuple = ("t_end", "dt")) -> int:
    """The number of fixed steps of ``dt`` that end exactly at ``t_end``; a UsageError when dt does
    not divide it (a run never ends anywhere but where it was asked to), which names the two as
    ``names`` says (the CLI's flags, or the Python arguments) and suggests a round step that does."""
    n = t_end / dt
    k = int(round(n))
    if k < 1 or abs(n - k) > 1e-9 * max(1.0, n):
        duration, step = names
        raise UsageError(f"{step} {dt:g} does not divide {duration} {t_end:g} ({n:.4g} steps): the run would not end "
                         f"at {t_end:g} s; use for example {step} {dividing_step(t_end, dt):g}")
    return k


def dividing_step(t_end: float, dt: float) -> float:
    """A round step at most dt that divides t_end (1, 2, 2.5 or 5 times a power of ten), else the
    largest t_end / k below dt."""
    import math
    if dt > 0 and t_end > 0:
        top = math.floor(math.log10(dt))
        for e in range(top, top - 4, -1):
            for m in (5.0, 2.5, 2.0, 1.0):
                c = float(f"{m}e{e}")
                n = t_end / c
                if c <= dt * (1 + 1e-12) and abs(n - round(n)) <= 1e-9 * max(1.0, n):
                    return c
    return t_end / max(math.ceil(t_end / dt), 1) if dt > 0 else t_end


def integrator(cm, stepper: str = "rk4", p=None, u=None):
    """run(x, steps, h) -> (states, status): x and the states of up to ``steps`` steps of the
    emitted stepper with constant inputs, in one call of ``<prefix>_integrate``; on a status other
    than OK the states stop at the last good one. The predictor-corrector's history carries
    over from call to call (it lives in the returned closure)."""
    if stepper not in ("rk4", "abm"):
        raise UsageError(f"unknown stepper '{stepper}' (rk4, abm)")
    p = cm.parameters() if p is None else np.asarray(p, float)
    u = cm._real(np.zeros(max(cm.nin, 1)) if u is None else u)
    pw = cm._real(cm.workspace(p))
    integrate = getattr(cm.lib, f"{cm.prefix}_integrate")
    abm = cm.ffi.new(f"{cm.prefix}_abm_state *")
    getattr(cm.lib, f"{cm.prefix}_abm_init")(abm)
    pu, pp, done = cm._ptr(u), cm._ptr(pw), cm.ffi.new("int *")

    def run(x, steps, h):
        xs = np.zeros((steps + 1, cm.nx), cm.dtype)
        xs[0] = x
        before = abm.count if abm.h == h else 0
        st = integrate(abm, cm._ptr(xs), pu, pp, h, steps, 1 if stepper == "abm" else 0, cm._ptr(xs), done)
        n = done[0]
        startup = min(max(3 - before, 0), n)          # RK4 start-up steps of the predictor-corrector
        cm.evaluations += 4 * n if stepper == "rk4" else 5 * startup + 2 * (n - startup)
        return xs[:n + 1].astype(float), st
    return run


def adaptive(cm, x0, t_end: float, dt_out: float, rtol: float, atol: float | None = None, u=None, p=None,
             h0: float = 0.0) -> tuple[np.ndarray, int, tuple[int, int, int]]:
    """Error-controlled integration (``<prefix>_adaptive``, Dormand-Prince 5(4) with dense output):
    (states every dt_out from 0 to t_end, status, (accepted, rejected, rhs evaluations)); on a
    status other than OK the states stop at the last output written."""
    p = cm.parameters() if p is None else np.asarray(p, float)
    u = cm._real(np.zeros(max(cm.nin, 1)) if u is None else u)
    n = steps_for(t_end, dt_out)
    xs = np.zeros((n + 1, cm.nx), cm.dtype)
    h = cm.ffi.new(f"{cm.real} *", h0)
    done, stats = cm.ffi.new("int *"), cm.ffi.new("long[3]")
    st = getattr(cm.lib, f"{cm.prefix}_adaptive")(
        cm._ptr(cm._real(x0)), cm._ptr(u), cm._ptr(cm._real(cm.workspace(p))), 0.0, dt_out, n,
        rtol, rtol if atol is None else atol, h, cm._ptr(xs), done, stats)
    cm.evaluations += int(stats[2])
    return xs[:done[0] + 1].astype(float), st, (int(stats[0]), int(stats[1]), int(stats[2]))


def run_scenario(cm, x0, t_end: float, dt: float, stepper: str = "abm", p=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, states, inputs): the scenario's input laws and the stepper run in C
    (``<prefix>_simulate``; the module must be generated with the scenario)."""
    if not cm.interface.has_inputs:
        raise UsageError("this module was generated without a scenario")
    p = cm.parameters() if p is None else np.asarray(p, float)
    steps = int(round(t_end / dt))
    xs = np.zeros((steps + 1, cm.nx), cm.dtype)
    us = np.zeros((steps + 1, cm.nin), cm.dtype)
    done = cm.ffi.new("int *")
    f = getattr(cm.lib, f"{cm.prefix}_simulate")
    st = f(cm._ptr(cm._real(x0)), cm._ptr(cm._real(cm.workspace(p))), 0.0, dt, steps,
           1 if stepper == "abm" else 0, cm._ptr(xs), cm._ptr(us), done)
    if st:
        raise StatusError(f"simulate at step {done[0]} (t = {done[0] * dt:g})", st)
    return np.arange(steps + 1) * dt, xs.astype(float), us.astype(float)
