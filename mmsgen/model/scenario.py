"""Scenarios (`mmsgen run`): a model, parameter overrides, initial values, a duration, a step, a
stepper, and input laws, each joint torque an expression of the time ``t``, the state (joint
angles, any velocity, the named outputs such as ``roll``), the parameters and named constants,
with piecewise definitions and helper functions (the paper's slope function f_s, eqs. 18-23).

The laws go through the same SymPy -> CSE -> C path as the model: they become the generated
function ``<prefix>_inputs(t, x, pw, u)``, and ``<prefix>_simulate`` runs the whole scenario in C
(inputs sampled at the start of each step: a zero-order hold, as a control loop would apply them).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp

from mmsgen.model.expr import ExprError, parse_expr
from mmsgen.model import schemas
from mmsgen.core.errors import ModelError
from mmsgen.model.loader import _Reader, read_yaml

TIME = sp.Symbol("t_time", real=True)


@dataclass
class Scenario:
    name: str
    source: str
    source_hash: str
    description: str
    model_path: Path
    parameters: dict
    initial: dict
    duration: float
    step: float
    stepper: str
    constants: dict
    functions: dict               # name -> (argument names, raw definition, path)
    laws: dict                    # input name -> (raw definition, path)
    doc: Any = field(repr=False, default=None)


def load_scenario(path) -> Scenario:
    doc, data, raw = read_yaml(path)
    if isinstance(data, dict) and "bodies" in data and "model" not in data:
        _Reader(doc, {}).fail(("bodies",), "this is a model file, not a scenario: a scenario names its model "
                                           "(model: FILE.yaml); simulate a model with `mmsgen simulate`")
    schemas.check(doc, data, schemas.SCENARIO)
    rd = _Reader(doc, {})
    name = rd.name(data["name"], ("name",), "scenario name")
    model_path = data["model"]
    model_path = (Path(path).parent / model_path).resolve()
    if not model_path.exists():
        rd.fail(("model",), f"model file {data['model']!r} not found (relative to the scenario)")

    def numbers(key):
        spec = data.get(key) or {}
        out = {}
        for k, v in spec.items():
            e = rd.expr(v, (key, k))
            if e.free_symbols:
                rd.fail((key, k), "must be a number")
            out[k] = float(e)
            if not math.isfinite(out[k]):
                rd.fail((key, k), "must be finite")
        return out

    duration = rd.expr(data["duration"], ("duration",))
    step = rd.expr(data["step"], ("step",))
    for key, val in (("duration", duration), ("step", step)):
        if val.free_symbols or not float(val) > 0:
            rd.fail((key,), "must be a positive number")
    if float(duration) / float(step) > 1e7:
        rd.fail(("step",), "more than 1e7 steps")
    stepper = data.get("stepper", "abm")
    constants = numbers("constants")
    functions = {}
    fraw = data.get("functions") or {}
    for fname, spec in fraw.items():
        fpath = ("functions", fname)
        rd.name(fname, fpath, "function name")
        args = spec["args"]                  # shapes and names: schemas.SCENARIO
        if ("expr" in spec) == ("piecewise" in spec):
            rd.fail(fpath, "give exactly one of 'expr' and 'piecewise'")
        functions[fname] = (list(args), spec, fpath)
    laws = {}
    iraw = data.get("inputs") or {}
    for iname, spec in iraw.items():
        laws[iname] = (spec, ("inputs", iname))
    return Scenario(name, str(path), hashlib.sha256(raw).hexdigest(), rd.text(data.get("description"), ("description",)),
                    model_path, numbers("parameters"), numbers("initial"), float(duration), float(step), stepper,
                    constants, functions, laws, doc)


def _definition(rd: _Reader, spec, path, symbols, functions):
    """An expression, or a piecewise list of {if: condition, then: expression} ending in {else: ...}."""
    if isinstance(spec, dict) and "piecewise" in spec:
        spec, path = spec["piecewise"], path + ("piecewise",)
    elif isinstance(spec, dict) and "expr" in spec:
        spec, path = spec["expr"], path + ("expr",)
    if isinstance(spec, list):
        pieces = []
        for k, piece in enumerate(spec):
            ppath = path + (k,)
            if "else" in piece:
                if k != len(spec) - 1:
                    rd.fail(ppath, "'else' must be the last piece")
                pieces.append((_expr(rd, piece["else"], ppath + ("else",), symbols, functions), True))
            else:
                cond = _expr(rd, piece["if"], ppath + ("if",), symbols, functions, conditions=True)
                if not isinstance(cond, (sp.logic.boolalg.Boolean, sp.core.relational.Relational)):
                    rd.fail(ppath + ("if",), "a condition must compare (<, <=, >, >=)")
                pieces.append((_expr(rd, piece["then"], ppath + ("then",), symbols, functions), cond))
        if pieces[-1][1] is not True:
            rd.fail(path, "a piecewise definition must end with {else: EXPR}")
        return sp.Piecewise(*pieces)
    return _expr(rd, spec, path, symbols, functions)


def _expr(rd, spec, path, symbols, functions, conditions=False):
    if isinstance(spec, bool) or spec is None or isinstance(spec, (list, dict)):
        rd.fail(path, "expected an expression")
    try:
        return parse_expr(spec, symbols, functions, conditions=conditions)
    except ExprError as exc:
        rd.fail(path, str(exc))


def input_laws(scenario: Scenario, dyn) -> list:
    """The laws as SymPy expressions of the derivation's symbols, one per model input (0 if absent)."""
    model = dyn.model
    rd = _Reader(scenario.doc, {})
    names = {}
    by_name = {s.name: s for s in dyn.symbol_names}
    for q in dyn.states:
        names[q.name] = by_name[q.name]
    for nm in model.velocity_names:
        names[nm] = by_name.get(nm) or by_name[f"v_{nm}"]
    out_fn = dyn.functions["outputs"]
    for q, e in zip(out_fn.outputs[0][3], out_fn.outputs[0][2]):
        names.setdefault(q.name, e)
    for p in model.parameters:
        names[p.name] = p.symbol
    for k, v in scenario.constants.items():
        if k in names:
            rd.fail(("constants", k), f"'{k}' is already a name of the model")
        names[k] = sp.Float(repr(v), 17)
    names["t"] = TIME
    functions: dict = {}
    for fname, (args, spec, fpath) in scenario.functions.items():
        local = dict(names)
        arg_syms = [sp.Dummy(a) for a in args]
        local.update(dict(zip(args, arg_syms)))
        body = _definition(rd, spec, fpath, local, functions)
        functions[fname] = sp.Lambda(tuple(arg_syms), body)
    inputs = [q.name for q in dyn.inputs]
    laws = []
    for iname, (_, path) in scenario.laws.items():
        if iname not in inputs:
            rd.fail(path, f"unknown input '{iname}' (inputs: {', '.join(inputs)})")
    for iname in inputs:
        if iname in scenario.laws:
            spec, path = scenario.laws[iname]
            laws.append(_definition(rd, spec, path, names, functions))
        else:
            laws.append(sp.Integer(0))
    return laws


__all__ = ["Scenario", "load_scenario", "input_laws", "TIME", "ModelError"]
