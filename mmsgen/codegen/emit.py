"""Emit the C of a derived model: ``<name>.h`` and ``<name>.c`` from the Jinja2 templates.

Every function is described once (:class:`~mmsgen.derivation.dynamics.Function`); the header's prototypes,
size macros and index tables and the source's bodies are all rendered from that description, so
they cannot disagree.  Output is deterministic to the byte: no dates, no paths, no hash order.
"""
from __future__ import annotations

import functools
import heapq
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jinja2
import sympy as sp

from mmsgen import __version__
from mmsgen.core import layout
from mmsgen.model.validity import MAX_VALUE
from mmsgen.core.errors import status_text
from mmsgen.core.interface import BATCHED, STATUS, STATUS_DOC, index_macro, prefix_macro
from mmsgen.derivation.dynamics import Dynamics, Function, Quantity
from mmsgen.core.tolerances import DOC as TOL_DOC
from mmsgen.core.tolerances import TOL_CHART2, TOL_CONTACT, TOL_PARAMETER, VALUES
from mmsgen.derivation.cse import count_ops, optimise
from mmsgen.codegen.printer import C_NAMES, CPrinter, _double
from mmsgen.codegen.statements import Check, Comment, Let, Store
from mmsgen.core.options import Options
from mmsgen.core.text import c_comment, c_macro_name, c_string



def templates_dir() -> Path:
    """The Jinja2 templates, found in one place: the package ``mmsgen.templates``, which the
    repository's top-level ``templates/`` is (pyproject.toml maps it, for a wheel and an editable
    install alike)."""
    from mmsgen.templates import DIRECTORY
    return DIRECTORY


TEMPLATES = templates_dir()


@functools.lru_cache(maxsize=None)
def environment(directory: str = str(TEMPLATES)) -> jinja2.Environment:
    """The Jinja2 environment of the C templates, made once per process: compiling model.c.j2 takes
    a third of a second, which every generation in one process used to pay again."""
    return jinja2.Environment(loader=jinja2.FileSystemLoader(directory), undefined=jinja2.StrictUndefined,
                              trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
                              finalize=plain_c)


def plain_c(value):
    """Every value a C template prints, checked: ASCII, no control character but the newline, no
    trigraph. User text has none of these once through text.c_comment; anything else that has one
    reached the template unescaped, a bug in mmsgen, stopped here rather than written."""
    s = value if isinstance(value, str) else str(value)
    if not s.isascii() or UNSAFE_IN_C.search(s):
        raise ValueError(f"text reached a C template without mmsgen.core.text: {s[:60]!r}")
    return s


UNSAFE_IN_C = re.compile(r"[\x00-\x09\x0b-\x1f\x7f]|\?\?[=(/)'<!>-]")


def grouped(statements, equations: dict):
    """The same statements in a dependency order that keeps each equation of the derivation
    together: Kahn's algorithm by (phase of the statement's equation tag, previous position);
    a statement without a phase (CSE temporaries, helpers) takes the phase of its first user, so
    the emitted C reads equation by equation, in the order of the data flow (mmsgen.derivation.equations)."""
    index = {s: k for k, (s, _) in enumerate(statements)}
    deps = {s: [d for d in e.free_symbols if d in index] for s, e in statements}
    users: dict = {s: [] for s, _ in statements}
    for s, ds in deps.items():
        for d in ds:
            users[d].append(s)
    last = 1 + max((eq.phase for eq in equations.values() if eq.phase is not None), default=0)
    rank: dict = {}
    for s, _ in reversed(statements):          # users come later: ranks flow backwards
        eq = equations.get(s)
        r = eq.phase if eq is not None else None
        if r is None:
            r = min((rank[u] for u in users[s]), default=last)
        rank[s] = r
    missing = {s: len(ds) for s, ds in deps.items()}
    heap = [(rank[s], index[s], s) for s, n in missing.items() if n == 0]
    heapq.heapify(heap)
    out = []
    exprs = dict(statements)
    while heap:
        _, _, s = heapq.heappop(heap)
        out.append((s, exprs[s]))
        for u in users[s]:
            missing[u] -= 1
            if missing[u] == 0:
                heapq.heappush(heap, (rank[u], index[u], u))
    assert len(out) == len(statements)
    return out


@dataclass
class Rendered:
    header: str
    source: str
    ops: dict            # function -> operation count after CSE
    ops_before: dict     # function -> operation count before CSE
    timings: dict
    npw: int = 0         # size of the parameter workspace
    section_ops: dict = field(default_factory=dict)   # function -> {section of the derivation: operations after CSE}
    sizes: dict = field(default_factory=dict)         # the header's size macros (sizes_of): NAME -> value


def _checks_by_position(statements, checks) -> dict:
    """Each check under the last of the emitted ``statements`` it reads (None: it reads inputs only),
    and never before the check listed ahead of it: a singular state returns as soon as its cause is
    computed, with the same status as when every check came at the end (a wheel lying flat is a
    contact error, though the pivots it makes vanish are computed first)."""
    position = {sym: k for k, (sym, _) in enumerate(statements)}
    out: dict = {}
    floor = -1
    for cond, status in checks:
        reads = [position[f] for f in sp.sympify(cond).free_symbols if f in position]
        floor = max([floor] + reads)
        at = statements[floor][0] if floor >= 0 else None
        out.setdefault(at, []).append((cond, status))
    return out


