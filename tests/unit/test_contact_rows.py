"""The constraint rows of (10) for a contact (constraints.constraint_rows, §6.2) on a hand-worked
case: a disc of radius r on its axle y, upright (tests/unit/models.DISC).

By hand, at the identity attitude the rim's lowest point is P = (0, 0, -r) from the centre, and
its velocity V + Omega x P = (Vx - r Omega_y, Vy + r Omega_x, Vz): the three rows of a rolling
contact. Its height above the ground is the centre's height less r."""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import newton_euler as ne
from mmsgen.derivation.constraints import constraint_rows
from mmsgen.derivation.symbolic import Scope

from .models import DISC, load


def test_a_rolling_discs_rows(tmp_path):
    model = load(tmp_path, DISC, "disc")
    (r, _m, _g) = model.parameter_symbols
    scope = Scope()
    q = list(sp.symbols("qw qx qy qz", real=True))
    pos = list(sp.symbols("px py pz", real=True))
    v = list(sp.symbols(" ".join(model.velocity_names), real=True))
    Vx, Vy, Vz, Wx, Wy, Wz = v
    base = ne.base_frame(scope, model, q, pos)
    free = ne.free_dynamics(scope, model, base, {}, v, spin_free=False)
    cons = constraint_rows(scope, model, free.bodies, base.height0, {}, v)
    upright = {q[0]: 1, q[1]: 0, q[2]: 0, q[3]: 0}
    velocity = [sp.simplify(scope.inline(e).subs(upright)) for e in cons.velocity]
    assert [sp.simplify(a - b) for a, b in zip(velocity, [Vx - r * Wy, Vy + r * Wx, Vz])] == [0, 0, 0]
    rows = sp.Matrix([[sp.simplify(scope.inline(c).subs(upright)) for c in row] for row in cons.rows])
    assert rows == sp.Matrix([[1, 0, 0, 0, -r, 0], [0, 1, 0, r, 0, 0], [0, 0, 1, 0, 0, 0]])
    (height,) = [sp.simplify(scope.inline(h).subs(upright)) for h in cons.holonomic]
    assert sp.simplify(height - (pos[2] - r)) == 0
