"""The reduction's symbolic solves (derivation.reduction) on hand-worked systems: the LU of a
constraint block with a static pivot order, the LU's transpose solve (for the multipliers), and
the LDL^T solve of a symmetric positive definite reduced inertia (eq. 15), each checked against
the solution written out by hand."""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import reduction as red
from mmsgen.derivation.symbolic import Scope

a, b, c, d = sp.symbols("a b c d", real=True)


def test_the_lu_of_a_two_by_two_block_with_a_static_pivot_order():
    """[[a, b], [c, d]] x = (1, 0) is x = (d, -c) / (a d - b c), whichever pivot comes first."""
    for rows, cols in (([0, 1], [0, 1]), ([1, 0], [1, 0])):
        scope = Scope()
        lu = red.lu_factor(scope, [[a, b], [c, d]], rows, cols)
        x = [sp.simplify(scope.inline(e)) for e in red.lu_solve(scope, lu, [1, 0], "x")]
        det = a * d - b * c
        assert [sp.simplify(xi - e) for xi, e in zip(x, [d / det, -c / det])] == [0, 0]
        y = [sp.simplify(scope.inline(e)) for e in red.lu_solve_transpose(scope, lu, [1, 0], "y")]
        assert [sp.simplify(yi - e) for yi, e in zip(y, [d / det, -b / det])] == [0, 0]   # A^T y = (1, 0)


def test_the_ldlt_solve_of_a_reduced_inertia():
    """[[4, 2], [2, 3]] x = (2, 1): x = (1/2, 0)."""
    scope = Scope()
    x = [sp.nsimplify(scope.inline(e)) for e in red.ldlt_solve(scope, [[4, 2], [2, 3]], [2, 1], "nud")]
    assert x == [sp.Rational(1, 2), 0]


def test_the_ldlt_pivots_are_tested():
    """[[a, b], [b, d]]: pivots a and d - b^2 / a, each required positive (else MMS_ERR_MASS: the
    inertia is not positive definite), and the solution x = (d, -b) / (a d - b^2) of x = A^-1 e_1."""
    scope = Scope()
    x = [sp.simplify(scope.inline(e)) for e in red.ldlt_solve(scope, [[a, b], [b, d]], [1, 0], "nud")]
    det = a * d - b**2
    assert [sp.simplify(xi - e) for xi, e in zip(x, [d / det, -b / det])] == [0, 0]
    pivots = [sp.simplify(scope.inline(e)) for e, status in scope.checks if status == "MMS_ERR_MASS"]
    assert len(pivots) == 2 and sp.simplify(pivots[0] - a) == 0 and sp.simplify(pivots[1] - det / a) == 0