def _workspace_values(dyn: Dynamics, hoist: set, entries: list, printer) -> dict:
    """C name -> literal of each parameter-workspace entry at the parameters' default values, for
    --fold-parameters: each entry evaluated exactly from its definition, then rounded once."""
    values = {q.symbol: sp.Float(repr(q.default), 30) for q in dyn.model.parameters}
    for sym, e in dyn.scope.defs.items():         # definition order is a dependency order
        if sym in hoist:
            values[sym] = sp.sympify(e).xreplace(values).evalf(30)
    # every entry is a parameter or a hoisted definition, so a number now
    return {printer.doprint(e): printer.doprint(sp.Float(values[e], 17)) for e in entries}


def finiteness_sum(n_outputs: int, first: int = 0) -> str:
    """The sum whose finiteness tests every output at once, as a C expression over out<k>_: pairwise,
    out0_ + out1_ + (out2_ + out3_) + (out4_ + out5_ + (out6_ + out7_)) + ..., so that the test
    waits on about log2(n) dependent additions after the last output rather than n - 1 (C adds
    left to right, so only a sum on the right is parenthesised). Summed left to right, the test
    cost the bicycle's rhs about 9 ns a call, 3% of a simulation step."""
    level = [(f"out{k}_", False) for k in range(first, first + n_outputs)] or [("0", False)]
    while len(level) > 1:
        pairs = [(f"{a} + ({b})" if b_sum else f"{a} + {b}", True)
                 for (a, _), (b, b_sum) in zip(level[0::2], level[1::2])]
        level = pairs + level[len(pairs) * 2:]
    return level[0][0]


def declared_size(size: str, PREFIX: str, count: int, ones=frozenset()) -> str:
    """The size in an array declaration: the macros of ``size`` ('NX', 'NX * NIN', '3'), or 1 when
    the array is empty (ISO C forbids zero-size arrays; the macro keeps the true count). A factor
    of a product that is 1 in this model (``ones``: NHOL of a single contact) is left out, so the
    product has no multiplication without effect (MISRA C:2012 2.2)."""
    if count == 0:
        return "1"
    factors = [x.strip() for x in size.split("*")]
    if len(factors) > 1:
        factors = [f for f in factors if f not in ones] or factors[:1]
    return " * ".join(f if f.isdigit() else f"{PREFIX}_{f}" for f in factors)


c_identifier_upper = c_macro_name     # the header's macros' tails (mmsgen.core.text)


def commented(q: Quantity) -> Quantity:
    """``q`` with its unit and its description as they may stand in a C comment (text.c_comment):
    the only form in which a quantity's text reaches the templates."""
    return Quantity(q.name, c_comment(q.unit), c_comment(q.doc))


def index_macros(dyn: Dynamics, PREFIX: str, pw_names: list) -> dict:
    """The header's index macro of every entry of each array the emitted functions read or write,
    by argument name: the state x (and its derivative xdot), inputs u, parameters p, the parameter
    workspace pw, multipliers lambda, velocity residuals, holonomic residuals, outputs y and energy.
    Arrays without one (the row-major Jacobians) are indexed by number. Two entries whose names
    differ only in case would get one macro: refused here, with their names."""
    rows = [q.name[len("cv_"):] for q in dyn.velocity_rows]
    names = {"x": [q.name for q in dyn.states], "xdot": [q.name for q in dyn.states],
             "u": [q.name for q in dyn.inputs], "p": [q.name for q in dyn.params], "pw": pw_names,
             "lambda": rows, "velocity": rows, "holonomic": [q.name for q in dyn.holonomic],
             "y": [q.name for q in dyn.outputs], "energy": ["T", "V", "E"]}
    index = {arr: [index_macro(PREFIX, arr, n) for n in entries] for arr, entries in names.items()}
    for arr, macros in index.items():
        if len(set(macros)) != len(macros):
            twice = sorted({m for m in macros if macros.count(m) > 1})
            raise ValueError(f"names that differ only in case give one C macro: {', '.join(twice)}")
    return index


def scaled(name: str, v: float, suffix: str = "") -> str:
    """``name`` times the constant ``v`` as C, with no operation where v is 0 or +-1 (MISRA C:2012
    2.2: no operation without effect): 0.0, name, -(name) or (name * v)."""
    v = float(v)
    if v == 0:
        return _double(0.0, suffix)
    if v == 1:
        return name
    if v == -1:
        return f"-({name})"
    return f"({name} * {_double(v, suffix)})"


def initial_names(dyn: Dynamics) -> list[str]:
    """What <prefix>_initial_state takes, in its order: the reference body's x and y on the ground and
    its yaw, roll and pitch (Meijaard's convention), the joint coordinates a coupling does not
    determine, then the independent velocities."""
    model = dyn.model
    followers = {fc for fc in dyn.free_coordinates if fc in model.coordinates}
    return (list(layout.POSE) + [c for c in model.coordinates if c not in followers]
            + [model.velocity_names[i] for i in dyn.independent])


