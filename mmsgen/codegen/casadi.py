"""The CasADi backend: the derived model as a Python module of CasADi functions.

The second backend of the code generator (the first is :mod:`mmsgen.codegen.emit`, C). It takes the
same :class:`~mmsgen.derivation.dynamics.Dynamics`, the same programs (:meth:`Scope.program`) and
the same CSE (:func:`mmsgen.derivation.cse.optimise`), and prints each statement as a Python
assignment on CasADi symbols instead of a C declaration, so the exported functions evaluate the C's
expressions, and an optimiser differentiates them (``casadi.jacobian``, IPOPT's derivatives).

What differs from the C, by the nature of a symbolic function:

- no status: a CasADi function cannot return one. The C's run-time checks (the chart's pivots
  against ``TOL_CHART2``, a wheel lying flat, a square root's argument) are gathered in one more
  function, ``<prefix>_conditions``, whose every entry is positive where the others hold; an
  optimal control problem adds them as constraints ``>= 0`` or checks them on its solution;
- no fallback: where a chart test fails the C solves the constrained system (9)-(10) instead
  (``<prefix>_unreduced``); the exported dynamics are the chart's formulas alone;
- the parameters are an input ``p`` (the C's ``p`` of ``<prefix>_prepare``, not its workspace):
  an optimiser may treat them as decision variables.

The module is written through ``templates/casadi.py.j2``; user text reaches it only through
:func:`mmsgen.core.text.py_string` and :func:`mmsgen.core.text.py_comment`.
"""
from __future__ import annotations

import keyword
import math
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import sympy as sp
from sympy.printing.str import StrPrinter

from mmsgen import __version__
from mmsgen.core.text import py_comment, py_string
from mmsgen.core.tolerances import VALUES
from mmsgen.derivation.cse import optimise
from mmsgen.derivation.dynamics import Dynamics, Function

# the functions a controller designer uses; the internal ones (completion, motion terms) and the
# Jacobian (CasADi differentiates) are not exported
EXPORTED = ("dynamics", "rhs", "mass_matrix", "bias", "input_map", "residuals", "energy", "outputs",
            "velocity_completion", "holonomic_jacobian")
MATH = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "exp", "log", "sinh", "cosh", "tanh"}
RESERVED = {"ca", "x", "u", "p", "np", "math"}     # the module's own names
# a C function's doc that speaks of C (a NULL argument), said as it holds here
DOCS = {"dynamics": "State derivative and the Lagrange multipliers of the contacts"}
NEWTON_ITERATIONS = 3     # the projection's, unrolled: from a step's drift off the contacts, to rounding


class CasadiPrinter(StrPrinter):
    """Python text of an expression on CasADi symbols: ``ca.sin``, ``**`` for powers, every number
    a float literal that round-trips (a rational p/q as the division the C prints)."""

    def __init__(self, names: dict, constants: dict):
        super().__init__({"order": "none"})
        self.names = names
        self.constants = constants

    def _print_Symbol(self, expr):
        if expr in self.constants:
            return repr(float(self.constants[expr]))
        return self.names[expr]

    def _print_Function(self, expr):
        name = type(expr).__name__
        if name not in MATH:
            raise ValueError(f"the CasADi backend has no function {name}")
        return f"ca.{name}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Abs(self, expr):
        return f"ca.fabs({self._print(expr.args[0])})"

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return repr(float(int(expr)))

    def _print_Rational(self, expr):
        f = Fraction(int(expr.p), int(expr.q))
        if float(f) == f:
            return repr(float(f))
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Pi(self, expr):
        return repr(math.pi)

    def _print_Exp1(self, expr):
        return repr(math.e)

    def _print_Pow(self, expr):
        base, exp = expr.base, expr.exp
        b = self.parenthesize(base, sp.printing.precedence.PRECEDENCE["Pow"], strict=True)
        if exp == sp.Rational(1, 2):
            return f"ca.sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"(1.0/ca.sqrt({self._print(base)}))"
        if exp.is_Integer and int(exp) < 0:
            k = -int(exp)
            return f"(1.0/{b})" if k == 1 else f"(1.0/{b}**{k})"
        e = str(int(exp)) if exp.is_Integer else f"({self._print(exp)})"
        return f"{b}**{e}"


