"""The Python API: load a model file, generate its C (cached), compile it, and call it with numpy.

Examples
--------
>>> from mmsgen import api
>>> model = api.load("models/bicycle_benchmark.yaml")
>>> gen = api.generate(model)                  # the C and its metadata, cached by content hash
>>> cm = api.compile(gen, model)               # the C built with cffi, wrapped for numpy
>>> x0 = cm.initial_state({"V0y": 4.6, "Omega0y": 0.5})
>>> run = cm.simulate(x0, t_end=1.0, dt=1e-3, stepper="rk4")
>>> round(float(run["t"][-1]), 6), len(run["t"])
(1.0, 1001)
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from . import layout
from .build import build, cache_dir
from .files import FileProblem, atomic_write, read_bounded, sha256, starts_with, write_files
from .codegen.emit import BATCHED, initial_values
from .model.loader import ModelError, load_model
from .model.schema import Model
from .model.validity import MAX_VALUE

PACKAGE = Path(__file__).resolve().parent


__all__ = ["load", "generate", "compile", "open_model", "check_parameters", "Generated", "CompiledModel",
           "ModelError", "UsageError", "StatusError", "RunFailed", "ValidityWarning", "write_csv"]


class UsageError(Exception):
    """A bad request from the user (unknown name, bad value): reported as one line, exit 2."""


def load(path: str | os.PathLike) -> Model:
    """Read and check a model file.

    Parameters
    ----------
    path : str or os.PathLike
        The model file (YAML; the format is in docs/models.md).

    Returns
    -------
    Model
        The checked model: the loader's checks, then the mobility condition (the constraints' rank
        at a generic configuration must leave motion and the declared independent velocities).

    Raises
    ------
    ModelError
        A bad file, located at file, line and field (``str(exc)`` is the one-line message).

    Examples
    --------
    >>> model = load("models/rolling_disc.yaml")
    >>> model.name, [c.name for c in model.contacts]
    ('rolling_disc', ['rim'])
    """
    from .partition import check_mobility
    model = load_model(path)
    check_mobility(model)
    return model


def load_text(text: str, path: str | os.PathLike) -> Model:
    """Check ``text`` as the model file ``path`` would be checked once written (:func:`load`),
    without writing ``path``: it is read from a private temporary copy of the same name, and an
    error names ``path`` and says that nothing was written. The model returned is for inspection
    (its ``source`` is gone once this returns)."""
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix="mmsgen-check-") as tmp:
        copy = Path(tmp) / path.name
        copy.write_text(text)
        try:
            return load(copy)
        except ModelError as exc:
            raise ModelError(str(path), exc.line, exc.column, exc.field,
                             f"{exc.message} (in the model that would be written; nothing was written)") from None


def check_parameters(model: Model, values: dict) -> None:
    """Parameter values (name -> number, e.g. from ``-p``) checked as the loader checks the file's
    own defaults: a UsageError for an unknown name or a value that is not a finite number, the
    loader's located ModelError (with the values named) for one that is not physical (a
    non-positive mass or radius, an inertia that is not positive definite or breaks the triangle
    inequality, negative gravity)."""
    import math
    known = {p.name for p in model.parameters}
    for name, value in values.items():
        if name not in known:
            raise UsageError(f"unknown parameter '{name}' (parameters: {', '.join(p.name for p in model.parameters)})")
        if not math.isfinite(float(value)):
            raise UsageError(f"parameter '{name}' = {value}: not finite")
    if not values:
        return
    given = ", ".join(f"{k}={v:g}" for k, v in values.items())
    try:
        checked = load_model(model.source, parameters=values)
    except ModelError as exc:
        raise ModelError(exc.file, exc.line, exc.column, exc.field, f"{exc.message} (with {given})") from None
    from .model.validity import failing
    bad = failing(checked, checked.values())      # what <prefix>_prepare would refuse: the same test in double
    if bad:
        raise checked.error(("parameters",), f"not physical in double precision with {given}: {str(bad[0])[:200]} "
                                             "is not positive (as <prefix>_prepare evaluates it)")


def generator_fingerprint() -> str:
    """Hash of the generator's own code and templates: a cached derivation is reused only by the
    generator that made it."""
    from .codegen.emit import TEMPLATES
    h = hashlib.sha256(__version__.encode())
    for root in (PACKAGE, TEMPLATES):
        for f in sorted(root.rglob("*")):
            if f.suffix in (".py", ".j2") and "__pycache__" not in f.parts:
                h.update(str(f.relative_to(root)).encode())
                h.update(f.read_bytes())
    return h.hexdigest()[:16]


def add_inputs_function(dyn, scenario):
    """The scenario's input laws as the emitted function <prefix>_inputs(t, x, pw, u)."""
    from .dynamics import Function
    from .scenario import TIME, input_laws
    laws = input_laws(scenario, dyn)
    dyn.symbol_names[TIME] = "t"
    dyn.functions["inputs"] = Function(
        "inputs", f"Input laws of scenario '{scenario.name}' (joint torques as functions of t and the state)",
        f"the laws of {Path(scenario.source).name}", ["t", "x", "p"], [("u", "NIN", laws, dyn.inputs)])


@dataclass
class Generated:
    """What :func:`generate` made: the directory holding ``<prefix>.h`` and ``<prefix>.c``, the
    prefix, and the metadata (sizes, names, operation counts)."""
    directory: Path
    prefix: str
    meta: dict

    @property
    def header(self) -> Path:
        """The emitted header."""
        return self.directory / f"{self.prefix}.h"

    @property
    def source(self) -> Path:
        """The emitted C source."""
        return self.directory / f"{self.prefix}.c"