def initial_values(dyn: Dynamics, PREFIX: str) -> list[dict]:
    """The entries of <prefix>_initial_state's input, with their macro, default, unit and the state
    entry each sets (None for x, y and the attitude, which set the position and the quaternion)."""
    model = dyn.model
    names = initial_names(dyn)
    macros = [index_macro(PREFIX, "init", n) for n in names]
    if len(set(macros)) != len(macros):
        twice = sorted({m for m in macros if macros.count(m) > 1})
        raise ValueError(f"an initial value's name is used twice (a joint or velocity named like x, y, yaw, roll "
                         f"or pitch?): {', '.join(twice)}")
    state = {q.name: q for q in dyn.states}
    fixed = {"x": ("m", "position of the reference body along the ground's forward axis"),
             "y": ("m", "position of the reference body along the ground's left axis"),
             "yaw": ("rad", "heading of the reference body about the down axis (positive turning right)"),
             "roll": ("rad", "lean of the reference body about its yawed forward axis (positive leaning right)"),
             "pitch": ("rad", "pitch of the reference body about its right axis (positive nose up); the "
                              "contacts usually fix it: it is then only the projection's start")}
    out = []
    for name, macro in zip(names, macros):
        if name in fixed:
            unit, doc = fixed[name]
            out.append(dict(name=name, macro=macro, unit=unit, doc=doc, target=None, default=0.0))
        else:
            q = state[name]
            out.append(dict(name=name, macro=macro, unit=q.unit, doc=q.doc, target=index_macro(PREFIX, "x", name),
                            default=float(model.nominal.get(name, 0.0))))
    return out


def assembly_joints(model, initial: list, closing: set) -> list[dict]:
    """The initial values that move a loop (its chain's joints, not those it solves for): the C's
    initial_state walks them from their nominal values, so that it closes each loop in the nominal
    angles' assembly (a four-bar's elbow up or down) rather than in whichever is nearest the
    nominal solved coordinates."""
    from mmsgen.model.configuration import loop_chain
    on_chain = {model.bodies[j].joint.coordinate: model.bodies[j].joint.type
                for lp in model.loops for j in loop_chain(model, lp)}
    return [dict(e, revolute=on_chain[e["name"]] == "revolute") for e in initial
            if e["target"] is not None and e["name"] in on_chain and e["name"] not in closing]


def frame_conventions(model) -> dict:
    """The numbers <prefix>_initial_state and the attitude helpers need: the ground's up, forward and
    left axes, and the quaternion q0 of the rotation taking the reference body's (up, forward) axes
    onto the ground's (the attitude (0, 0, 0))."""
    from mmsgen.core.rotations import frame_rotation, rotation_to_quat
    up = [float(c) for c in model.ground.up]
    fwd = [float(c) for c in model.ground.forward]
    left = [float(c) for c in model.ground.left]
    q0 = [float(c) for c in rotation_to_quat(frame_rotation(model.reference, model.ground))]
    return dict(up=up, forward=fwd, left=left, q0=q0, ref_up=[float(c) for c in model.reference.up],
                ref_forward=[float(c) for c in model.reference.forward])


LONG_FUNCTION = 5000   # statements: a longer function keeps its intermediates in an array of its own


PART = 1000            # statements of such a function computed by one static function of its own


@dataclass
class Body:
    """The statements of one function, or of its optional outputs' block, ready to print: the
    typed lines (:mod:`mmsgen.codegen.statements`), the output assignments (array, index macro,
    expression, label) and the finiteness test over those outputs."""
    lines: list
    assigns: list
    check_sum: str


@dataclass
class CFunction:
    """What the templates print of one emitted function (``templates/kernels/functions.c.j2``)."""
    name: str
    doc: str
    equation: str
    args: list
    outputs: list                   # (array, declared size)
    internal: bool = False          # static: only the file's own functions call it
    fallback: str | None = None     # the call that takes over where the chart is left
    by_differences: bool = False    # written by the template from <prefix>_residuals
    wraps: str | None = None        # a thin wrapper of this function (wrapped_call: its arguments)
    wrapped_call: str = ""
    scratch: list = field(default_factory=list)     # a wrapper's arrays for outputs it does not return
    aliases: dict = field(default_factory=dict)     # array -> [(name, index macro)] of the inputs it reads
    literals: list = field(default_factory=list)    # --fold-parameters: (name, literal) of the workspace entries
    body: Body = field(default_factory=lambda: Body([], [], ""))
    optional: Body | None = None    # the block that computes the optional outputs, when given
    optional_arg: str | None = None
    parts: list = field(default_factory=list)       # a very long function: parts of statements into w_
    workspace: int = 0
    ops: int = 0
    ops_before: int = 0
    required_ops: int = 0           # of the required outputs alone (what a wrapper runs)
    empty: list = field(default_factory=list)       # outputs of no entry here (d xdot / du without inputs)

    @property
    def call_args(self) -> str:
        return ", ".join(list(self.args) + [arg for arg, _ in self.outputs])

    # the templates' historical names
    @property
    def lines(self) -> list:
        return self.body.lines if self.body else []

    @property
    def assigns(self) -> list:
        return self.body.assigns if self.body else []

    @property
    def check_sum(self) -> str:
        return self.body.check_sum if self.body else ""


