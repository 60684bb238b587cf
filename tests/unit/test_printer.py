"""The C printer (codegen.printer) on hand-written cases: small integer powers become products (no
pow() call), roots and math functions become the header's macros, and a float build's literals
carry their suffix (a double literal would promote the whole expression)."""
from __future__ import annotations

import sympy as sp

from mmsgen.codegen.printer import CPrinter

x, y = sp.symbols("x y", real=True)


def test_powers_roots_and_functions_in_double():
    p = CPrinter({}, real="double", macro_prefix="M")
    assert p.doprint(x**2) == "(x*x)" and p.doprint(x**3) == "(x*x*x)"
    assert p.doprint(1 / x) == "(1.0/x)"
    assert p.doprint(sp.sqrt(x)) == "M_SQRT(x)" and p.doprint(1 / sp.sqrt(x)) == "(1.0/M_SQRT(x))"
    assert p.doprint(sp.sin(x) * y) == "y*M_SIN(x)"
    assert "pow" not in p.doprint(x**4 + y**2)


def test_a_float_builds_literals_carry_their_suffix():
    p = CPrinter({}, real="float", macro_prefix="M")
    assert p.doprint(sp.Rational(1, 3) * x) == "((1.0f/3.0f))*x"
    assert p.doprint(sp.Float(0.1) * x) == "0.1f*x"


def test_a_symbol_prints_as_its_c_name():
    p = CPrinter({x: "x_V0y"}, real="double", macro_prefix="M")
    assert p.doprint(2 * x) == "2.0*x_V0y"
