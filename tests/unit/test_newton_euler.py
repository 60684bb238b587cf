"""The Newton-Euler passes (newton_euler.free_dynamics, eqs. 1-9) on a hand-worked case: a free
base B0 carrying one link on a revolute joint about its z axis (tests/unit/models.PENDULUM).

By hand, with the link's mass centre at c = l (cos r, sin r, 0) in F0 and the base at rest with the
identity attitude: the joint's inertia is Ic + m l^2 (parallel axes), the same couples it to the
base's turn about z, and a joint rate moves the mass centre at l rdot (-sin r, cos r, 0), which
couples it to the base's velocity. The bias F of (9) holds the centripetal force of the link,
-m l rdot^2 (cos r, sin r, 0), and the weight's support (M0 + m) g along up; its moment about the
base's origin is c x (0, 0, m g) = m g l (sin r, -cos r, 0), and none about the joint's axis."""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import newton_euler as ne
from mmsgen.derivation.symbolic import Scope

from .models import PENDULUM, load


def derived(tmp_path):
    model = load(tmp_path, PENDULUM, "pendulum")
    scope = Scope()
    q = list(sp.symbols("qw qx qy qz", real=True))
    pos = list(sp.symbols("px py pz", real=True))
    v = list(sp.symbols(" ".join(model.velocity_names), real=True))
    r = sp.Symbol("r", real=True)
    base = ne.base_frame(scope, model, q, pos)
    free = ne.free_dynamics(scope, model, base, {"r": r}, v, spin_free=False)
    M = sp.Matrix([[scope.inline(e) for e in row] for row in free.M])
    F = sp.Matrix([scope.inline(e) for e in free.F])
    at_rest = {q[0]: 1, q[1]: 0, q[2]: 0, q[3]: 0, **{s: 0 for s in v[:6]}}
    return model, M, F, r, v[6], at_rest


def test_the_inertia_matrix_of_a_pendulum_on_a_free_base(tmp_path):
    model, M, _, r, _, _ = derived(tmp_path)
    M0, m, l, Ic, _g = model.parameter_symbols
    assert sp.simplify(M[6, 6] - (Ic + m * l**2)) == 0
    assert sp.simplify(M[5, 6] - (Ic + m * l**2)) == 0           # the base's turn about z
    assert sp.simplify(M[0, 6] + m * l * sp.sin(r)) == 0          # the base's velocity along x
    assert sp.simplify(M[1, 6] - m * l * sp.cos(r)) == 0
    assert sp.simplify(M[2, 6]) == 0
    assert sp.simplify(M[0, 0] - (M0 + m)) == 0                   # the whole mass, translated
    assert sp.simplify(M - M.T) == sp.zeros(7, 7)                 # M of (9) is symmetric


def test_the_bias_of_a_pendulum_on_a_free_base(tmp_path):
    model, _, F, r, rdot, at_rest = derived(tmp_path)
    M0, m, l, _Ic, g = model.parameter_symbols
    expected = [-m * l * rdot**2 * sp.cos(r), -m * l * rdot**2 * sp.sin(r), (M0 + m) * g,
                m * g * l * sp.sin(r), -m * g * l * sp.cos(r), 0, 0]
    got = [sp.simplify(F[i].subs(at_rest)) for i in range(7)]
    assert [sp.simplify(a - b) for a, b in zip(got, expected)] == [0] * 7