def in_workspace(lines: list, assigns: list, inputs: dict, later=(), later_assigns=()) -> tuple:
    """A very long function as parts of PART statements, each a static function that keeps the
    intermediates in w_, one array of the caller's: w_[k] instead of a named constant, and each
    input (``inputs``: alias -> x[...], or a baked literal) read in place. A compiler allocates
    registers over the live ranges of a function's values in more than linear time: a 64-trailer
    rhs of 30,000 constants took gcc -O1 over 8 minutes, nearly all of it in register allocation,
    and one array in one function does not help (the compiler forwards its stores to its loads).
    Part by part, compiling is linear again; the code runs a little slower (a load and a store per
    statement across parts), for models far beyond a microcontroller's anyway. Returns the parts'
    lines, the outputs, the array's length, and ``later`` and ``later_assigns`` (the optional
    outputs' lines and assignments, which read the parts' intermediates) with the same names
    replaced."""
    slot = dict(inputs)
    n = 0
    for line in lines:
        if line.kind == "let":
            slot[line.name] = f"w_[{n}]"
            n += 1
    ident = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

    def sub(text):
        return ident.sub(lambda m: slot.get(m.group(0), m.group(0)), text)
    parts: list = []
    part: list = []
    count = 0
    for line in lines:
        if line.kind == "let":
            if count == PART:
                parts.append(part)
                part, count = [], 0
            part.append(Store(slot[line.name], sub(line.expr)))
            count += 1
        elif line.kind == "check":
            part.append(Check(sub(line.condition), line.status))
        else:
            part.append(line)
    parts.append(part)
    renamed = [Let(x.name, sub(x.expr)) if x.kind == "let" else Check(sub(x.condition), x.status)
               if x.kind == "check" else x for x in later]

    def outputs(items):
        return [(var, arg, at, sub(expr), label) for var, arg, at, expr, label in items]
    return parts, outputs(assigns), n, renamed, outputs(later_assigns)


@dataclass
class Emission:
    """What every function of one model is emitted with: the printer, the index macros, the input
    arrays' aliases, the hoisted parameter-only definitions and the workspace's literals."""
    dyn: Dynamics
    printer: CPrinter
    PREFIX: str
    prefix: str
    index: dict
    input_arrays: dict
    hoist: set
    literals: dict
    use_cse: bool
    progress: Any = None            # a callable (stage, seconds), or None
    ones: frozenset = frozenset()   # the size macros that are 1 in this model (declared_size)


def statements(em: Emission, opt, by_section: dict) -> list:
    """The typed lines of a CSE'd program: its statements equation by equation (a comment where the
    equation changes), each check right after the last statement it reads (nothing stays live to
    the end for it)."""
    printer, equations = em.printer, em.dyn.scope.equations
    emitted = list(grouped(opt.statements, equations))
    checks_after = _checks_by_position(emitted, opt.checks)
    lines: list = [Check(printer.doprint(c), st) for c, st in checks_after.get(None, [])]
    last = None
    for sym, e in emitted:
        eq = equations.get(sym)
        sec = eq.comment if eq is not None else None
        if sec and sec != last:
            lines.append(Comment(sec))
            last = sec
        lines.append(Let(printer.doprint(sym), printer.doprint(e)))
        lines += [Check(printer.doprint(c), st) for c, st in checks_after.get(sym, [])]
        key = last or "inputs and first temporaries"
        by_section[key] = by_section.get(key, 0) + count_ops([e])
    return lines


def assignments(em: Emission, outputs: list, exprs: list, first: int = 0) -> list:
    """(variable, array, index macro, C expression, label) of each output, the variables out<k>_
    numbered from ``first``."""
    out, k = [], 0
    for arg, _size, values, quantities in outputs:
        for i, _ in enumerate(values):
            label = quantities[i].name if i < len(quantities) else ""
            at = em.index[arg][i] if arg in em.index else str(i)
            out.append((f"out{first + k}_", arg, at, em.printer.doprint(exprs[k]), label))
            k += 1
    return out


def optimised(em: Emission, name: str, prog, outputs, checks, reserved=()):
    """CSE of one program (:func:`mmsgen.derivation.cse.optimise`), a long one reported."""
    t_fn = time.perf_counter()
    opt = optimise(prog, outputs, checks, use_cse=em.use_cse, reserved=reserved)
    if em.progress and time.perf_counter() - t_fn > 2.0:     # a long generation shows where it is
        em.progress(f"cse {name}", time.perf_counter() - t_fn)
    return opt


def read_names(em: Emission, *opts) -> set:
    """The C names the optimised programs read."""
    used = set()
    for opt in opts:
        for e in [e for _, e in opt.statements] + list(opt.outputs) + [c for c, _ in opt.checks]:
            used |= {em.printer.doprint(f) for f in sp.sympify(e).free_symbols}
    return used