@dataclass
class Exported:
    """One exported function: its C name, inputs, outputs (name, rows, columns, expressions), doc,
    and the C's run-time checks of its program (for <prefix>_conditions)."""
    name: str
    doc: str
    args: list
    outputs: list
    lines: list          # (python name, python expression, comment or None)
    aliases: list        # (python name, array, index)
    results: list        # (output name, rows, columns, [python expressions])
    checks: list = field(default_factory=list)     # [(expression that must be > 0, status)]


def python_name(name: str, taken: set) -> str:
    """A C name as a Python one: the same, unless it is a Python keyword or one of the module's own
    names (then with trailing underscores, to a name no other symbol has)."""
    out = name
    while keyword.iskeyword(out) or keyword.issoftkeyword(out) or out in RESERVED or (out != name and out in taken):
        out += "_"
    return out


class _Names(dict):
    """symbol -> Python name: the C's name (the model's inputs as the emitter names them, every
    other symbol by its own name), made safe by :func:`python_name`."""

    def __init__(self, dyn: Dynamics):
        super().__init__()
        self.c_names = dict(dyn.symbol_names)
        self.taken = set(self.c_names.values()) | {s.name for s in dyn.scope.defs}

    def __missing__(self, sym):
        name = python_name(self.c_names.get(sym, sym.name), self.taken)
        self[sym] = name
        return name


def docstring(doc: str, equation: str) -> str:
    """The docstring of an exported function's expressions, as a Python literal."""
    return py_string(f"{doc} ({equation}). Any CasADi type in: SX, MX or DM.")


def shape(size: str, sizes: dict, count: int) -> tuple[int, int]:
    """(rows, columns) of an output declared as ``NV * NIN`` (row major in C) or ``NX``."""
    size = {"NHOL_JAC": "NHOL * NFREE"}.get(size, size)
    parts = [part.strip() for part in size.split("*")]
    if len(parts) == 2 and all(part in sizes for part in parts):
        rows, cols = sizes[parts[0]], sizes[parts[1]]
        assert rows * cols == count, (size, count)
        return rows, cols
    return count, 1


def inputs_of(dyn: Dynamics) -> dict:
    """array -> its entries' symbols, in the C's order (x, u, p)."""
    by_name = {n: s for s, n in dyn.symbol_names.items()}
    return {"x": [by_name[f"x_{q.name}"] for q in dyn.states],
            "u": [by_name[f"u_{q.name}"] for q in dyn.inputs],
            "p": list(dyn.model.parameter_symbols)}


def exported(dyn: Dynamics, fn: Function, printer: CasadiPrinter, inputs: dict, sizes: dict, use_cse: bool) -> Exported:
    """One function's Python statements: its whole program (its optional outputs included), CSE'd
    as the C's is, each statement printed as an assignment."""
    scope = dyn.scope
    exprs = [e for _, _, es, _ in fn.outputs for e in es]
    prog = scope.program(exprs + scope.global_checks)
    opt = optimise(prog, exprs, [], use_cse=use_cse)
    names = printer.names
    used = set()
    for e in [e for _, e in opt.statements] + list(opt.outputs):
        used |= sp.sympify(e).free_symbols
    args = [a for a in fn.args]
    aliases = [(names[s], arr, i) for arr in args for i, s in enumerate(inputs[arr]) if s in used]
    lines, last = [], None
    for sym, e in opt.statements:
        eq = scope.equations.get(sym)
        comment = eq.comment if eq is not None and eq.comment != last else None
        if eq is not None:
            last = eq.comment
        lines.append((names[sym], printer.doprint(e), py_comment(comment) if comment else None))
    results, k = [], 0
    for arg, size, es, _ in fn.outputs:
        rows, cols = shape(size, sizes, len(es))
        results.append((arg, rows, cols, [printer.doprint(o) for o in opt.outputs[k:k + len(es)]]))
        k += len(es)
    return Exported(fn.name, docstring(DOCS.get(fn.name, fn.doc), fn.equation), args, [r[0] for r in results],
                    lines, aliases, results, scope.checks_for(prog))


