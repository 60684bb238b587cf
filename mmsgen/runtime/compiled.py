"""The generated C of one model, called from numpy: cffi marshalling over the model's typed
:class:`~mmsgen.core.interface.Interface` and nothing else. Arrays cross in the C's real type and
come back as float64; a status other than OK raises :class:`~mmsgen.core.errors.StatusError`.

What is computed with these calls lives in its own module: initial states (:mod:`.initial`),
integration (:mod:`.integrate`), the run pipeline (:mod:`.run`), the validity events
(:mod:`.events`); the methods of the same names here are one-line conveniences over them, kept as
the Python API documents them.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from mmsgen.core import layout
from mmsgen.core.errors import StatusError, UsageError
from mmsgen.core.interface import OK, UNDERACTUATED, Interface
from mmsgen.model.schema import Model
from mmsgen.runtime import initial, integrate, run
from mmsgen.runtime.build import build



class CompiledModel:
    """The generated C of one model, callable with numpy arrays.

    Every method that takes parameters ``p`` takes the full parameter vector (:meth:`parameters`)
    and fills the C's workspace from it (cached per value). A status other than OK from the C raises
    :class:`StatusError`. States are laid out as the header says (``states`` names them): the
    quaternion (w, x, y, z), the position, the joint coordinates, the independent velocities, then
    the dependent ones.

    Attributes
    ----------
    nx, nin, np : int
        Sizes of the state, the inputs and the parameters.
    states, outputs, param_names : list of str
        Names of the state's entries, of the named outputs and of the parameters.
    interface : Interface
        The model's C interface, typed (sizes, index names, signatures, operation counts).
    meta : dict
        The same as the generation's ``meta.json`` holds it.
    """

    def __init__(self, gen, module, model: Model | None = None):
        self.gen, self.meta, self.module = gen, gen.meta, module
        self.interface = gen.interface if hasattr(gen, "interface") else Interface.from_json(gen.meta)
        self.ffi, self.lib = module.ffi, module.lib
        self.model = model
        self.prefix = gen.prefix
        sizes = self.interface.sizes
        self.nx, self.nin, self.np = sizes.nx, sizes.nin, sizes.np
        self.states, self.outputs = list(self.interface.states), list(self.interface.outputs)
        self.param_names = self.interface.param_names
        self.last_events: list = []           # the validity events of the last recorded simulate (ValidityWarning)
        self.last_stats = (0, 0, 0)     # (accepted, rejected, rhs evaluations) of the last adaptive simulate
        self._workspaces: dict = {}
        self.evaluations = 0     # rhs evaluations made through this object (rows, stepper stages)
        self._scale_fn: Any = None    # the speed's scale as a function of p (speed_scale), parsed once
        # the C's real type (mmsgen generate --real): arrays cross in it, results come back as float64
        self.real = self.interface.real
        self.dtype = np.dtype(np.float32 if self.real == "float" else np.float64)

    # -- the C's functions ---------------------------------------------------------------------------
    def parameters(self, overrides: dict | None = None) -> np.ndarray:
        """The parameter vector: the model's defaults, with ``overrides`` (name -> value) set.

        Examples
        --------
        >>> cm = open_model("models/rolling_disc.yaml")
        >>> p = cm.parameters({"m": 2.0})
        >>> float(p[cm.param_names.index("m")])
        2.0
        """
        p = np.zeros(self.np)
        self._call_raw("default_parameters", None, p)
        for name, value in (overrides or {}).items():
            if name not in self.param_names:
                raise UsageError(f"unknown parameter '{name}' (parameters: {', '.join(self.param_names)})")
            p[self.param_names.index(name)] = float(value)
        return p

    def speed_scale(self, p=None) -> float:
        """k in 'forward speed = k x the speed velocity' (1 unless the model gives a scale, such as a
        wheel radius), at the parameters p."""
        text = self.interface.speed_scale
        if text == "1":
            return 1.0
        if self._scale_fn is None:      # parsed once: eig calls this at every speed
            import sympy as sp
            from mmsgen.model.expr import float_value, parse_expr
            symbols = {nm: sp.Symbol(nm, real=True) for nm in self.param_names}
            derived = []
            for name, text_d in self.interface.derived:    # the scale may name derived quantities
                derived.append((sp.Symbol(name, real=True), parse_expr(text_d, symbols)))
                symbols[name] = derived[-1][0]
            scale = parse_expr(text, symbols)

            def value(pv):
                values = {symbols[nm]: float(v) for nm, v in zip(self.param_names, pv)}
                for sym, e in derived:
                    values[sym] = float_value(e, values)
                return float_value(scale, values)
            self._scale_fn = value
        return float(self._scale_fn(list(map(float, self.parameters() if p is None else p))))

    def workspace(self, p) -> np.ndarray:
        """The parameter workspace of ``<prefix>_prepare`` for the parameters p (cached per value)."""
        p = np.ascontiguousarray(p, dtype=float)
        key = p.tobytes()
        pw = self._workspaces.get(key)
        if pw is None:
            pw = np.zeros(self.interface.sizes.npw)
            st = self._call_raw("prepare", [p], pw, check=False)
            if st:
                raise self._refused_parameters(p, st)
            if len(self._workspaces) > 64:
                self._workspaces.clear()
            self._workspaces[key] = pw
        return pw

    def _refused_parameters(self, p, st) -> StatusError:
        """What <prefix>_prepare refused, in the user's terms: the parameters that differ from the
        model's defaults, and the first physical condition that fails with them."""
        changed = {nm: float(v) for nm, v, d in zip(self.param_names, p, self.parameters()) if float(v) != float(d)}
        given = ", ".join(f"{k} = {v:g}" for k, v in changed.items()) or "the defaults"
        why = ""
        try:
            from mmsgen.model.validity import failing
            bad = failing(self.model, self.model.values(changed)) if self.model is not None else []
            if bad:
                why = f": {str(bad[0])[:160]} is not positive"
        except (ValueError, ZeroDivisionError, OverflowError):
            pass
        return StatusError("prepare", st, message=f"the parameters are not physical with {given}{why}")

    def _ptr(self, a, ctype=None):
        return self.ffi.from_buffer(ctype or f"{self.real}[]", a)

    def _real(self, a) -> np.ndarray:
        """``a`` as a contiguous array of the C's real type (no copy when it already is one)."""
        return np.ascontiguousarray(a, dtype=self.dtype)

    def _call(self, name, fn_args, *outs, check=True):
        """Call a model function; its last input is the parameter vector p (turned into pw)."""
        if fn_args:
            fn_args = list(fn_args[:-1]) + [self.workspace(fn_args[-1])]
        return self._call_raw(name, fn_args, *outs, check=check)

    def _call_raw(self, name, fn_args, *outs, check=True):
        f = getattr(self.lib, f"{self.prefix}_{name}")
        args = [self._ptr(self._real(a)) for a in (fn_args or [])]
        real_outs = [o if o.dtype == self.dtype else np.zeros(o.shape, self.dtype) for o in outs]
        st = f(*args, *[self._ptr(o) for o in real_outs])
        for o, r in zip(outs, real_outs):
            if r is not o:
                o[...] = r
        if check and st:
            raise StatusError(name, st)
        return st

    def batch(self, name: str, rows, pw) -> tuple[list[np.ndarray], np.ndarray]:
        """``<prefix>_<name>_batch`` over the rows of each input: ``rows`` holds one array per input
        before pw, either (n, size) or one row (size,) shared by all; ``pw`` is one workspace (shared)
        or (n, NPW). Returns (one (n, size) array per output, the (n,) status codes)."""
        if name not in self.interface.batched:
            raise UsageError(f"{name} has no batch entry point")
        f = self.interface.function(name)
        arrays = [self._real(a) for a in list(rows) + [pw]]
        n = max([len(a) for a in arrays if a.ndim == 2], default=1)
        args = []
        for a in arrays:
            args += [self._ptr(a if a.size else np.zeros(1, self.dtype)), a.shape[1] if a.ndim == 2 else 0]
        outs = [np.zeros((n, max(size, 1)), self.dtype) for _, size in f.outputs]
        status = np.zeros(n, dtype=np.intc)
        getattr(self.lib, f"{self.prefix}_{name}_batch")(n, *args, *[self._ptr(o) for o in outs],
                                                          self.ffi.from_buffer("int[]", status))
        if name == "rhs":
            self.evaluations += n
        return [o[:, :size].astype(float) for o, (_, size) in zip(outs, f.outputs)], status

    def rhs_batch(self, X, u=None, p=None) -> tuple[np.ndarray, np.ndarray]:
        """State derivatives at the rows of X (one parameter vector p, inputs u shared or per row)."""
        u = np.zeros(self.nin) if u is None else u
        (xd,), status = self.batch("rhs", [X, u], self.workspace(self.parameters() if p is None else p))
        return xd, status

    def rhs(self, x, u, p) -> np.ndarray:
        """The state's rate xdot = f(x, u) (``<prefix>_rhs``): the reduced dynamics (13)-(16) and the
        reconstruction (14)."""
        out = np.zeros(self.nx)
        self.evaluations += 1
        self._call("rhs", [x, u, p], out)
        return out

    def dynamics(self, x, u, p) -> tuple[np.ndarray, np.ndarray]:
        """(xdot, lambda): the state's rate and the Lagrange multipliers of (9), the constraint
        forces, named by ``interface.lambdas``."""
        xd, lam = np.zeros(self.nx), np.zeros(self.interface.sizes.nlambda)
        self._call("dynamics", [x, u, p], xd, lam)
        return xd, lam

    def jacobian(self, x, u, p) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) = (d xdot/dx, d xdot/du) from the emitted exact Jacobian (generate with jacobians=True)."""
        A, B = np.zeros(self.nx * self.nx), np.zeros(self.nx * self.nin)
        self._call("jacobian", [x, u, p], A, B)
        return A.reshape(self.nx, self.nx), B.reshape(self.nx, self.nin)

    def output_jacobian(self, x, u, p) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(d y / d x, d energy / d x, d lambda / d x, d lambda / d u): the exact Jacobians of the
        named outputs, the energy and the multipliers (``<prefix>_output_jacobian``; generate with
        jacobians=True), what an FMU's directional derivatives are built on."""
        if not hasattr(self.lib, f"{self.prefix}_output_jacobian"):
            raise UsageError(f"{self.prefix} has no output Jacobians: generate it with jacobians=True "
                             "(mmsgen generate --jacobians)")
        sz = self.interface.sizes
        Y, E = np.zeros(sz.ny * self.nx), np.zeros(3 * self.nx)
        L, Lu = np.zeros(sz.nlambda * self.nx), np.zeros(max(sz.nlambda * self.nin, 1))
        self._call("output_jacobian", [x, self._inputs(u), p], Y, E, L, Lu)
        return (Y.reshape(sz.ny, self.nx), E.reshape(3, self.nx), L.reshape(sz.nlambda, self.nx),
                Lu[:sz.nlambda * self.nin].reshape(sz.nlambda, self.nin))

    def abm_history(self):
        """A fresh history of the predictor-corrector (``<prefix>_abm_state``, initialised), for
        :meth:`abm_step` and :meth:`step_jacobian`."""
        s = self.ffi.new(f"{self.prefix}_abm_state *")
        getattr(self.lib, f"{self.prefix}_abm_init")(s)
        return s

    def abm_step(self, history, x, u, p, h: float) -> np.ndarray:
        """One step of the predictor-corrector from x (``<prefix>_abm_step``), its history updated."""
        xn = np.zeros(self.nx, self.dtype)
        st = getattr(self.lib, f"{self.prefix}_abm_step")(
            history, self._ptr(self._real(x)), self._ptr(self._real(self._inputs(u))),
            self._ptr(self._real(self.workspace(p))), h, self._ptr(xn))
        if st:
            raise StatusError("abm_step", st)
        return xn.astype(float)

    def step_jacobian(self, x, u, p, h: float, stepper: str = "rk4", history=None):
        """(x_next, Ad, Bd): one fixed step of ``stepper`` from x with the inputs u held, and its exact
        derivatives Ad = d x_next / d x (NX x NX), Bd = d x_next / d u (NX x NIN), projection
        included (``<prefix>_rk4_step_jacobian``, ``<prefix>_abm_step_jacobian``; docs/control.md).
        For "abm", ``history`` (from :meth:`abm_history`, advanced by :meth:`abm_step`) is read,
        not changed: the derivative holds the earlier steps' rates fixed. The model must be
        generated with ``jacobians=True``."""
        if stepper not in ("rk4", "abm"):
            raise UsageError(f"unknown stepper '{stepper}' (rk4, abm)")
        name = f"{self.prefix}_{stepper}_step_jacobian"
        if not hasattr(self.lib, name):
            raise UsageError(f"{self.prefix} has no step Jacobians: generate it with jacobians=True "
                             "(mmsgen generate --jacobians)")
        if stepper == "abm" and history is None:
            raise UsageError("the predictor-corrector's step Jacobian needs its history (abm_history, abm_step)")
        xn, Ad, Bd = np.zeros(self.nx, self.dtype), np.zeros(self.nx * self.nx, self.dtype), \
            np.zeros(self.nx * max(self.nin, 1), self.dtype)
        args = [self._ptr(self._real(x)), self._ptr(self._real(self._inputs(u))),
                self._ptr(self._real(self.workspace(p))), h, self._ptr(xn), self._ptr(Ad), self._ptr(Bd)]
        st = getattr(self.lib, name)(*([history] if stepper == "abm" else []), *args)
        if st:
            raise StatusError(f"{stepper}_step_jacobian", st)
        return (xn.astype(float), Ad.reshape(self.nx, self.nx).astype(float),
                Bd[:self.nx * self.nin].reshape(self.nx, self.nin).astype(float))

    def _inputs(self, u) -> np.ndarray:
        """The input vector as the C reads it (one entry even where the model has none)."""
        u = np.zeros(0) if u is None else np.asarray(u, dtype=float).ravel()
        if u.size != self.nin:
            raise UsageError(f"u has {u.size} entries; the model has {self.nin} inputs")
        return u if self.nin else np.zeros(1)

    def energy(self, x, p) -> np.ndarray:
        """(kinetic, potential, total) energy in J; potential counts gravity and joint springs."""
        e = np.zeros(3)
        self._call("energy", [x, p], e)
        return e

    def residuals(self, x, p) -> tuple[np.ndarray, np.ndarray]:
        """(holonomic, velocity) residuals: contact heights and couplings (``interface.holonomic``),
        and C v of (10) (``interface.velocity_rows``); both zero on a consistent state."""
        h, v = np.zeros(self.interface.sizes.nhol), np.zeros(self.interface.sizes.nlambda)
        self._call("residuals", [x, p], h, v)
        return h, v

    def holonomic_jacobian(self, x, p) -> tuple[np.ndarray, np.ndarray]:
        """(holonomic residuals, their derivatives along the free coordinates: NHOL x NFREE). Above
        64 velocities the derivatives are central differences in the C (steps of 1e-5 along the
        projection's own moves, accurate to about 1e-10 relative), not derived."""
        nh, nf = self.interface.sizes.nhol, self.interface.sizes.nfree
        h, J = np.zeros(nh), np.zeros(max(nh * nf, 1))
        self._call("holonomic_jacobian", [x, p], h, J)
        return h, J[:nh * nf].reshape(nh, nf)

    def mass_matrix(self, x, p) -> np.ndarray:
        """The reduced mass matrix M(q) of M nu_dot = f + B u (``<prefix>_mass_matrix``, H^T M H of
        eq. 15), NV x NV, over the independent velocities in the state's order."""
        nv = self.interface.sizes.nv
        M = np.zeros(nv * nv)
        self._call("mass_matrix", [x, p], M)
        return M.reshape(nv, nv)

    def bias(self, x, p) -> np.ndarray:
        """The reduced forcing f(q, nu) of M nu_dot = f + B u (``<prefix>_bias``, eq. 16 at u = 0)."""
        f = np.zeros(self.interface.sizes.nv)
        self._call("bias", [x, p], f)
        return f

    def input_map(self, x, p) -> np.ndarray:
        """The input map B(q) of M nu_dot = f + B u (``<prefix>_input_map``), NV x NIN."""
        nv = self.interface.sizes.nv
        B = np.zeros(max(nv * self.nin, 1))
        self._call("input_map", [x, p], B)
        return B[:nv * self.nin].reshape(nv, self.nin)

    def inverse_dynamics(self, x, nud, p) -> tuple[np.ndarray, np.ndarray, bool]:
        """(u, residual, reached): the joint torques for the wanted accelerations ``nud`` of the
        independent velocities (``<prefix>_inverse_dynamics``: least squares of B u = M nud - f),
        the part of nud they cannot produce, and whether they produce it all (False for an
        under-actuated vehicle asked for what its torques cannot do)."""
        nv = self.interface.sizes.nv
        nud = np.asarray(nud, float)
        if nud.shape != (nv,):            # the C reads NV entries: never past the array
            raise UsageError(f"nud has shape {nud.shape}: one acceleration per independent velocity "
                             f"({', '.join(self.interface.independent)}) is wanted")
        u = np.zeros(max(self.nin, 1))
        residual = np.zeros(nv)
        st = self._call("inverse_dynamics", [x, nud, p], u, residual, check=False)
        if st not in (OK, UNDERACTUATED):
            raise StatusError("inverse_dynamics", st)
        return u[:self.nin], residual, st == OK

    def _contact_names(self) -> list:
        if self.model is None:
            raise UsageError("the contacts' names come from the model: compile with the model (api.compile(gen, model))")
        return [c.name for c in self.model.contacts]

    def contact_forces(self, x, u, p) -> tuple[np.ndarray, np.ndarray]:
        """(normal, tangential): the ground force on each contact (N) in the model file's order, from
        the multipliers (``<prefix>_contact_forces``); a normal force below zero pulls on the ground."""
        n = len(self._contact_names())
        if n == 0:
            return np.zeros(0), np.zeros(0)
        normal, tangential = np.zeros(n), np.zeros(n)
        self._call("contact_forces", [x, self._inputs(u), p], normal, tangential)
        return normal, tangential

    def contacts_valid(self, x, u, p, mu=None) -> np.ndarray:
        """Per contact, 1 while the persistent-contact model holds there (it pushes; given its Coulomb
        coefficient in ``mu``, a sequence or ``{contact: mu}``, it keeps within its cone), 0 where it
        would lift off or slip, -1 where it is not judged (a redundant set of contacts):
        ``<prefix>_contacts_valid``."""
        names = self._contact_names()
        if not names:
            return np.zeros(0, dtype=int)
        if isinstance(mu, dict):
            unknown = sorted(set(mu) - set(names))
            if unknown:
                raise UsageError(f"unknown contact '{unknown[0]}' (contacts: {', '.join(names)})")
            mu = [mu.get(nm, -1.0) for nm in names]
        valid = np.zeros(len(names), dtype=np.intc)
        args = [self._ptr(self._real(a)) for a in (x, self._inputs(u), self.workspace(p))]
        mu_ptr = self.ffi.NULL if mu is None else self._ptr(self._real(np.asarray(mu, float).reshape(len(names))))
        st = getattr(self.lib, f"{self.prefix}_contacts_valid")(*args, mu_ptr, self.ffi.from_buffer("int[]", valid))
        if st:
            raise StatusError("contacts_valid", st)
        return valid.astype(int)

    def named_outputs(self, x, p) -> np.ndarray:
        """The named outputs at x (``outputs`` names them): yaw, roll, pitch in Meijaard's
        convention, the contact angles, and the model file's outputs."""
        y = np.zeros(self.interface.sizes.ny)
        self._call("outputs", [x, p], y)
        return y

    def project(self, x, p) -> np.ndarray:
        """x on the contact manifold (``<prefix>_project``): the quaternion normalised, Newton on the
        holonomic constraints over the free coordinates, then the velocity constraints."""
        out = np.zeros(self.nx)
        self._call("project", [x, p], out)
        return out

    def complete(self, x, p) -> np.ndarray:
        """x with the dependent velocities that its independent ones give (eq. 11)."""
        out = np.zeros(self.nx)
        self._call("complete", [x, p], out)
        return out

    @property
    def independent_slice(self) -> slice:
        """Where the independent velocities nu sit in the state."""
        return layout.velocities(len(self.interface.coordinates), self.interface.sizes.nv)

    @property
    def dependent_slice(self) -> slice:
        """Where the dependent velocities v_D sit in the state (last)."""
        return layout.dependent_velocities(len(self.interface.coordinates), self.interface.sizes.nv)

    def state(self, **values) -> np.ndarray:
        """A raw state: the identity quaternion, zeros, and ``values`` (state name -> value) set;
        not projected on the contacts (:meth:`initial_state` gives a consistent one)."""
        x = np.zeros(self.nx)
        x[layout.QUAT.start] = 1.0           # the identity quaternion
        for k, v in values.items():
            x[self.states.index(k)] = v
        return x

    @staticmethod
    def raise_status(function: str, status: int) -> None:
        """Raise the StatusError of a C function's status."""
        raise StatusError(function, status)

    # -- what is computed with them, each in its module (kept here as the Python API documents it) ----
    def followers(self) -> list:
        return initial.followers(self)

    def initial_names(self) -> set:
        return initial.initial_names(self)

    def initial_init(self, values: dict | None = None) -> np.ndarray:
        return initial.initial_init(self, values)

    def initial_state(self, values: dict | None = None, p=None) -> np.ndarray:
        return initial.initial_state(self, values, p)

    def start_state(self, values: dict, p) -> np.ndarray:
        return initial.start_state(self, values, p)

    def initial_adjustments(self, values: dict, x, p=None) -> list[str]:
        return initial.initial_adjustments(self, values, x, p)

    def integrator(self, stepper: str = "rk4", p=None, u=None):
        return integrate.integrator(self, stepper, p, u)

    def adaptive(self, x0, t_end: float, dt_out: float, rtol: float, atol: float | None = None, u=None, p=None,
                 h0: float = 0.0) -> tuple[np.ndarray, int, tuple[int, int, int]]:
        return integrate.adaptive(self, x0, t_end, dt_out, rtol, atol, u, p, h0)

    def run_scenario(self, x0, t_end: float, dt: float, stepper: str = "abm",
                     p=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return integrate.run_scenario(self, x0, t_end, dt, stepper, p)

    def simulate(self, x0, t_end: float, dt: float, stepper: str = "rk4", u=None, p=None, record: bool = True,
                 rtol: float | None = None, atol: float | None = None) -> dict:
        return run.simulate(self, x0, t_end, dt, stepper, u, p, record, rtol, atol)

    def friction(self, overrides: dict | None = None) -> dict:
        return run.friction_coefficients(self, overrides)

    def locate_events(self, t, xs, specs, friction=None, u=None, p=None, rtol=None, atol=None) -> list:
        return run.locate_events(self, t, xs, specs, friction, u, p, rtol, atol)

    def validity(self, t, xs, friction: dict | None = None, u=None, p=None, rtol: float | None = None,
                 atol: float | None = None, lams=None, located: bool = True) -> tuple[list, np.ndarray]:
        return run.validity(self, t, xs, friction, u, p, rtol, atol, lams, located)

    def record(self, t, xs, u, p, lams=None) -> dict:
        return run.record(self, t, xs, u, p, lams)


# the conveniences carry their module's documentation
for _name, _function in (("followers", initial.followers), ("initial_names", initial.initial_names),
                         ("initial_init", initial.initial_init), ("initial_state", initial.initial_state),
                         ("start_state", initial.start_state), ("initial_adjustments", initial.initial_adjustments),
                         ("integrator", integrate.integrator), ("adaptive", integrate.adaptive),
                         ("run_scenario", integrate.run_scenario), ("simulate", run.simulate),
                         ("friction", run.friction_coefficients), ("locate_events", run.locate_events),
                         ("validity", run.validity), ("record", run.record)):
    getattr(CompiledModel, _name).__doc__ = _function.__doc__


def compile(gen, model: Model | None = None) -> CompiledModel:  # noqa: A001 - the verb users expect
    """Build the generated C with cffi (cached by content hash) and wrap it for numpy.

    Parameters
    ----------
    gen : Generated
        From :func:`mmsgen.codegen.generate.generate`.
    model : Model, optional
        The model it was generated from: needed by :meth:`CompiledModel.initial_state`, the events
        and the CSV's columns (:func:`mmsgen.api.open_model` passes it).

    Returns
    -------
    CompiledModel
    """
    module = build(gen.directory, gen.meta)
    return CompiledModel(gen, module, model)
