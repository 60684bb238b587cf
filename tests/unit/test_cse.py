"""Common-subexpression elimination (derivation.cse) on a hand-worked 3x3 case: R = Rz(a) Rx(b).

By hand, R = [[ca, -sa cb, sa sb], [sa, ca cb, -ca sb], [0, sb, cb]]: 16 operations as written
(twelve calls of cos and sin, four products; a negation prints as no operation), and 8 once each
of cos a, sin a, cos b and sin b is computed once (four calls, the same four products)."""
from __future__ import annotations

import random

import sympy as sp

from mmsgen.derivation.cse import count_ops, optimise


def rotation():
    a, b = sp.symbols("a b", real=True)
    Rz = sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])
    Rx = sp.Matrix([[1, 0, 0], [0, sp.cos(b), -sp.sin(b)], [0, sp.sin(b), sp.cos(b)]])
    return (a, b), list(Rz * Rx)


def test_the_operations_of_a_rotation_before_and_after_cse():
    _, R = rotation()
    assert count_ops(R) == 16
    opt = optimise([], R, [])
    assert len(opt.statements) == 4 and sorted(str(e) for _, e in opt.statements) == \
        ["cos(a)", "cos(b)", "sin(a)", "sin(b)"]
    assert count_ops([e for _, e in opt.statements] + opt.outputs) == 8


def test_cse_keeps_the_values_and_is_deterministic():
    (a, b), R = rotation()
    first, second = optimise([], R, []), optimise([], list(R), [])
    assert first.statements == second.statements and first.outputs == second.outputs
    for _ in range(5):
        at = {a: random.uniform(-3, 3), b: random.uniform(-3, 3)}
        temps = {}
        for s, e in first.statements:
            temps[s] = float(e.subs(at).subs(temps))
        for out, ref in zip(first.outputs, R):
            assert abs(float(sp.sympify(out).subs(temps).subs(at)) - float(ref.subs(at))) < 1e-15


def test_reserved_names_are_not_taken_by_temporaries():
    _, R = rotation()
    opt = optimise([], R, [], reserved={"t0", "t1"})
    assert not {"t0", "t1"} & {s.name for s, _ in opt.statements}
