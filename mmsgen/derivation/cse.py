"""Common-subexpression elimination of a straight-line program, in a deterministic order.

``sympy.cse`` runs once over all definitions and outputs of a function together.  Its result is
merged with the program's own definitions by a depth-first emission in definition order, so every
temporary appears just before its first use and the output is the same on every run and under any
PYTHONHASHSEED (SymPy's own ordering is not guaranteed: sympy #19675, #19028).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from mmsgen.derivation.symbolic import dependency_order


@dataclass
class Program:
    statements: list     # [(symbol, expression)] in emission order
    outputs: list        # expressions of the outputs, in terms of the statements
    checks: list         # [(expression that must be > 0, status name)]


def count_ops(exprs) -> int:
    """Additions, multiplications, divisions and function calls (negation and powers by small
    integers count as the multiplications they print as)."""
    return sum(_ops(sp.sympify(e)) for e in exprs)


def _ops(e) -> int:
    if e.is_Atom:
        return 0
    if isinstance(e, sp.Add):
        return len(e.args) - 1 + sum(_ops(a) for a in e.args)
    if isinstance(e, sp.Mul):
        args = [a for a in e.args if a not in (sp.Integer(-1),)]
        num = [a for a in args if not (isinstance(a, sp.Pow) and a.exp.is_negative)]
        den = [a for a in args if isinstance(a, sp.Pow) and a.exp.is_negative]
        total = max(len(num) - 1, 0) + sum(_ops(a) for a in num)
        for d in den:
            total += 1 + _ops(sp.Pow(d.base, -d.exp))
        return total
    if isinstance(e, sp.Pow):
        if e.exp.is_Integer:
            k = abs(int(e.exp))
            return _ops(e.base) + (k - 1) + (1 if e.exp < 0 else 0)
        if e.exp == sp.Rational(1, 2) or e.exp == -sp.Rational(1, 2):
            return _ops(e.base) + 1 + (1 if e.exp < 0 else 0)
        return _ops(e.base) + _ops(e.exp) + 1
    return 1 + sum(_ops(a) for a in e.args)


def collect_factors(e):
    """a b + a c + d -> a (b + c) + d, greedily: in each sum, the symbol that most terms share
    (ties by name, so the result is the same on every run) is taken out of those terms while
    two or more share one; each such grouping of k terms saves k - 1 products."""
    if e.is_Atom:
        return e
    e = e.func(*[collect_factors(a) for a in e.args]) if not isinstance(e, sp.Add) else e
    if not isinstance(e, sp.Add):
        return e
    terms = [collect_factors(a) for a in e.args]
    counts = {}
    for t in terms:
        for f in _symbol_factors(t):
            counts[f] = counts.get(f, 0) + 1
    best = sorted((f for f, n in counts.items() if n >= 2), key=lambda f: (-counts[f], f.name))
    if not best:
        return sp.Add(*terms, evaluate=False) if len(terms) > 1 else terms[0]
    f = best[0]
    inner = [t for t in terms if f in _symbol_factors(t)]
    rest = [t for t in terms if f not in _symbol_factors(t)]
    grouped = sp.Mul(f, collect_factors(sp.Add(*[t / f for t in inner])), evaluate=False)
    return collect_factors(sp.Add(grouped, *rest, evaluate=False)) if rest else grouped


def _factored(e):
    """e with its common factors collected, where that saves operations."""
    if not _collectable(e):
        return e            # what collect_factors would rebuild unchanged, at a fraction of the cost
    f = collect_factors(e)
    return f if _ops(f) < _ops(e) else e


def _collectable(e) -> bool:
    """Whether some sum in e has two terms with a plain symbol factor in common: where there is
    none, collect_factors rebuilds every node from the same arguments, so it returns e itself."""
    if e.is_Atom:
        return False
    if isinstance(e, sp.Add):
        seen: set = set()
        for t in e.args:
            factors = _symbol_factors(t)
            if not seen.isdisjoint(factors):
                return True
            seen |= factors
    return any(_collectable(a) for a in e.args)


def _symbol_factors(t):
    """The symbols that divide the term t exactly once (a product's plain symbol factors)."""
    if t.is_Symbol:
        return {t}
    if isinstance(t, sp.Mul):
        return {a for a in t.args if a.is_Symbol}
    return set()


STAGE = 1500     # statements: a longer program is eliminated stage by stage


def stages(n_exprs: int, n_program: int) -> list[tuple[int, int]]:
    """Consecutive slices of a program's expressions that CSE takes one at a time: the whole of a
    program of up to STAGE statements, else STAGE statements at a time and the outputs and checks
    last. The program's statements are named intermediates in dependency order (a body's quantities
    together), so what two slices share is already a symbol; SymPy's cse grows faster than linearly
    on one huge set (a 64-trailer rhs of 13,000 statements took minutes), stage by stage it is
    linear."""
    if n_program <= STAGE:
        return [(0, n_exprs)]
    cuts = list(range(0, n_program, STAGE)) + [n_program]
    return [(a, b) for a, b in zip(cuts, cuts[1:])] + [(n_program, n_exprs)]


def optimise(program, outputs, checks, use_cse=True, reserved=()) -> Program:
    """Apply CSE to ``program`` (from :meth:`Scope.program`), its outputs and its checks; the
    temporaries take no name of ``reserved`` (those of an earlier program the same function runs)."""
    symbols = [s for s, _ in program]
    exprs = [e for _, e in program] + [sp.sympify(o) for o in outputs] + [c for c, _ in checks]
    if use_cse:
        taken = {s.name for s in symbols} | {s.name for e in exprs for s in sp.sympify(e).free_symbols} | set(reserved)
        temps = (sp.Symbol(f"t{k}", real=True) for k in range(10**7) if f"t{k}" not in taken)
        replacements, reduced = [], []
        for lo, hi in stages(len(exprs), len(program)):
            rep, red = sp.cse(exprs[lo:hi], symbols=temps, order="canonical", list=True)
            replacements += rep
            reduced += red
    else:
        replacements, reduced = [], exprs
    n = len(program)
    defs = dict(zip(symbols, reduced[:n]))
    defs.update(replacements)
    def deps_of(node):
        return [d for d in defs[node].free_symbols if d in defs]

    def by_name(d):
        return d.name

    emitted: set = set()
    names = dependency_order(symbols, deps_of, by_name, emitted)
    tail = reduced[n:]
    for e in tail:
        names += dependency_order([d for d in sorted(sp.sympify(e).free_symbols, key=by_name) if d in defs],
                                  deps_of, by_name, emitted)
    order = [(s, _factored(defs[s])) for s in names]
    outs = [_factored(sp.sympify(e)) for e in tail[:len(outputs)]]
    chk = [(e, st) for e, (_, st) in zip(tail[len(outputs):], checks)]
    return Program(order, outs, chk)
