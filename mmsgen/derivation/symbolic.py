"""Intermediate quantities as named symbols, and derivatives through them.

The recursions of the paper produce, body after body, rotations, twists, wrenches and inertias.
Inlining them would make the expressions swell (PyDy's bicycle reached a million operations);
instead every such quantity becomes a fresh symbol the moment it is produced (:meth:`Scope.let`),
so each definition stays a few operations long and the emitted code reads in derivation order.

Time derivatives (for Hdot nu, §5 eq. 12) and other directional derivatives are taken by forward
mode through the same definitions (:meth:`Scope.derivative`): d t_k = sum_s (d e_k / d s) d s,
memoised per symbol, so their cost grows linearly with the definitions, never with inlined size.
"""
from __future__ import annotations

import itertools
import re

import sympy as sp
from typing import Any

_TRIVIAL_TYPES = (sp.Symbol, sp.Number, sp.NumberSymbol)


def _is_trivial(expr: sp.Expr) -> bool:
    if isinstance(expr, _TRIVIAL_TYPES):
        return True
    if isinstance(expr, sp.Mul) and len(expr.args) == 2:
        a, b = expr.args
        return isinstance(a, sp.Number) and isinstance(b, sp.Symbol) and a in (-1, sp.Integer(-1))
    return False


def dependency_order(roots, deps_of, key, done=None) -> list:
    """Depth-first emission order: each node after its dependencies, ties broken by ``key``
    (iterative, so deep chains never hit the recursion limit). ``done`` may carry nodes already
    emitted across calls."""
    done = set() if done is None else done
    order = []
    for root in roots:
        work = [(root, False)]
        while work:
            node, expanded = work.pop()
            if node in done:
                continue
            if expanded:
                done.add(node)
                order.append(node)
                continue
            work.append((node, True))
            work.extend((d, False) for d in sorted((d for d in deps_of(node) if d not in done), key=key, reverse=True))
    return order