def conditions(dyn: Dynamics, functions: list[Exported], printer: CasadiPrinter, inputs: dict,
               use_cse: bool) -> Exported:
    """The C's run-time checks of the exported functions as one function: every entry > 0 where the
    exported formulas are the C's results (the chart's pivots, the contact's geometry, the
    parameters' validity)."""
    scope = dyn.scope
    checks: list = []
    for c in [c for fn in functions for c in fn.checks] + list(scope.prepare_checks):
        if c not in checks:
            checks.append(c)
    exprs = [c for c, _ in checks]
    prog = scope.program(exprs)
    opt = optimise(prog, exprs, [], use_cse=use_cse)
    used = set()
    for e in [e for _, e in opt.statements] + list(opt.outputs):
        used |= sp.sympify(e).free_symbols
    names = printer.names
    args = ["x", "u", "p"] if any(s in used for s in inputs["u"]) else ["x", "p"]
    aliases = [(names[s], arr, i) for arr in args for i, s in enumerate(inputs[arr]) if s in used]
    lines = [(names[sym], printer.doprint(e), None) for sym, e in opt.statements]
    statuses = sorted({st for _, st in checks})
    doc = ("Every run-time check of the C's functions, each entry > 0 where it holds (statuses "
           f"{', '.join(statuses) or 'none'}): where one is not, the C returns that status or, for a "
           "chart pivot, solves the constrained system instead; a NaN entry fails, as in the C")
    return Exported("conditions", docstring(doc, "the C's checks"), args, ["c"], lines, aliases,
                    [("c", len(opt.outputs), 1, [printer.doprint(o) for o in opt.outputs])])


def render(dyn: Dynamics, prefix: str, use_cse: bool = True) -> str:
    """The Python module of a derived model's CasADi functions (``templates/casadi.py.j2``)."""
    from mmsgen.codegen.emit import environment, free_coordinates, sizes_of
    model = dyn.model
    # the header's sizes, but for the C's workspace and initial values
    sizes = {k: v for k, v in sizes_of(dyn, 0, 0).items() if k not in ("NPW", "NINIT", "NHOL_JAC")}
    from mmsgen.core.tolerances import TOL_CHART2, TOL_CONTACT, TOL_PARAMETER
    constants = {TOL_CHART2: VALUES["double"]["TOL_CHART2"], TOL_CONTACT: VALUES["double"]["TOL_CONTACT"],
                 TOL_PARAMETER: VALUES["double"]["TOL_PARAMETER"]}
    printer = CasadiPrinter(_Names(dyn), constants)
    inputs = inputs_of(dyn)
    chosen = [dyn.functions[n] for n in EXPORTED if n in dyn.functions and not dyn.functions[n].by_differences]
    functions = [exported(dyn, fn, printer, inputs, sizes, use_cse) for fn in chosen]
    functions.append(conditions(dyn, functions, printer, inputs, use_cse))
    # how the projection moves each free coordinate, as the C's move_free does
    free = [{**fc, "vec": [repr(float(c)) for c in fc.get("vec", ())]} for fc in free_coordinates(dyn, "")]
    step = not any(fn.by_differences for fn in dyn.functions.values())
    ctx = {
        "version": __version__, "prefix": prefix, "model_name": py_string(model.name),
        "source_name": py_comment(Path(model.source).name), "sizes": sizes,
        "states": [py_string(q.name) for q in dyn.states], "inputs": [py_string(q.name) for q in dyn.inputs],
        "parameters": [py_string(p.name) for p in model.parameters],
        "defaults": [repr(float(p.default)) for p in model.parameters],
        "lambdas": [py_string(q.name) for q in dyn.lambdas], "outputs": [py_string(q.name) for q in dyn.outputs],
        "functions": functions, "py_string": py_string, "free": free, "newton": NEWTON_ITERATIONS,
        "step": step and (not dyn.holonomic or "holonomic_jacobian" in dyn.functions),
        "completion": "velocity_completion" in dyn.functions,
    }
    return environment().get_template("casadi.py.j2").render(**ctx)
