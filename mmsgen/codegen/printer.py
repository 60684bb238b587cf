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


def _double(value: float, suffix: str = "") -> str:
    text = repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text + suffix


MATH = {"sin": "SIN", "cos": "COS", "tan": "TAN", "asin": "ASIN", "acos": "ACOS", "atan": "ATAN",
        "atan2": "ATAN2", "sqrt": "SQRT", "exp": "EXP", "log": "LOG", "Abs": "FABS", "fabs": "FABS",
        "sinh": "SINH", "cosh": "COSH", "tanh": "TANH", "pow": "POW"}
C_NAMES = {"SIN": "sin", "COS": "cos", "TAN": "tan", "ASIN": "asin", "ACOS": "acos", "ATAN": "atan",
           "ATAN2": "atan2", "SQRT": "sqrt", "EXP": "exp", "LOG": "log", "FABS": "fabs", "SINH": "sinh",
           "COSH": "cosh", "TANH": "tanh", "POW": "pow"}


class CPrinter(C99CodePrinter):
    """``real`` is 'double' or 'float': literals and math functions follow it. Math functions print
    as ``<PREFIX>_SIN(...)`` macros, which the header maps to sin/sinf unless firmware overrides them."""

    def __init__(self, names: dict | None = None, real: str = "double", macro_prefix: str = "MM"):
        super().__init__()
        self.names = names or {}
        self.suffix = "f" if real == "float" else ""
        self.macro = macro_prefix
        self._printed: dict = {}

    def doprint(self, expr, assign_to=None):
        """The C text of ``expr``, printed once per printer: a function's statements, its checks and
        its symbols' names are asked for again and again (by each function that uses them), and the
        text depends on the expression alone."""
        if assign_to is not None:
            return super().doprint(expr, assign_to)
        key = (type(expr), expr)      # 2.0 and 2 hash alike: the type keeps them apart
        text = self._printed.get(key)
        if text is None:
            text = self._printed[key] = super().doprint(expr)
        return text

    def math(self, name: str) -> str:
        return f"{self.macro}_{MATH[name]}"

    def _print_Function(self, expr):
        name = type(expr).__name__
        if name in MATH:
            return f"{self.math(name)}({', '.join(self._print(a) for a in expr.args)})"
        return super()._print_Function(expr)

    def _print_Abs(self, expr):
        return f"{self.math('fabs')}({self._print(expr.args[0])})"

    def _print_Symbol(self, expr):
        return self.names.get(expr, expr.name)

    def _print_Float(self, expr):
        return _double(float(expr), self.suffix)

    def _print_Integer(self, expr):
        # a real literal: every operand of an arithmetic operator has the real type (MISRA C:2012 10.4)
        return _double(int(expr), self.suffix)

    def _print_Add(self, expr, order=None):
        """Terms joined by + and -, each term that has an operator of its own in parentheses:
        the precedence is explicit (MISRA C:2012 12.1), and costs nothing at run time."""
        out = ""
        for k, term in enumerate(self._as_ordered_terms(expr, order=order)):
            text = self._print(term)
            negative = text.startswith("-")
            if negative:
                text = text[1:]
            if _has_operator(text):
                text = f"({text})"
            out += ("-" if negative else "") + text if k == 0 else (" - " if negative else " + ") + text
        return out

    def _print_Rational(self, expr):
        f = Fraction(int(expr.p), int(expr.q))
        if float(f) == f:
            return _double(float(f), self.suffix)
        return f"({_double(expr.p, self.suffix)}/{_double(expr.q, self.suffix)})"

    def _print_Pi(self, expr):
        return _double(math.pi, self.suffix)

    def _print_Exp1(self, expr):
        return _double(math.e, self.suffix)

    def _print_Pow(self, expr):
        base, exp = expr.base, expr.exp
        PREC = sp.printing.precedence.precedence(expr)
        b = self.parenthesize(base, PREC)
        one = _double(1.0, self.suffix)
        if exp.is_Integer:
            k = int(exp)
            if k == 0:
                return one
            if 0 < k <= 6:
                return "(" + "*".join([b] * k) + ")" if k > 1 else b
            if -6 <= k < 0:
                return f"({one}/" + ("(" + "*".join([b] * -k) + ")" if k < -1 else b) + ")"
        if exp == sp.Rational(1, 2):
            return f"{self.math('sqrt')}({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"({one}/{self.math('sqrt')}({self._print(base)}))"
        if exp.is_Rational and exp.q == 2 and abs(exp.p) <= 11:
            # b^(n/2) = b^((n-1)/2) sqrt(b): products and one square root, never pow
            k = (abs(int(exp.p)) - 1) // 2
            root = f"{self.math('sqrt')}({self._print(base)})"
            body = "*".join([b] * k + [root])
            return f"({body})" if exp > 0 else f"({one}/({body}))"
        return f"{self.math('pow')}({self._print(base)}, {self._print(exp)})"


def _has_operator(text: str) -> bool:
    """Whether C text has a binary operator outside parentheses (a leading sign is not one)."""
    depth = 0
    for i, c in enumerate(text):
        if c == "(":
            depth += 1
        elif c == ")":
            depth -= 1
        elif depth == 0 and c in "+-*/" and i > 0 and text[i - 1] not in "eE(":
            return True
    return False


def _math_printer(self, expr):
    return CPrinter._print_Function(self, expr)


for _name in MATH:   # SymPy's C99 printer has its own _print_<function>: route them all through the macros
    if _name not in ("Abs", "pow"):
        setattr(CPrinter, f"_print_{_name}", _math_printer)