class Scope:
    """An ordered set of definitions ``symbol = expression`` (a straight-line program)."""

    def __init__(self):
        self.defs: dict[sp.Symbol, sp.Expr] = {}
        self.opaque: set[sp.Symbol] = set()       # bound values that derivatives must not enter
        self.adopted: set[sp.Symbol] = set()      # a model's derived quantities (Scope.adopt)
        self.checks: list[tuple[sp.Expr, str]] = []  # (quantity that must be > 0, status name)
        self.global_checks: list[sp.Expr] = []        # checked by every function
        self.prepare_checks: list[tuple[sp.Expr, str]] = []  # of the parameters alone: checked by prepare only
        self.guarded: list[tuple[sp.Expr, sp.Symbol]] = []   # (check, the quantity it must accompany)
        self.equations: dict[sp.Symbol, Any] = {}  # the equation tag of each definition (mmsgen.derivation.equations)
        self._names: set[str] = set()
        self._memo: dict[tuple, sp.Expr] = {}
        self._counter = itertools.count()

    # -- definitions ------------------------------------------------------------------------------
    def _fresh(self, name: str) -> sp.Symbol:
        base = re.sub(r"[^A-Za-z0-9_]", "_", name)
        candidate = base
        while candidate in self._names:
            candidate = f"{base}_{next(self._counter)}"
        self._names.add(candidate)
        return sp.Symbol(candidate, real=True)

    def reserve(self, names):
        """Names used by inputs, so that no intermediate takes them."""
        self._names.update(names)

    def let(self, name: str, expr, eq=None) -> sp.Expr:
        """Name ``expr`` as a new intermediate, unless it is a number, a symbol or its negative;
        ``eq`` is the equation it implements (a tag of :mod:`mmsgen.derivation.equations`)."""
        expr = sp.sympify(expr)
        if _is_trivial(expr):
            return expr
        return self.define(name, expr, eq)

    def define(self, name: str, expr, eq=None) -> sp.Symbol:
        """Name ``expr`` as a new intermediate, whatever it is."""
        sym = self._fresh(name)
        self.defs[sym] = sp.sympify(expr)
        if eq is not None:
            self.equations[sym] = eq
        return sym

    def lets(self, name: str, exprs, suffixes=None, eq=None):
        suffixes = suffixes or [str(i) for i in range(len(exprs))]
        return tuple(self.let(f"{name}{s}", e, eq) for s, e in zip(suffixes, exprs))

    def adopt(self, sym: sp.Symbol, expr, eq=None) -> None:
        """Define an existing symbol (a model's derived quantity) by ``expr``: an intermediate like
        those of :meth:`define` (hoistable, differentiated through its definition), under its own
        name."""
        self.defs[sym] = sp.sympify(expr)
        self._names.add(sym.name)
        self.adopted.add(sym)
        if eq is not None:
            self.equations[sym] = eq

    def adopt_derived(self, derived, eq=None) -> None:
        """A model's derived quantities (``.symbol``, ``.expr``, in definition order) as the scope's
        definitions: every expression keeps them as symbols, and being of the parameters alone
        they are hoisted into <prefix>_prepare."""
        for d in derived:
            self.adopt(d.symbol, d.expr, eq)

    def bind(self, sym: sp.Symbol, expr, eq=None) -> None:
        """Give a placeholder symbol its value; derivatives treat it as a constant leaf."""
        self.defs[sym] = sp.sympify(expr)
        self.opaque.add(sym)
        self._names.add(sym.name)
        if eq is not None:
            self.equations[sym] = eq

    def require_positive(self, expr, status: str, everywhere: bool = False, prepare: bool = False) -> None:
        """The generated code returns ``status`` unless ``expr > 0`` (a guarded division).

        ``everywhere``: checked by every function, whether or not it needs ``expr`` otherwise
        (validity of the state itself). ``prepare``: a condition on the parameters alone, checked
        once per parameter set by <prefix>_prepare."""
        expr = sp.sympify(expr)
        if expr.is_number:
            if not expr > 0:
                raise ValueError(f"a quantity that must be positive is the constant {expr}")
            return
        if prepare:
            self.prepare_checks.append((expr, status))
            return
        self.checks.append((expr, status))
        if everywhere:
            self.global_checks.append(expr)

    # -- derivatives ---------------------------------------------------------------------------------
    def derivative(self, expr, seeds: dict, tag: str, through_bound: bool = False, eq=None) -> sp.Expr:
        """Directional derivative of ``expr``: leaves move with ``seeds`` (symbol -> rate).

        Intermediates are differentiated through their definitions (memoised under ``tag``; the
        derivatives are named d<tag>_<name> and implement ``eq``), opaque symbols and unseeded
        leaves are constants.
        """
        expr = sp.sympify(expr)
        total = sp.Integer(0)
        for s in sorted(expr.free_symbols, key=lambda s: s.name):
            ds = self._rate(s, seeds, tag, through_bound, eq)
            if ds != 0:
                total += sp.diff(expr, s) * ds
        return total

    def _rate(self, s, seeds, tag, through_bound=False, eq=None):
        """``through_bound``: differentiate bound placeholders through their values too (a full
        Jacobian), instead of freezing them (the time derivative of C v with v held)."""
        if s in seeds:
            return seeds[s]
        if s not in self.defs or (s in self.opaque and not through_bound):
            return sp.Integer(0)
        key = (tag, s)
        if key not in self._memo:
            d = self.defs[s]
            if d.is_Pow and d.base.is_Symbol and d.exp in (sp.S.Half, -sp.S.Half):
                # s = b^(+-1/2) differentiated in s itself: b^(-3/2) = s^3 and b^(-1/2) = 1/s, so
                # the rate needs no second square root and, for the inverse norm, no division
                db = self._rate(d.base, seeds, tag, through_bound, eq)
                # the rate of a norm's square is 2 (d . d'), inlined so that its 2 cancels the 1/2
                content, rest = sp.sympify(self.defs.get(db, db)).as_content_primitive()
                rate = (-content / 2 * s ** 3 if d.exp < 0 else content / (2 * s)) * rest
            else:
                rate = self.derivative(d, seeds, tag, through_bound, eq)
            self._memo[key] = self.let(f"d{tag}_{s.name}", rate, eq)
        return self._memo[key]

    def substituted(self, exprs, values: dict, tag: str) -> list:
        """``exprs`` with the leaves of ``values`` (symbol -> value) replaced through the
        intermediates: each one that depends on them is defined again, as <tag>_<name> with its
        equation's tag, and the others are kept (the inputs set to zero: the bias of M nu_dot = f + B u)."""
        exprs = [sp.sympify(e) for e in exprs]
        new = dict(values)
        for s, e in self.program(exprs, guards=False):        # a dependency order
            if any(f in new for f in e.free_symbols):
                new[s] = self.let(f"{tag}_{s.name}", e.xreplace(new), self.equations.get(s))
        return [e.xreplace(new) for e in exprs]

    # -- programs -------------------------------------------------------------------------------------
    def constant_defs(self, constants) -> set:
        """Definitions that depend on nothing but ``constants`` (the parameters): hoistable."""
        out = set()
        for s, e in self.defs.items():   # definition order is a dependency order
            if s not in self.opaque and all(f in constants or f in out for f in e.free_symbols):
                out.add(s)
        return out

    def hoist_constants(self, constants, outputs, eq=None):
        """Give every maximal constant subexpression (free symbols all ``constants`` or constant
        definitions) inside a non-constant definition or output a definition of its own, so that
        it can be evaluated once per parameter set; the constant factors of a product or terms of a
        sum are grouped.  Returns ``outputs`` rewritten."""
        constants = set(constants)
        const = self.constant_defs(constants)
        memo: dict = {}

        def is_const(e):
            fs = e.free_symbols
            return all(f in constants or f in const for f in fs)

        def hoisted(e):
            # -d of a derived quantity gets a definition of its own, as -(its expression) did when
            # derived quantities were written out: a trivial negation otherwise
            negated_derived = _is_trivial(e) and e.is_Mul and any(a in self.adopted for a in e.args)
            if e.is_Atom or (_is_trivial(e) and not negated_derived):
                return e
            if e not in memo:
                sym = self.define("pc", e, eq) if negated_derived else self.let("pc", e, eq)
                memo[e] = sym
                if isinstance(sym, sp.Symbol) and sym in self.defs:
                    const.add(sym)
            return memo[e]

        rewritten: dict = {}

        def rewrite(e):
            if e.is_Atom:
                return e
            if e not in rewritten:
                rewritten[e] = _rewrite(e)
            return rewritten[e]

        def _rewrite(e):
            if e.free_symbols and is_const(e):
                return hoisted(e)
            if isinstance(e, (sp.Add, sp.Mul)):
                cargs = [a for a in e.args if is_const(a)]
                others = [rewrite(a) for a in e.args if not is_const(a)]
                if len([a for a in cargs if a.free_symbols]) and (len(cargs) >= 2 or not cargs[0].is_Atom):
                    return e.func(hoisted(e.func(*cargs)), *others)
                args = cargs + others
            else:
                args = [rewrite(a) for a in e.args]
            # nothing inside changed: e itself, not a rebuilt copy (SymPy's flatten is the cost)
            return e if all(a is b for a, b in zip(args, e.args)) else e.func(*args)

        for sym in list(self.defs):
            if sym in const or sym in self.opaque:
                continue
            self.defs[sym] = rewrite(self.defs[sym])
        return [rewrite(sp.sympify(o)) for o in outputs]

    def program(self, outputs, leaves=frozenset(), guards=True) -> list[tuple[sp.Symbol, sp.Expr]]:
        """The definitions ``outputs`` need, in a dependency order (stable: definition order).
        Symbols in ``leaves`` are inputs of the program even if they have definitions. ``guards``:
        with what the guarding checks of the needed quantities read (not for the parameters' own
        program, where a parameter-only pivot is a value and its run-time test does not belong)."""
        position = {s: k for k, s in enumerate(self.defs)}
        needed, stack = set(), []
        for e in outputs:
            stack.extend(sp.sympify(e).free_symbols)
        pending = list(self.guarded) if guards else []
        while stack:
            while stack:
                s = stack.pop()
                if s in leaves:
                    continue
                if s in self.defs and s not in needed:
                    needed.add(s)
                    stack.extend(self.defs[s].free_symbols)
            # a check guarding a needed quantity brings what it reads (a pivot's row norm)
            for e, guard in list(pending):
                if guard in needed:
                    pending.remove((e, guard))
                    stack.extend(e.free_symbols)
        order = dependency_order(sorted(needed, key=position.__getitem__),
                                 lambda node: [d for d in self.defs[node].free_symbols if d in needed],
                                 position.__getitem__)
        return [(s, self.defs[s]) for s in order]

    def checks_for(self, program, leaves=frozenset(), guarded=True) -> list[tuple[sp.Expr, str]]:
        """The checks whose every symbol the program defines or takes as an input (``leaves``: the
        hoisted parameter-only quantities it reads from the workspace). A guard's test goes with
        the quantity it guards, and none at all with ``guarded`` false (the parameters' own
        program: a parameter-only pivot is a value there, not a chart to leave)."""
        defined = {s for s, _ in program}
        guard_of = {e: g for e, g in self.guarded}
        return [(e, st) for e, st in self.checks
                if all(f in defined or f in leaves or f not in self.defs for f in e.free_symbols)
                and (e not in guard_of or (guarded and guard_of[e] in defined))]

    def guard(self, expr, status: str, guarded: sp.Symbol) -> None:
        """require_positive for a test that must run wherever ``guarded`` is computed, even if
        nothing else there needs what the test reads (a pivot against its row's norm)."""
        self.require_positive(expr, status)
        if not sp.sympify(expr).is_number:
            self.guarded.append((sp.sympify(expr), guarded))

    def numeric(self, outputs, inputs):
        """A Python function of the ``inputs`` symbols computing ``outputs`` numerically through the
        program (for choosing pivots at a sample point; not for production use)."""
        from sympy.printing.pycode import PythonCodePrinter
        printer = PythonCodePrinter({"fully_qualified_modules": True})
        prog = self.program(outputs, leaves=set(inputs))
        args = [f"a{k}" for k in range(len(inputs))]
        names = {s: f"a{k}" for k, s in enumerate(inputs)}
        names.update({s: f"v{k}" for k, (s, _) in enumerate(prog)})
        rename = {s: sp.Symbol(n) for s, n in names.items()}

        def show(e):
            return printer.doprint(sp.sympify(e).xreplace(rename))
        lines = [f"def f({', '.join(args)}):", "    import math"]
        lines += [f"    {names[s]} = {show(e)}" for s, e in prog]
        lines.append("    return [" + ", ".join(show(o) for o in outputs) + "]")
        ns: dict = {}
        exec("\n".join(lines), ns)   # code generated here from SymPy expressions, never user text
        return ns["f"]

    def inline(self, expr):
        """Fully substitute intermediates (for small expressions and tests only)."""
        expr = sp.sympify(expr)
        prog = self.program([expr])
        for s, e in reversed(prog):
            expr = expr.xreplace({s: e})
        return expr