def emitted_function(em: Emission, fn: Function, outputs, prog, extra=None) -> tuple[CFunction, dict]:
    """One function's C from its program: CSE'd, its inputs aliased, its statements typed, and, for
    a function with optional outputs, ``extra`` = (their program, their expressions): their block
    computed after the others, from the same statements, only when the caller asks for them.
    Returns the function and its operation counts (after and before CSE, the required outputs'
    alone)."""
    dyn, scope = em.dyn, em.dyn.scope
    args = ["p"] if fn.name == "prepare" else ["pw" if a == "p" else a for a in fn.args]
    required = [o for o in fn.outputs if o[0] not in fn.optional]
    if fn.by_differences:      # the template writes it from <prefix>_residuals
        return CFunction(name=fn.name, doc=c_comment(fn.doc), equation=c_comment(fn.equation), args=args,
                         internal=fn.internal, by_differences=True, aliases={a: [] for a in args}, literals=[],
                         outputs=[(arg, declared_size(size, em.PREFIX, 1, em.ones)) for arg, size, _, _ in fn.outputs],
                         body=Body([], [], ""), parts=[]), {"after": 0, "before": 0, "required": 0}
    checks = (scope.checks_for(prog, em.hoist, guarded=fn.name != "prepare")
              + (scope.prepare_checks if fn.name == "prepare" else []))
    opt = optimised(em, fn.name, prog, outputs, checks)
    ops = count_ops([e for _, e in opt.statements] + opt.outputs)
    counts: dict[str, Any] = {"after": ops, "before": count_ops([e for _, e in prog] + outputs), "required": ops}
    by_section: dict = {}
    lines = statements(em, opt, by_section)
    by_section["outputs"] = count_ops(opt.outputs)
    assigns = assignments(em, required, opt.outputs)
    body = Body(lines, assigns, finiteness_sum(len(opt.outputs)))
    optional, opt2 = None, None
    if extra is not None:
        prog2, outputs2 = extra
        defined = {s for s, _ in prog}
        checks2 = [c for c in scope.checks_for(prog + prog2, em.hoist) if c not in checks]
        reserved = {em.printer.doprint(s) for s, _ in opt.statements}
        opt2 = optimised(em, f"{fn.name} ({', '.join(fn.optional)})", prog2, outputs2, checks2, reserved)
        ops2 = count_ops([e for _, e in opt2.statements] + opt2.outputs)
        counts["after"] += ops2
        counts["before"] += count_ops([e for _, e in prog2] + outputs2)
        optional_sections: dict = {}
        lines2 = statements(em, opt2, optional_sections)
        optional_sections["outputs"] = count_ops(opt2.outputs)
        n_required = len(opt.outputs)
        assigns2 = assignments(em, [o for o in fn.outputs if o[0] in fn.optional], opt2.outputs, n_required)
        optional = Body(lines2, assigns2, finiteness_sum(len(opt2.outputs), first=n_required))
        assert not defined & {s for s, _ in prog2}
    counts["required_sections"] = dict(by_section)
    if optional is not None:       # the optional block's sections added to the function's
        for key, n in optional_sections.items():
            by_section[key] = by_section.get(key, 0) + n
    counts["sections"] = by_section
    used = read_names(em, *([opt] + ([opt2] if opt2 is not None else [])))
    aliases = {arr: [(nm, i) for nm, i in em.input_arrays[arr] if nm in used] for arr in args}
    baked = []
    if em.literals and fn.name != "prepare":       # --fold-parameters: the workspace as literals
        baked = [(nm, em.literals[nm]) for nm, _ in aliases.get("pw", [])]
        aliases["pw"] = []
    workspace, parts = 0, []
    if sum(1 for line in lines if line.kind == "let") > LONG_FUNCTION:
        inputs = {nm: f"{arr}[{i}]" for arr, pairs in aliases.items() for nm, i in pairs}
        inputs.update({nm: value for nm, value in baked})
        parts, assigns, workspace, later, later_assigns = in_workspace(
            lines, assigns, inputs, optional.lines if optional else (), optional.assigns if optional else ())
        body = Body([], assigns, body.check_sum)
        if optional is not None:
            optional = Body(later, later_assigns, optional.check_sum)
        baked = []
        aliases = {arr: [] for arr in aliases}
    fallback = None
    if fn.name == "dynamics" and "motion_terms" in dyn.functions:
        # a chart test failing sends the call to the solve of (9)-(10) that needs no chart
        fallback = f"{em.prefix}_unreduced(x, u, pw, xdot, lambda)"
    return CFunction(
        name=fn.name, doc=c_comment(fn.doc), equation=c_comment(fn.equation), args=args, internal=fn.internal,
        fallback=fallback, outputs=[(arg, declared_size(size, em.PREFIX, len(exprs), em.ones)) for arg, size, exprs, _ in fn.outputs],
        aliases=aliases, literals=baked, body=body, optional=optional,
        empty=[arg for arg, _, exprs, _ in fn.outputs if not exprs and arg not in fn.optional],
        optional_arg=fn.optional[0] if fn.optional else None, parts=parts, workspace=workspace,
        ops=counts["after"], ops_before=counts["before"], required_ops=counts["required"]), counts


