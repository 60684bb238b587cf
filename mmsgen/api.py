"""The Python API: load a model file, generate its C (cached), compile it, and call it with numpy.

This module is the front door; each step is written in its layer: the model layer loads and
checks (:mod:`mmsgen.model.loader`), generation derives and emits (:mod:`mmsgen.codegen.generate`),
the runtime compiles and calls the C (:mod:`mmsgen.runtime.compiled`), integrates
(:mod:`mmsgen.runtime.integrate`) and records a run (:mod:`mmsgen.runtime.run`,
:mod:`mmsgen.runtime.tables`), and the errors are those of :mod:`mmsgen.core.errors`.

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

import os
import tempfile
from pathlib import Path

from mmsgen.codegen.generate import CasadiExport, Generated, casadi_module, generate, generator_fingerprint
from mmsgen.core.errors import (FileProblem, ModelError, ModelWarning, RunFailed, StatusError, UsageError, ValidityWarning,
                                status_text)
from mmsgen.model.loader import load_model
from mmsgen.model.schema import Model
from mmsgen.runtime.compiled import CompiledModel, compile
from mmsgen.runtime.integrate import steps_for
from mmsgen.runtime.run import describe_state, input_work
from mmsgen.runtime.tables import column_labels, read_run_description, run_description, write_csv

__all__ = ["load", "load_text", "generate", "compile", "open_model", "check_parameters", "Generated",
           "CompiledModel", "ModelError", "ModelWarning", "UsageError", "StatusError", "RunFailed", "ValidityWarning",
           "FileProblem", "write_csv", "read_run_description", "run_description", "column_labels", "status_text",
           "steps_for", "input_work", "describe_state", "generator_fingerprint", "export_casadi", "load_casadi", "CasadiExport"]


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
    from mmsgen.derivation.partition import check_mobility
    model = load_model(path)
    check_mobility(model)
    return model


def export_casadi(model: Model, out=None, prefix: str | None = None, use_cse: bool = True,
                  reduction: str = "auto", force: bool = False, progress=None) -> CasadiExport:
    """The model's CasADi functions as a Python module, written to ``out`` when given
    (:func:`mmsgen.codegen.generate.casadi_module`; docs/control.md). ``import`` it, or load it
    with :func:`load_casadi`."""
    return casadi_module(model, out, prefix=prefix, use_cse=use_cse, reduction=reduction, force=force,
                         progress=progress)


def load_casadi(path: str | os.PathLike):
    """Import an exported CasADi module from its file (CasADi must be installed:
    ``pip install 'mmsgen[control]'``): its ``FUNCTIONS`` map each name (``rhs``, ...) to a
    ``casadi.Function``."""
    import importlib.util
    try:
        import casadi  # noqa: F401
    except ImportError:
        raise UsageError("the CasADi export needs CasADi: pip install 'mmsgen[control]'") from None
    path = Path(path)
    spec = importlib.util.spec_from_file_location(f"mmsgen_casadi_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise FileProblem(path, "not a Python module")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
    non-positive mass or radius, an inertia that is not positive definite (or, with
    ``strict_inertia``, breaks the triangle inequality; else a :class:`ModelWarning`), negative gravity)."""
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
    from mmsgen.model.validity import failing
    bad = failing(checked, checked.values())      # what <prefix>_prepare would refuse: the same test in double
    if bad:
        raise checked.error(("parameters",), f"not physical in double precision with {given}: {str(bad[0])[:200]} "
                                             "is not positive (as <prefix>_prepare evaluates it)")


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