def _meta(dyn, rendered, prefix) -> dict:
    model = dyn.model
    return {
        "prefix": prefix, "model": model.name, "source_hash": model.source_hash, "version": __version__,
        "sizes": dict(NX=len(dyn.states), NIN=len(dyn.inputs), NP=len(dyn.params), NPW=rendered.npw,
                      NLAMBDA=len(dyn.lambdas),
                      NHOL=len(dyn.holonomic), NFREE=len(dyn.free_coordinates), NY=len(dyn.outputs),
                      NQ=layout.n_configuration(model.n_joints), NV=len(dyn.independent),
                      ND=len(dyn.dependent)),
        "states": [q.name for q in dyn.states], "state_units": [q.unit for q in dyn.states], "inputs": [q.name for q in dyn.inputs],
        "params": [[p.name, p.default, p.unit] for p in model.parameters],
        "lambdas": [q.name for q in dyn.lambdas], "lambda_doc": [q.doc for q in dyn.lambdas],
        "holonomic": [q.name for q in dyn.holonomic], "velocity_rows": [q.name for q in dyn.velocity_rows],
        "outputs": [q.name for q in dyn.outputs], "output_units": [q.unit for q in dyn.outputs],
        "independent": [model.velocity_names[i] for i in dyn.independent],
        "dependent": [model.velocity_names[i] for i in dyn.dependent],
        "velocity_names": list(model.velocity_names), "coordinates": list(model.coordinates),
        "free_coordinates": dyn.free_coordinates, "spin_free": dyn.spin_free, "speed": model.speed,
        "speed_scale": str(model.speed_scale),
        "derived": [[d.name, str(d.expr)] for d in model.derived],
        "has_inputs": "inputs" in dyn.functions,
        "redundant_rows": list(dyn.redundant),
        "reduction": dyn.reduction,
        "batched": [name for name in BATCHED if name in dyn.functions],
        "functions": [{"name": "prepare", "args": ["p"], "outputs": [("pw", rendered.npw)]}] +
                     [{"name": f.name, "args": ["pw" if a == "p" else a for a in f.args],
                       "outputs": [(arg, len(dyn.holonomic) * len(dyn.free_coordinates)
                                    if f.by_differences and arg == "jacobian" else len(exprs))
                                   for arg, _, exprs, _ in f.outputs]}
                      for f in dyn.functions.values()],
        "ops": rendered.ops, "ops_before_cse": rendered.ops_before, "section_ops": rendered.section_ops,
        "timings": {**dyn.timings, **rendered.timings},
        "ground_up": [float(c) for c in model.ground.up],
        "ground_forward": [float(c) for c in model.ground.forward],
        "reference_left": [float(c) for c in model.reference.left],
        "reference_forward": [float(c) for c in model.reference.forward],
        "initial": [[e["name"], e["default"]] for e in initial_values(dyn, "")],
    }


def generate(model: Model, out_dir=None, prefix: str | None = None, use_cse=True, spin_free=True,
             progress=None, use_cache=True, real: str = "double", fold_parameters: bool = False,
             scenario=None, jacobians: bool = False, force: bool = False, reduction: str = "auto") -> Generated:
    """Derive and emit the C of a model, or reuse a cached result of the same model and generator.

    Parameters
    ----------
    model : Model
        From :func:`load`.
    out_dir : str or os.PathLike, optional
        A directory the ``<prefix>.h`` and ``<prefix>.c`` are also written to: atomically, never
        through a link, and a file mmsgen did not write there is replaced only with ``force``.
    prefix : str, optional
        Name of the files and prefix of every C symbol (default: the model's name).
    real : {"double", "float"}
        The C's real type.
    fold_parameters : bool
        Bake the default parameter values into the C.
    jacobians : bool
        Also emit ``<prefix>_jacobian``.
    reduction : {"auto", "tree", "dense"}
        How §5 is carried out: by recursions over the tree (linear in the bodies; contacts only), by
        a dense LU of C_D and the assembled inertia matrix (any model), or ``auto``: the tree for a
        large model, whichever emits the cheaper rhs for a small one (mmsgen.dynamics.derive).
    scenario : Scenario, optional
        Emit the scenario's input laws as ``<prefix>_inputs`` and ``<prefix>_simulate``.
    use_cse, spin_free, use_cache, force, progress
        Common-subexpression elimination; the non-spinning wheel frames; the cache (its entries are
        used only after their files hash as recorded); replacing foreign files in ``out_dir``; a
        callable ``progress(stage, seconds)``.

    Returns
    -------
    Generated
        Where the files are (the cache's entry, or ``out_dir``), the prefix and the metadata.
    """
    from .codegen.emit import render
    from .codegen.text import is_c_identifier
    from .dynamics import derive
    prefix = prefix or model.name
    if not is_c_identifier(prefix):     # it names files and every C symbol
        raise UsageError(f"prefix {prefix[:80]!r} is not a C identifier (letters, digits and _, not a digit first)")
    # the file's name is in the key: the emitted header names it, so two files of the same content
    # under different names must not share an entry (the output would depend on the cache's history)
    key = hashlib.sha256(json.dumps([model.source_hash, Path(model.source).name, prefix, use_cse, spin_free, real,
                                     fold_parameters, scenario.source_hash if scenario else None, jacobians,
                                     reduction, generator_fingerprint()]).encode()).hexdigest()[:20]
    root = cache_dir("generated")
    cached = root / key
    files = _verified_entry(cached, prefix) if use_cache else None
    if files is None:
        t0 = time.perf_counter()
        if reduction not in ("auto", "tree", "dense"):
            raise UsageError(f"reduction must be auto, tree or dense, not {reduction!r}")
        dyn = derive(model, spin_free=spin_free, progress=progress, fold_parameters=fold_parameters,
                     jacobians=jacobians, reduction=reduction)
        if scenario is not None:
            add_inputs_function(dyn, scenario)
        rendered = render(dyn, prefix=prefix, use_cse=use_cse, progress=progress, real=real)
        meta = _meta(dyn, rendered, prefix)
        meta["real"] = real
        meta["fold_parameters"] = fold_parameters
        meta["timings"]["total"] = time.perf_counter() - t0
        files = {f"{prefix}.h": rendered.header.encode(), f"{prefix}.c": rendered.source.encode(),
                 "meta.json": json.dumps(meta, indent=1, sort_keys=True).encode()}
        _publish_entry(root, cached, files, prefix)
    elif progress:
        progress("cached", 0.0)
    meta = json.loads(files["meta.json"])
    directory = cached
    if out_dir is not None:
        directory = Path(out_dir)
        write_files(directory, {name: files[name] for name in (f"{prefix}.h", f"{prefix}.c")}, force=force)
    return Generated(directory, prefix, meta)