def wrapper(em: Emission, fn: Function, wrapped_fn: Function, wrapped: CFunction, ops: int) -> CFunction:
    """A function that is another with some of its outputs left out: one call, no computation of
    its own. An optional output it does not return is passed as NULL (the rhs: the dynamics without
    the multipliers), a required one as a scratch array of the wrapper's (the input map: the
    completion's optional block, the dependent velocities computed on the way)."""
    args = ["pw" if a == "p" else a for a in fn.args]
    mine = {arg for arg, _, _, _ in fn.outputs}
    scratch, call = [], list(args)
    for arg, size, exprs, _ in wrapped_fn.outputs:
        if arg in mine:
            call.append(arg)
        elif arg in wrapped_fn.optional:
            call.append("NULL")
        else:
            scratch.append((f"{arg}_", declared_size(size, em.PREFIX, len(exprs), em.ones)))
            call.append(f"{arg}_")
    return CFunction(name=fn.name, doc=c_comment(fn.doc), equation=c_comment(fn.equation), args=args,
                     internal=fn.internal, wraps=fn.wrapper_of, scratch=scratch, wrapped_call=", ".join(call),
                     outputs=[(arg, declared_size(size, em.PREFIX, len(exprs), em.ones)) for arg, size, exprs, _ in fn.outputs],
                     aliases={a: [] for a in args}, literals=[], body=Body([], [], ""), parts=[], ops=ops,
                     ops_before=wrapped.ops_before)


def render(dyn: Dynamics, options: Options = Options(), progress=None, hoist_parameters: bool = True) -> Rendered:
    """The header and the source of a derived model, as ``options`` asks (prefix, real type, CSE)."""
    model = dyn.model
    options = options.named(model.name)
    prefix, real = options.prefix or model.name, options.real
    PREFIX = prefix_macro(prefix)
    names = dict(dyn.symbol_names)
    names[TOL_CONTACT] = f"{PREFIX}_TOL_CONTACT"
    names[TOL_PARAMETER] = f"{PREFIX}_TOL_PARAMETER"
    names[TOL_CHART2] = f"{PREFIX}_TOL_CHART2"
    printer = CPrinter(names, real=real, macro_prefix=PREFIX)
    suffix = "f" if real == "float" else ""
    t0 = time.perf_counter()
    scope = dyn.scope
    position = {sym: k for k, sym in enumerate(scope.defs)}
    # parameter-only definitions are hoisted into <prefix>_prepare and read from the workspace pw
    hoist = scope.constant_defs(set(model.parameter_symbols)) if hoist_parameters else set()
    programs: dict = {}
    frontier: set = set()
    for fn in dyn.functions.values():
        if fn.wrapper_of:
            continue
        required = [e for arg, _, exprs, _ in fn.outputs if arg not in fn.optional for e in exprs]
        prog = scope.program(required + scope.global_checks, leaves=hoist)
        extra = None
        if fn.optional:
            optional = [e for arg, _, exprs, _ in fn.outputs if arg in fn.optional for e in exprs]
            extra = (scope.program(optional, leaves=hoist | {s for s, _ in prog}), optional)
        programs[fn.name] = (required, prog, extra)
        for p_ in [prog] + ([extra[0]] if extra else []):
            for e in [e for _, e in p_] + required + (extra[1] if extra else []) + \
                     [c for c, _ in scope.checks_for(p_, hoist | {s for s, _ in prog})]:
                frontier |= {f for f in sp.sympify(e).free_symbols if f in hoist}
    hoisted = sorted(frontier, key=position.__getitem__)
    params = list(model.parameter_symbols)
    pw_names = [f"p_{q.name}" for q in dyn.params] + [printer.doprint(f) for f in hoisted]
    literals = _workspace_values(dyn, hoist, params + hoisted, printer) if dyn.folded else {}
    index = index_macros(dyn, PREFIX, pw_names)
    input_arrays = {arr: [(nm, index[arr][i]) for i, nm in enumerate(names_)] for arr, names_ in (
        ("x", [f"x_{q.name}" for q in dyn.states]), ("u", [f"u_{q.name}" for q in dyn.inputs]),
        ("p", [f"p_{q.name}" for q in dyn.params]), ("pw", pw_names))}
    input_arrays["t"] = []
    prepare = Function("prepare", "Parameter workspace: the parameters and every subexpression of them",
                       "the parameter-only part of all functions, evaluated once per parameter set",
                       ["p"], [("pw", "NPW", params + hoisted,
                                [Quantity(q.name) for q in dyn.params] + [Quantity(f.name) for f in hoisted])])
    programs["prepare"] = (params + hoisted, scope.program(params + hoisted, guards=False), None)
    ones = frozenset(k for k, v in sizes_of(dyn, len(pw_names), len(initial_names(dyn))).items() if v == 1)
    em = Emission(dyn, printer, PREFIX, prefix, index, input_arrays, hoist, literals, options.use_cse, progress, ones)
    emitted: dict = {}
    ops: dict = {}
    ops_before: dict = {}
    section_ops: dict = {}
    required_ops: dict = {}
    required_sections: dict = {}
    for fn in [prepare] + list(dyn.functions.values()):
        if fn.wrapper_of:
            continue
        outputs, prog, extra = programs[fn.name]
        emitted[fn.name], counts = emitted_function(em, fn, outputs, prog, extra)
        ops[fn.name], ops_before[fn.name] = counts["after"], counts["before"]
        required_ops[fn.name] = counts["required"]
        section_ops[fn.name] = counts.get("sections", {})
        required_sections[fn.name] = counts.get("required_sections", {})
    functions = []
    for fn in [prepare] + list(dyn.functions.values()):
        if fn.wrapper_of:       # what the wrapped function computes for this one's outputs
            wrapped_fn, wrapped = dyn.functions[fn.wrapper_of], emitted[fn.wrapper_of]
            wants_optional = bool({arg for arg, _, _, _ in fn.outputs} & set(wrapped_fn.optional))
            ops[fn.name] = ops[fn.wrapper_of] if wants_optional else required_ops[fn.wrapper_of]
            ops_before[fn.name] = ops_before[fn.wrapper_of]
            section_ops[fn.name] = section_ops[fn.wrapper_of] if wants_optional else required_sections[fn.wrapper_of]
            functions.append(wrapper(em, fn, wrapped_fn, wrapped, ops[fn.name]))
        else:
            functions.append(emitted[fn.name])
    t_cse = time.perf_counter() - t0
    if progress:
        progress("cse+printing", t_cse)
    ctx = context(dyn, options, functions, ops, index, pw_names, suffix)
    env = environment()
    header = env.get_template("model.h.j2").render(**ctx)
    source = env.get_template("model.c.j2").render(**ctx)
    return Rendered(header, source, ops, ops_before, {"cse+printing": t_cse}, len(pw_names), section_ops,
                    ctx["sizes"])


