"""The C99 printer of the emitted expressions.

Deterministic and exact: floats print with the 17 significant digits that round-trip, rationals as
decimal literals when exact, small integer powers as products (never ``pow``), square roots as
``sqrt``.  Symbols print under the C names the emitter gives them.
"""
from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp
from sympy.printing.c import C99CodePrinter


def _double(value: float) -> str:
    text = repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


class CPrinter(C99CodePrinter):
    def __init__(self, names: dict | None = None):
        super().__init__()
        self.names = names or {}

    def _print_Symbol(self, expr):
        return self.names.get(expr, expr.name)

    def _print_Float(self, expr):
        return _double(float(expr))

    def _print_Integer(self, expr):
        return str(int(expr))

    def _print_Rational(self, expr):
        f = Fraction(int(expr.p), int(expr.q))
        if float(f) == f:
            return _double(float(f))
        return f"({_double(expr.p)}/{_double(expr.q)})"

    def _print_Pi(self, expr):
        return _double(math.pi)

    def _print_Exp1(self, expr):
        return _double(math.e)

    def _print_Pow(self, expr):
        base, exp = expr.base, expr.exp
        PREC = sp.printing.precedence.precedence(expr)
        b = self.parenthesize(base, PREC)
        if exp.is_Integer:
            k = int(exp)
            if k == 0:
                return "1.0"
            if 0 < k <= 6:
                return "(" + "*".join([b] * k) + ")" if k > 1 else b
            if -6 <= k < 0:
                return "(1.0/" + ("(" + "*".join([b] * -k) + ")" if k < -1 else b) + ")"
        if exp == sp.Rational(1, 2):
            return f"sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"(1.0/sqrt({self._print(base)}))"
        return f"pow({self._print(base)}, {self._print(exp)})"