ENTRY_HASHES = "hashes.json"


def _verified_entry(directory: Path, prefix: str) -> dict | None:
    """name -> bytes of a cached derivation whose every file hashes as recorded when it was made
    (None when it is missing, incomplete or altered: then it is derived again, never used)."""
    try:
        recorded = json.loads(read_bounded(directory / ENTRY_HASHES, follow=False))
        names = {f"{prefix}.h", f"{prefix}.c", "meta.json"}
        if not isinstance(recorded, dict) or set(recorded) != names:
            return None
        files = {n: read_bounded(directory / n, 64 << 20, follow=False) for n in sorted(names)}
    except (FileProblem, ValueError):
        return None
    return files if all(sha256(files[n]) == recorded[n] for n in files) else None


def _publish_entry(root: Path, cached: Path, files: dict, prefix: str) -> None:
    """Write a derivation into a fresh directory of a unique name and rename it into place. When
    another process published the same entry first, its (verified) copy stays: an entry in use is
    never deleted under a reader; one that fails verification is moved aside first."""
    tmp = Path(tempfile.mkdtemp(prefix=f".{cached.name}.", dir=root))
    try:
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        (tmp / ENTRY_HASHES).write_text(json.dumps({n: sha256(d) for n, d in sorted(files.items())}, indent=1))
        try:
            os.replace(tmp, cached)
            return
        except OSError:
            pass
        if _verified_entry(cached, prefix) is not None:
            return                                  # the same derivation, published by another run
        stale = Path(tempfile.mkdtemp(prefix=f".{cached.name}.stale.", dir=root))
        try:
            os.replace(cached, stale / "entry")
            os.replace(tmp, cached)
        except OSError:
            pass                                    # another run replaced it meanwhile: theirs stays
        shutil.rmtree(stale, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _status_text():
    from .dynamics import STATUS, STATUS_DOC
    return {code: STATUS_DOC[name] for name, code in STATUS.items()}


def status_text(status: int, meta: dict | None = None) -> str:
    """What a status means; with a generation's ``meta``, what it means for that model (a model
    reduced by the tree alone has no fallback where a pivot of its elimination vanishes)."""
    from .dynamics import STATUS
    if meta is not None and status == STATUS["MMS_ERR_SINGULAR"] and not has_chart_fallback(meta):
        return ("a pivot of the tree reduction's elimination vanished: the independent velocities "
                + ", ".join(meta["independent"]) + " do not determine the others here, though the mechanics may "
                "be regular (above 64 velocities the reduction by the tree has no fallback to the constrained "
                "system (9)-(10)); choose other independent velocities (independent_velocities in the model "
                "file), or generate with --reduction dense, which has one")
    return _status_text().get(status, f"unknown status {status}")


def has_chart_fallback(meta: dict) -> bool:
    """Whether the emitted rhs solves the constrained system (9)-(10) where its chart fails (every
    model but those the tree alone reduces, above 64 velocities)."""
    return any(f["name"] == "motion_terms" for f in meta["functions"])


class StatusError(RuntimeError):
    """A status other than OK from the emitted code (the CLI exits 3)."""

    def __init__(self, function, status, message=None):
        self.status = status
        super().__init__(message or f"{function} returned status {status}: {status_text(status)}")


class ValidityWarning(UserWarning):
    """A run went on where the persistent-contact model is no longer physics (a contact would lift
    off, or slip given its friction coefficient): its samples there have valid = 0, and
    ``CompiledModel.last_events`` holds the located events."""


class RunFailed(StatusError):
    """A simulation that stopped at a step the emitted code refused: ``t`` and ``xs`` hold the
    steps that succeeded (the initial state first), ``status`` why the next one failed."""

    def __init__(self, function, status, t, xs, message=None):
        super().__init__(function, status, message)
        self.t, self.xs = t, xs


def steps_for(t_end: float, dt: float) -> int:
    """The number of fixed steps of ``dt`` that end exactly at ``t_end``; a UsageError when dt does
    not divide it (a run never ends anywhere but where it was asked to)."""
    n = t_end / dt
    k = int(round(n))
    if k < 1 or abs(n - k) > 1e-9 * max(1.0, n):
        k = max(int(np.ceil(n)), 1)
        raise UsageError(f"--dt {dt:g} does not divide --duration {t_end:g} ({n:.4g} steps): the run would not end "
                         f"at {t_end:g} s; use for example --dt {t_end / k:.6g} ({k} steps)")
    return k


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
    parts += [f"{c} {v:.3g}" for c, v in zip(cm.meta["coordinates"], x[7:7 + n])]
    fallen = " (it has fallen: roll beyond 1 rad)" if abs(y.get("roll", 0.0)) > 1.0 else ""
    return ", ".join(parts) + fallen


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
    meta : dict
        The generation's metadata (sizes, names, operation counts, timings).
    """

    def __init__(self, gen: Generated, module, model: Model | None = None):
        self.gen, self.meta, self.module = gen, gen.meta, module
        self.ffi, self.lib = module.ffi, module.lib
        self.model = model
        self.prefix = gen.prefix
        m = self.meta
        self.nx, self.nin, self.np = m["sizes"]["NX"], m["sizes"]["NIN"], m["sizes"]["NP"]
        self.states, self.outputs = m["states"], m["outputs"]
        self.param_names = [p[0] for p in m["params"]]
        self.last_events = []           # the validity events of the last recorded simulate (ValidityWarning)
        self._workspaces = {}
        self.evaluations = 0     # rhs evaluations made through this object (rows, stepper stages)
        self._scale_fn = None    # the speed's scale as a function of p (speed_scale), parsed once
        # the C's real type (mmsgen generate --real): arrays cross in it, results come back as float64
        self.real = m.get("real", "double")
        self.dtype = np.dtype(np.float32 if self.real == "float" else np.float64)

    # -- parameters and states ----------------------------------------------------------------------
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
        text = self.meta.get("speed_scale", "1")
        if text == "1":
            return 1.0
        if self._scale_fn is None:      # parsed once: eig calls this at every speed
            import sympy as sp
            from .model.expr import float_value, parse_expr
            symbols = {nm: sp.Symbol(nm, real=True) for nm in self.param_names}
            derived = []
            for name, text_d in self.meta.get("derived", []):    # the scale may name derived quantities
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
        """The parameter workspace of <prefix>_prepare for the parameters p (cached per value)."""
        p = np.ascontiguousarray(p, dtype=float)
        key = p.tobytes()
        pw = self._workspaces.get(key)
        if pw is None:
            pw = np.zeros(self.meta["sizes"]["NPW"])
            self._call_raw("prepare", [p], pw)
            if len(self._workspaces) > 64:
                self._workspaces.clear()
            self._workspaces[key] = pw
        return pw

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
        f = next(f for f in self.meta["functions"] if f["name"] == name)
        if name not in self.meta.get("batched", ()):
            raise UsageError(f"{name} has no batch entry point")
        arrays = [self._real(a) for a in list(rows) + [pw]]
        n = max([len(a) for a in arrays if a.ndim == 2], default=1)
        args = []
        for a in arrays:
            args += [self._ptr(a if a.size else np.zeros(1, self.dtype)), a.shape[1] if a.ndim == 2 else 0]
        outs = [np.zeros((n, max(size, 1)), self.dtype) for _, size in f["outputs"]]
        status = np.zeros(n, dtype=np.intc)
        getattr(self.lib, f"{self.prefix}_{name}_batch")(n, *args, *[self._ptr(o) for o in outs],
                                                          self.ffi.from_buffer("int[]", status))
        if name == "rhs":
            self.evaluations += n
        return [o[:, :size].astype(float) for o, (_, size) in zip(outs, f["outputs"])], status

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
        forces, named by ``meta["lambdas"]``."""
        xd, lam = np.zeros(self.nx), np.zeros(self.meta["sizes"]["NLAMBDA"])
        self._call("dynamics", [x, u, p], xd, lam)
        return xd, lam

    def jacobian(self, x, u, p) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) = (d xdot/dx, d xdot/du) from the emitted exact Jacobian (generate with jacobians=True)."""
        A, B = np.zeros(self.nx * self.nx), np.zeros(self.nx * self.nin)
        self._call("jacobian", [x, u, p], A, B)
        return A.reshape(self.nx, self.nx), B.reshape(self.nx, self.nin)

    def energy(self, x, p) -> np.ndarray:
        """(kinetic, potential, total) energy in J; potential counts gravity and joint springs."""
        e = np.zeros(3)
        self._call("energy", [x, p], e)
        return e

    def residuals(self, x, p) -> tuple[np.ndarray, np.ndarray]:
        """(holonomic, velocity) residuals: contact heights and couplings (``meta["holonomic"]``),
        and C v of (10) (``meta["velocity_rows"]``); both zero on a consistent state."""
        h, v = np.zeros(self.meta["sizes"]["NHOL"]), np.zeros(self.meta["sizes"]["NLAMBDA"])
        self._call("residuals", [x, p], h, v)
        return h, v

    def holonomic_jacobian(self, x, p) -> tuple[np.ndarray, np.ndarray]:
        """(holonomic residuals, their derivatives along the free coordinates: NHOL x NFREE). Above
        64 velocities the derivatives are central differences in the C (steps of 1e-5 along the
        projection's own moves, accurate to about 1e-10 relative), not derived."""
        nh, nf = self.meta["sizes"]["NHOL"], self.meta["sizes"]["NFREE"]
        h, J = np.zeros(nh), np.zeros(max(nh * nf, 1))
        self._call("holonomic_jacobian", [x, p], h, J)
        return h, J[:nh * nf].reshape(nh, nf)

    def _onto_contacts(self, x, p, iterations=60):
        """Damped Gauss-Newton on the contact heights over the free coordinates, from a start the
        emitted projection's few plain Newton steps may not reach (a stranger's vehicle that must
        tilt far to touch the ground with every contact). x is returned as far as it got."""
        from .partition import perturb
        free = self.meta["free_coordinates"]
        if not free:
            return x
        x = np.array(x, float)

        def moved(z, d):
            q = z[:self.meta["sizes"]["NQ"]]
            for fc, step in zip(free, d):
                q = perturb(self.model, q, fc, float(step))
            out = z.copy()
            out[:len(q)] = q
            return out

        for _ in range(iterations):
            h, J = self.holonomic_jacobian(x, p)
            worst = float(np.abs(h).max(initial=0.0))
            if worst < 1e-12:
                break
            d = np.linalg.lstsq(J, -h, rcond=None)[0]
            scale = 1.0
            while scale > 1e-4:           # halve the step until the worst height decreases
                trial = moved(x, scale * d)
                try:
                    if float(np.abs(self.residuals(trial, p)[0]).max(initial=0.0)) < worst:
                        x = trial
                        break
                except StatusError:
                    pass
                scale /= 2
            else:
                break
        return x

    def named_outputs(self, x, p) -> np.ndarray:
        """The named outputs at x (``outputs`` names them): yaw, roll, pitch in Meijaard's
        convention, the contact angles, and the model file's outputs."""
        y = np.zeros(self.meta["sizes"]["NY"])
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
        return layout.velocities(len(self.meta["coordinates"]), self.meta["sizes"]["NV"])

    @property
    def dependent_slice(self) -> slice:
        """Where the dependent velocities v_D sit in the state (last)."""
        return layout.dependent_velocities(len(self.meta["coordinates"]), self.meta["sizes"]["NV"])

    def state(self, **values) -> np.ndarray:
        """A raw state: the identity quaternion, zeros, and ``values`` (state name -> value) set;
        not projected on the contacts (:meth:`initial_state` gives a consistent one)."""
        x = np.zeros(self.nx)
        x[layout.QUAT.start] = 1.0           # the identity quaternion
        for k, v in values.items():
            x[self.states.index(k)] = v
        return x

    def followers(self) -> list:
        """The joint coordinates that the projection solves: couplings' followers, loops' solved
        coordinates, and the joints that keep contacts on the ground (a trailer's hitch)."""
        return [fc for fc in self.meta["free_coordinates"] if fc in self.meta["coordinates"]]

    def initial_names(self) -> set:
        """What an initial state may be given: independent velocities, joint angles (but not those
        the projection solves, :meth:`followers`), and the reference body's x, y, yaw, roll and
        pitch (the entries of the C's <prefix>_initial_state, meta["initial"])."""
        return {name for name, _ in self.meta["initial"]}

    def initial_adjustments(self, values: dict, x, p=None) -> list[str]:
        """What ``initial_state`` did not take as given, in the user's terms: an attitude outside
        its range (yaw and pitch in (-pi, pi], roll in [-pi/2, pi/2]) read back as another angle,
        or a value the projection on the contacts changed (a pitch or height the contacts fix)."""
        p = self.parameters() if p is None else p
        y = dict(zip(self.outputs, self.named_outputs(x, p)))
        got = {**y, **{nm: x[self.states.index(nm)] for nm in self.states}}
        out = []
        for name, value in values.items():
            if name not in got:
                continue
            used = float(got[name])
            limit = np.pi / 2 if name == "roll" else np.pi
            if name in ("yaw", "roll", "pitch") and not -limit < value <= limit:
                out.append(f"{name}={value:g} is outside its range ({'[-pi/2, pi/2]' if name == 'roll' else '(-pi, pi]'}):"
                           f" the same attitude has {name} = {used:.6g} rad")
                continue
            if abs(value - used) > 1e-9 * max(1.0, abs(value)):
                out.append(f"{name}={value:g} was changed by the projection on the contacts: {name} = {used:.6g}")
        return out

    def initial_init(self, values: dict | None = None) -> np.ndarray:
        """The input of the C's ``<prefix>_initial_state``: its defaults (0 and the joints' nominal
        angles), with ``values`` (name -> value, as :meth:`initial_state` takes them) set."""
        names = [e[0] for e in self.meta["initial"]]
        init = np.array([e[1] for e in self.meta["initial"]], float)
        for k, v in (values or {}).items():
            init[names.index(k)] = v
        return init

    def _check_initial_names(self, values: dict) -> None:
        allowed = self.initial_names()
        for k in values:
            if k in self.followers():
                closing = {c: lp.name for lp in self.model.loops for c in lp.solve_for}
                coupled = {cp.follower for cp in self.model.couplings}
                what = f"closes the loop '{closing[k]}'" if k in closing else "follows a coupling" if k in coupled \
                    else "keeps the contacts on the ground (the projection's free coordinates, mmsgen info)"
                raise UsageError(f"'{k}' {what}: it is solved from the other joint angles, so it cannot be given")
            if k not in allowed:
                raise UsageError(f"unknown initial value '{k}' (allowed: {', '.join(sorted(allowed))})")
            value = float(values[k])
            if not (abs(value) <= MAX_VALUE):          # NaN fails too
                raise UsageError(f"initial value {k} = {value:.6g}: not a finite number of at most {MAX_VALUE:g} "
                                 "in magnitude (SI units: m, rad, m/s, rad/s)")

    def initial_state(self, values: dict | None = None, p=None) -> np.ndarray:
        """A consistent state from initial values.

        Parameters
        ----------
        values : dict, optional
            Name -> value: the independent velocities, the joint angles (not those the projection
            solves, :meth:`followers`), and the reference body's ``x``, ``y``, ``yaw``, ``roll``
            and ``pitch`` (Meijaard's convention; see the header's "frames" section). Missing
            entries are 0, or a joint's nominal angle.
        p : numpy.ndarray, optional
            The parameters (default: the model's defaults).

        Returns
        -------
        numpy.ndarray
            The state (length ``nx``): on the contacts (height, pitch and the couplings' followers
            solved) with the dependent velocities from the independent ones (eq. 11).

        This is the emitted C's ``<prefix>_initial_state``; where its plain Newton steps cannot reach
        the contacts (a vehicle that must tilt far to touch the ground with every contact), a damped
        Gauss-Newton start is tried before giving up.

        Examples
        --------
        >>> cm = open_model("models/rolling_disc.yaml")
        >>> x = cm.initial_state({"roll": 0.1})
        >>> bool(abs(cm.residuals(x, cm.parameters())[0]).max() < 1e-12)
        True
        """
        from .dynamics import STATUS
        values = dict(values or {})
        self._check_initial_names(values)
        p = self.parameters() if p is None else p
        x = np.zeros(self.nx)
        st = self._call("initial_state", [self.initial_init(values), p], x, check=False)
        if st == STATUS["MMS_OK"]:
            return x
        if st == STATUS["MMS_ERR_NEWTON"]:
            return self._initial_state_damped(values, p)
        if st == STATUS["MMS_ERR_SINGULAR"]:
            raise self._undetermined()
        raise StatusError("initial_state", st)

    def _undetermined(self) -> UsageError:
        return UsageError("the independent velocities " + ", ".join(self.meta["independent"]) + " do not "
                          "determine the motion at this configuration (the block of the constraints that "
                          "gives the others from them is singular here): start a little away from it")

    def start_state(self, values: dict, p) -> np.ndarray:
        """The state ``initial_state`` starts its projection from, built here in Python from the
        rotations of :mod:`mmsgen.rotations` (a computation independent of the C's): the attitude
        R = R(-up, yaw) R(forward, roll) R(-left, pitch) R0, the position, the joint angles and the
        independent velocities, lowered by the mean contact height."""
        from .rotations import axis_rot, frame_rotation, rotation_to_quat
        up = np.array(self.meta["ground_up"])
        model = self.model
        fwd = np.array([float(c) for c in model.ground.forward])
        left = np.cross(up, fwd)
        yaw, roll, pitch = values.get("yaw", 0.0), values.get("roll", 0.0), values.get("pitch", 0.0)
        R = axis_rot(-up, yaw) @ axis_rot(fwd, roll) @ axis_rot(-left, pitch)
        R = np.real(R) @ frame_rotation(model.reference, model.ground)
        x = np.zeros(self.nx)
        x[layout.QUAT] = rotation_to_quat(R)
        x[layout.POS] = values.get("x", 0.0) * fwd + values.get("y", 0.0) * left
        for k, c in enumerate(self.meta["coordinates"]):
            x[layout.FIRST_JOINT + k] = values.get(c, model.nominal.get(c, 0.0))
        for nm in self.meta["independent"]:
            x[self.states.index(nm)] = values.get(nm, 0.0)
        h = self.residuals(x, p)[0][:len(model.contacts)]      # contact heights (then the couplings)
        if len(h):
            x[layout.POS] -= up * float(np.mean(h))
        return x

    def _initial_state_damped(self, values: dict, p) -> np.ndarray:
        """initial_state from a damped Gauss-Newton start on the contacts, where the C's plain Newton
        steps from the mean height did not converge."""
        from .dynamics import STATUS
        x = self.start_state(values, p)
        nu = x[self.independent_slice].copy()
        x = self._onto_contacts(x, p)
        try:
            x = self.project(x, p)
        except StatusError as e:
            if e.status != STATUS["MMS_ERR_NEWTON"]:
                raise
            h = self.residuals(x, p)[0]
            k = int(np.argmax(np.abs(h)))
            names = self.meta["holonomic"]
            nc, nf = len(h), len(self.meta["free_coordinates"])
            over = (f" ({nc} heights on {nf} free coordinates: the extra contacts must touch the ground where the "
                    "others put the body)" if nc > nf else "")
            raise StatusError("initial_state", STATUS["MMS_ERR_NEWTON"], message=(
                "no initial state: the contacts cannot all be brought onto the ground from this configuration "
                f"(the closest found leaves {names[k]} = {h[k]:.3g}){over}; check the contacts' heights and radii, "
                "or give the reference body's roll and the joint angles of a configuration that stands")) from None
        x[self.independent_slice] = nu          # the velocities given are kept: v_D follows from them
        try:
            return self.complete(x, p)
        except StatusError as e:
            if e.status != STATUS["MMS_ERR_SINGULAR"]:
                raise
            raise self._undetermined() from None

    # -- simulation ------------------------------------------------------------------------------------
    def integrator(self, stepper: str = "rk4", p=None, u=None):
        """run(x, steps, h) -> (states, status): x and the states of up to ``steps`` steps of the
        emitted stepper with constant inputs, in one call of <prefix>_integrate; on a status other
        than OK the states stop at the last good one. The predictor-corrector's history carries
        over from call to call (it lives in the returned closure)."""
        if stepper not in ("rk4", "abm"):
            raise UsageError(f"unknown stepper '{stepper}' (rk4, abm)")
        p = self.parameters() if p is None else np.asarray(p, float)
        u = self._real(np.zeros(max(self.nin, 1)) if u is None else u)
        pw = self._real(self.workspace(p))
        integrate = getattr(self.lib, f"{self.prefix}_integrate")
        abm = self.ffi.new(f"{self.prefix}_abm_state *")
        getattr(self.lib, f"{self.prefix}_abm_init")(abm)
        pu, pp, done = self._ptr(u), self._ptr(pw), self.ffi.new("int *")

        def run(x, steps, h):
            xs = np.zeros((steps + 1, self.nx), self.dtype)
            xs[0] = x
            before = abm.count if abm.h == h else 0
            st = integrate(abm, self._ptr(xs), pu, pp, h, steps, 1 if stepper == "abm" else 0, self._ptr(xs), done)
            n = done[0]
            startup = min(max(3 - before, 0), n)          # RK4 start-up steps of the predictor-corrector
            self.evaluations += 4 * n if stepper == "rk4" else 5 * startup + 2 * (n - startup)
            return xs[:n + 1].astype(float), st
        return run

    def adaptive(self, x0, t_end: float, dt_out: float, rtol: float, atol: float | None = None, u=None, p=None,
                 h0: float = 0.0) -> tuple[np.ndarray, int, tuple[int, int, int]]:
        """Error-controlled integration (<prefix>_adaptive, Dormand-Prince 5(4) with dense output):
        (states every dt_out from 0 to t_end, status, (accepted, rejected, rhs evaluations)); on a
        status other than OK the states stop at the last output written."""
        p = self.parameters() if p is None else np.asarray(p, float)
        u = self._real(np.zeros(max(self.nin, 1)) if u is None else u)
        n = steps_for(t_end, dt_out)
        xs = np.zeros((n + 1, self.nx), self.dtype)
        h = self.ffi.new(f"{self.real} *", h0)
        done, stats = self.ffi.new("int *"), self.ffi.new("long[3]")
        st = getattr(self.lib, f"{self.prefix}_adaptive")(
            self._ptr(self._real(x0)), self._ptr(u), self._ptr(self._real(self.workspace(p))), 0.0, dt_out, n,
            rtol, rtol if atol is None else atol, h, self._ptr(xs), done, stats)
        self.evaluations += int(stats[2])
        return xs[:done[0] + 1].astype(float), st, (int(stats[0]), int(stats[1]), int(stats[2]))

    def simulate(self, x0, t_end: float, dt: float, stepper: str = "rk4", u=None, p=None, record: bool = True,
                 rtol: float | None = None, atol: float | None = None) -> dict:
        """Integrate with the emitted stepper in C.

        Parameters
        ----------
        x0 : numpy.ndarray
            The initial state (:meth:`initial_state`).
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
            where that began (the located events in :attr:`last_events`).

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
        p = self.parameters() if p is None else np.asarray(p, float)
        u = np.zeros(self.nin) if u is None else np.asarray(u, float)
        steps = steps_for(t_end, dt)
        if rtol is not None:
            xs, st, self.last_stats = self.adaptive(x0, t_end, dt, rtol, atol, u, p)
            stepper = "adaptive"
        else:
            xs, st = self.integrator(stepper, p, u)(np.asarray(x0, float), steps, dt)
        if st:
            where = f"{stepper}_step from t = {(len(xs) - 1) * dt:g} s"
            raise RunFailed(where, st, np.arange(len(xs)) * dt, xs,
                            message=f"{where} returned status {st}: {status_text(st, self.meta)}")
        t = np.arange(steps + 1) * dt
        if not record:
            return {"t": t, "x": xs}
        lams = [self.dynamics(x, u, p)[1] for x in xs]         # once: for the validity and the columns
        lost, flags = self.validity(t, xs, None, u, p, rtol, atol, lams=lams)
        cols = self.record(t, xs, u, p, lams=lams)
        cols["valid"] = flags
        self.last_events = lost
        if lost:            # never a run past its validity without a word
            from .events import report
            warnings.warn(ValidityWarning(report(lost, flags, "samples")), stacklevel=2)
        return cols

    def run_scenario(self, x0, t_end: float, dt: float, stepper: str = "abm", p=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, states, inputs): the scenario's input laws and the stepper run in C
        (``<prefix>_simulate``; the module must be generated with the scenario)."""
        if not self.meta.get("has_inputs"):
            raise UsageError("this module was generated without a scenario")
        p = self.parameters() if p is None else np.asarray(p, float)
        steps = int(round(t_end / dt))
        xs = np.zeros((steps + 1, self.nx), self.dtype)
        us = np.zeros((steps + 1, self.nin), self.dtype)
        done = self.ffi.new("int *")
        f = getattr(self.lib, f"{self.prefix}_simulate")
        st = f(self._ptr(self._real(x0)), self._ptr(self._real(self.workspace(p))), 0.0, dt, steps,
               1 if stepper == "abm" else 0, self._ptr(xs), self._ptr(us), done)
        if st:
            raise StatusError(f"simulate at step {done[0]} (t = {done[0] * dt:g})", st)
        return np.arange(steps + 1) * dt, xs.astype(float), us.astype(float)

    @staticmethod
    def raise_status(function: str, status: int) -> None:
        """Raise the StatusError of a C function's status."""
        raise StatusError(function, status)

    def friction(self, overrides: dict | None = None) -> dict:
        """Coulomb coefficient of each contact that has one: the model's, then ``overrides``
        (contact name -> mu; the key '*' gives every contact)."""
        out = {c.name: c.friction for c in self.model.contacts if c.friction is not None}
        names = [c.name for c in self.model.contacts]
        for k, mu in (overrides or {}).items():
            if k != "*" and k not in names:
                raise UsageError(f"unknown contact '{k}' for --friction (contacts: {', '.join(names)})")
            if not (mu > 0 and np.isfinite(mu)):
                raise UsageError(f"friction of '{k}' must be a positive number, not {mu:g}")
        if "*" in (overrides or {}):
            out.update({n: float(overrides["*"]) for n in names})
        out.update({k: float(v) for k, v in (overrides or {}).items() if k != "*"})
        return out

    def locate_events(self, t, xs, specs, friction=None, u=None, p=None, rtol=None, atol=None) -> list:
        """The events of ``specs`` ('liftoff', 'slip', 'roll=1', '|roll|=1' or EventSpec) on the run
        (t, xs), each located to ~1e-12 s by re-integrating from the sample before it (mmsgen.events)."""
        from . import events
        p = self.parameters() if p is None else p
        friction = self.friction() if friction is None else friction
        parsed = []
        for sp_ in specs:
            try:
                parsed.append(sp_ if isinstance(sp_, events.EventSpec) else events.parse(sp_, self.outputs, friction))
            except events.EventError as e:
                raise UsageError(str(e)) from None
        return events.locate(self, np.asarray(t), np.asarray(xs), parsed, friction, p, u, rtol, atol)

    def validity(self, t, xs, friction: dict | None = None, u=None, p=None, rtol: float | None = None,
                 atol: float | None = None, lams=None, located: bool = True) -> tuple[list, np.ndarray]:
        """(events that end the persistent-contact model's validity, flag per sample: 1 valid):
        a normal force reaching zero (lift-off) or, with friction coefficients, a contact force
        leaving its cone (slip). ``lams``: the multipliers at the samples, if already computed;
        ``located=False`` for inputs that vary in time (the first flagged sample is the event)."""
        from . import events
        p = self.parameters() if p is None else p
        friction = self.friction() if friction is None else friction
        return events.validity(self, np.asarray(t), np.asarray(xs), friction, p, u, lams=lams, rtol=rtol, atol=atol,
                               located=located)

    def record(self, t, xs, u, p, lams=None) -> dict:
        """The CSV's columns at the states xs; ``lams``: their multipliers, if already computed."""
        cols = {"t": t}
        for i, nm in enumerate(self.states):
            cols[nm] = xs[:, i]
        us = np.asarray(u, float)
        us = np.broadcast_to(us, (len(xs), self.nin)) if us.ndim == 1 else us
        for i, nm in enumerate(self.meta["inputs"]):
            cols[nm] = us[:, i]
        E, H, V, L, Y = [], [], [], [], []
        for x, uk in zip(xs, us):
            E.append(self.energy(x, p))
            h, v = self.residuals(x, p)
            H.append(h)
            V.append(v)
            L.append(self.dynamics(x, uk, p)[1] if lams is None else lams[len(L)])
            Y.append(self.named_outputs(x, p))
        E, H, V, L, Y = map(np.array, (E, H, V, L, Y))
        cols["energy"] = E[:, 2]
        cols["kinetic"] = E[:, 0]
        cols["potential"] = E[:, 1]
        for i, nm in enumerate(self.meta["holonomic"]):
            cols[nm] = H[:, i]
        for i, nm in enumerate(self.meta["velocity_rows"]):
            cols[nm] = V[:, i]
        for i, nm in enumerate(self.meta["lambdas"]):
            cols[nm] = L[:, i]
        from .events import contact_forces
        if self.model.contacts and len(xs):
            N = np.array([contact_forces(self, x, lam)[0] for x, lam in zip(xs, L)])
            for i, c in enumerate(self.model.contacts):
                cols[f"normal_{c.name}"] = N[:, i]
        for i, nm in enumerate(self.outputs):
            if nm not in cols:
                cols[nm] = Y[:, i]
        return cols


def compile(gen: Generated, model: Model | None = None) -> CompiledModel:  # noqa: A001 - the verb users expect
    """Build the generated C with cffi (cached by content hash) and wrap it for numpy.

    Parameters
    ----------
    gen : Generated
        From :func:`generate`.
    model : Model, optional
        The model it was generated from: needed by :meth:`CompiledModel.initial_state`, the events
        and the CSV's columns (:func:`open_model` passes it).

    Returns
    -------
    CompiledModel
    """
    module = build(gen.directory, gen.meta)
    return CompiledModel(gen, module, model)


def open_model(path: str | os.PathLike, progress=None) -> CompiledModel:
    """Load, generate (cached) and compile a model file: :func:`load`, :func:`generate` and
    :func:`compile` in one call.

    Examples
    --------
    >>> cm = open_model("models/rolling_disc.yaml")
    >>> cm.nx, cm.meta["independent"]
    (13, ['Omega0x', 'Omega0y', 'Omega0z'])
    """
    model = load(path)
    gen = generate(model, progress=progress)
    return compile(gen, model)


def column_labels(model: Model) -> dict:
    """The physical name of each velocity and contact angle of the model, for the figures' axes:
    B0's components along its forward, left and up axes are the forward, lateral and vertical speed
    and the roll, pitch and yaw rate (the paper's names, about B0's own axes), a joint's rate is
    named by its body, the declared speed velocity is the forward speed, and psi_k the angle of a
    wheel's contact point on its rim (eq. 17)."""
    ref = model.reference
    axes = {tuple(float(c) for c in ref.forward): ("forward speed", "roll rate"),
            tuple(float(c) for c in ref.left): ("lateral speed", "pitch rate"),
            tuple(float(c) for c in ref.up): ("vertical speed", "yaw rate")}
    names = list(model.velocity_names)
    out = {}
    for k in range(3):
        e = tuple(1.0 if i == k else 0.0 for i in range(3))
        minus = tuple(-c for c in e)
        lin, ang = axes.get(e) or axes.get(minus) or (f"speed along B0's axis {'xyz'[k]}",
                                                      f"angular rate about B0's axis {'xyz'[k]}")
        sign = "" if e in axes or minus not in axes else "minus "
        out[names[k]], out[names[3 + k]] = sign + lin, sign + ang
    for b in model.bodies[1:]:
        if b.joint.type != "fixed" and b.joint.rate in names:
            out[b.joint.rate] = f"{b.name} joint rate"
    if model.speed is not None:
        out[model.speed] = ("forward speed" if model.speed_scale == 1
                            else f"{out.get(model.speed, model.speed)} (forward speed / {model.speed_scale})")
    for c in model.contacts:        # the angle of the contact point on a wheel's rim (eq. 17)
        if c.angle_name:
            out[c.angle_name] = f"{c.name} contact angle"
    return out


def run_description(cm: CompiledModel, p=None) -> dict:
    """What a run's CSV cannot say by itself: which columns are the model's velocities, their units
    and their physical names, and (given the run's parameter vector ``p``) the scene that
    ``mmsgen view`` draws: the model's bodies and contacts at those values (mmsgen.view.scene)."""
    names = cm.meta["velocity_names"]
    out = {"model": cm.meta["model"], "velocities": list(cm.meta["independent"]),
           "units": {v: "m/s" if names.index(v) < 3 else "rad/s" for v in names},
           "labels": column_labels(cm.model) if cm.model is not None else {}}
    if p is not None and cm.model is not None:
        from .view import scene
        out["scene"] = scene(cm.model, dict(zip(cm.param_names, (float(v) for v in p))))
    return out


def read_run_description(csv_path) -> dict:
    path = Path(csv_path).with_suffix(".json")
    if not path.exists():
        return {}
    try:
        data = json.loads(read_bounded(path))
    except ValueError:
        raise FileProblem(path, "not a run description (JSON)") from None
    return data if isinstance(data, dict) else {}


def write_csv(path, cols: dict, description: dict | None = None, force: bool = False):
    """The columns as CSV; ``description`` (run_description) goes to a sidecar <name>.json. Each
    file is written under a temporary name and renamed into place (a link at the path is
    replaced, never followed); a path that cannot be written is a FileProblem naming it. A regular
    file already there that is not a run's CSV (or description) is kept, a FileProblem, unless
    ``force``."""
    import io
    path = Path(path)
    if not force:
        for target, marker in ((path, b"t,"), (path.with_suffix(".json"), b'{\n "')):
            if target.is_file() and not target.is_symlink() and not starts_with(target, marker) \
                    and (target == path or description is not None):
                raise FileProblem(target, "exists and is not a run's " + ("CSV" if target == path else "description")
                                  + " (--force replaces it)")
    names = list(cols)
    data = np.column_stack([np.asarray(cols[n], float) for n in names])
    text = io.StringIO()
    np.savetxt(text, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    out = {path: text.getvalue().encode()}
    if description is not None:
        out[path.with_suffix(".json")] = (json.dumps(description, indent=1, sort_keys=True) + "\n").encode()
    for target, payload in out.items():
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FileProblem(target.parent, f"cannot create directory: {exc.strerror or exc}") from None
        if target.is_dir():
            raise FileProblem(target, "is a directory")
        atomic_write(target, payload)