def free_coordinates(dyn: Dynamics, PREFIX: str) -> list[dict]:
    """How the projection moves each free coordinate: a joint coordinate of the state (with its
    role), the height along the vertical, or a turn of B0 about a body axis."""
    model = dyn.model
    closing = {c for lp in model.loops for c in lp.solve_for}
    coupled = {cp.follower for cp in model.couplings}
    role = {fc: "closes a loop" if fc in closing else "follower of a coupling" if fc in coupled
            else "keeps the contacts on the ground" for fc in model.coordinates}
    free = []
    for fc in dyn.free_coordinates:
        if fc in model.coordinates:         # a coupling's follower or a loop's: a joint coordinate of the state
            free.append(dict(kind="joint", name=fc, index=index_macro(PREFIX, "x", fc), role=role[fc],
                             at=[q.name for q in dyn.states].index(fc)))
        elif fc == "height":
            free.append(dict(kind="height", vec=[float(c) for c in model.ground.up]))
        else:
            axis = model.reference.left if fc == "pitch" else model.reference.forward
            free.append(dict(kind="rotation", name=fc, vec=[float(c) for c in axis]))
    return free


def initial_conventions(dyn: Dynamics, PREFIX: str, initial: list) -> dict:
    """What <prefix>_initial_state needs beyond the frame conventions: the followers' nominal
    values (the projection solves them), whether there are loops, and the loops' assembly."""
    model = dyn.model
    closing = {c for lp in model.loops for c in lp.solve_for}
    coupled = {cp.follower for cp in model.couplings}
    conventions = frame_conventions(model)
    # a coupling's or a loop's followers start at their nominal values: the projection solves them
    conventions["followers"] = [dict(index=index_macro(PREFIX, "x", fc), name=fc,
                                     value=float(model.nominal.get(fc, 0.0)),
                                     role="closes a loop" if fc in closing else "follows a coupling"
                                     if fc in coupled else "keeps the contacts on the ground")
                                for fc in dyn.free_coordinates if fc in model.coordinates]
    conventions["loops"] = bool(model.loops)
    conventions["assembly"] = assembly_joints(model, initial, closing)
    return conventions


def contact_forces_table(dyn: Dynamics, suffix: str, lambda_macros: list) -> dict:
    """What <prefix>_contact_forces and <prefix>_contacts_valid need (kernels/contact_forces.c.j2):
    each contact's multipliers (their index macros) and how its rows read (``axes``: F0's three axes, so N =
    lambda . up0; ``lateral``: a skate's normal and lateral rows; ``normal``: a point support's one
    row), and up0 = R(q)^T up, the ground's vertical in F0, as C in the unit quaternion (w, a, b, d)."""
    from mmsgen.model.contact_types import contact_rows, redundant_contacts_of
    model = dyn.model
    one, two = _double(1.0, suffix), _double(2.0, suffix)
    R = [[f"({one} - ({two} * ((b * b) + (d * d))))", f"({two} * ((a * b) - (w * d)))", f"({two} * ((a * d) + (w * b)))"],
         [f"({two} * ((a * b) + (w * d)))", f"({one} - ({two} * ((a * a) + (d * d))))", f"({two} * ((b * d) - (w * a)))"],
         [f"({two} * ((a * d) - (w * b)))", f"({two} * ((b * d) + (w * a)))", f"({one} - ({two} * ((a * a) + (b * b))))"]]
    up = [float(c) for c in model.ground.up]
    up0 = [" + ".join(scaled(R[j][i], up[j], suffix) for j in range(3) if up[j] != 0) for i in range(3)]
    rows = [dict(index=i, name=c_comment(name), lam=lambda_macros[k:k + n],
                 kind="axes" if directions == ("axes",) else "lateral" if n > 1 else "normal")
            for i, (name, k, directions, n) in enumerate(contact_rows(model))]
    redundant = sorted(redundant_contacts_of(model, dyn.redundant))
    return dict(contacts=rows, up0=up0, judged=not redundant,
                unjudged=c_comment(", ".join(c.name for c in model.contacts)))


def sizes_of(dyn: Dynamics, n_workspace: int, n_initial: int) -> dict:
    """The header's size macros (NAME -> value)."""
    model = dyn.model
    return dict(NX=len(dyn.states), NQ=layout.n_configuration(model.n_joints), NV=len(dyn.independent),
                ND=len(dyn.dependent), NVEL=len(model.velocity_names), NIN=len(dyn.inputs),
                NP=len(dyn.params), NPW=n_workspace, NLAMBDA=len(dyn.lambdas), NHOL=len(dyn.holonomic),
                NFREE=len(dyn.free_coordinates), NHOL_JAC=len(dyn.holonomic) * len(dyn.free_coordinates),
                NY=len(dyn.outputs), NINIT=n_initial, NCONTACT=len(model.contacts))


def context(dyn: Dynamics, options: Options, functions: list, ops: dict, index: dict, pw_names: list,
            suffix: str) -> dict:
    """The templates' context. User text reaches it only through c_comment: the model itself is
    not passed."""
    model = dyn.model
    prefix, real = options.prefix or model.name, options.real
    PREFIX = prefix_macro(prefix)
    initial = initial_values(dyn, PREFIX)
    sizes = sizes_of(dyn, len(pw_names), len(initial))
    return dict(
        initial=[dict(e, unit=c_comment(e["unit"]), doc=c_comment(e["doc"])) for e in initial],
        conventions=initial_conventions(dyn, PREFIX, initial), n_contacts=len(model.contacts),
        prefix=prefix, PREFIX=PREFIX, description=c_comment(model.description or model.name),
        has_couplings=bool(model.couplings), has_loops=bool(model.loops), inclined=model.ground.incline != 0,
        source_name=c_comment(Path(model.source).name),
        source_hash=model.source_hash, version=__version__, sizes=sizes,
        states=[commented(q) for q in dyn.states], inputs=[commented(q) for q in dyn.inputs],
        params=[(commented(q), par.default) for q, par in zip(dyn.params, model.parameters)],
        lambdas=[commented(q) for q in dyn.lambdas], holonomic=[commented(q) for q in dyn.holonomic],
        outputs=[commented(q) for q in dyn.outputs],
        functions=functions, status=list(STATUS.items()), status_doc=STATUS_DOC,
        status_texts=[c_string(status_text(code)) for code in range(max(STATUS.values()) + 1)],   # the C's table
        free=free_coordinates(dyn, PREFIX), independent=[model.velocity_names[i] for i in dyn.independent],
        independent_index=dyn.independent, dependent_index=dyn.dependent,
        unreduced="motion_terms" in dyn.functions, completion="velocity_completion" in dyn.functions,
        vprojection="constraint_matrix" in dyn.functions,
        dependent=[model.velocity_names[i] for i in dyn.dependent], spin_free=dyn.spin_free,
        # each computation once: a wrapper's operations are the wrapped function's
        total_ops=sum(ops[f.name] for f in functions if f.name != "prepare" and not f.wraps),
        ident=c_identifier_upper, index=index,
        workspace=list(zip(pw_names, index["pw"])), n_params=len(dyn.params),
        double=lambda v: _double(float(v)),
        batched=BATCHED, redundant=dyn.redundant, free_names=dyn.free_coordinates, real=real,
        has_inputs="inputs" in dyn.functions,
        # the steps' derivatives: the rhs's Jacobians and those of the completion and the heights
        step_jacobians="jacobian" in dyn.functions and (not dyn.holonomic or "height_jacobian" in dyn.functions)
        and ("velocity_completion" not in dyn.functions or "completion_jacobian" in dyn.functions),
        dim=lambda key: "1" if sizes[key] == 0 else f"{PREFIX}_{key}",
        # index * SIZE, or the index alone where SIZE is 1 (no operation without effect: MISRA C:2012 2.2)
        times=lambda i, macro: i if sizes.get(macro.replace(f"{PREFIX}_", "", 1)) == 1 else f"({i} * {macro})",
        L=lambda v: _double(float(v), suffix),
        scaled=lambda name, v: scaled(name, v, suffix),
        scaled_sum=lambda terms, array: " + ".join(
            scaled(f"{array}[{m}]", v, suffix) for m, v in terms if v != 0),
        math=[(m, C_NAMES[m] + suffix) for m in sorted(set(C_NAMES))], max_value=MAX_VALUE,
        tolerances=[(k, v, TOL_DOC[k]) for k, v in VALUES[real].items()],
        forces=contact_forces_table(dyn, suffix, index["lambda"]) if model.contacts else None,
    )
