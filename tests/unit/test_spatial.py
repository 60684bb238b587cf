"""Spatial algebra (derivation.spatial, eqs. 1-8) on hand-worked cases."""
from __future__ import annotations

import sympy as sp

from mmsgen.derivation import spatial as S

a, c, s = sp.symbols("a c s", real=True)
Z90 = ((0, -1, 0), (1, 0, 0), (0, 0, 1))          # a quarter turn about z


def test_a_quarter_turn_from_its_quaternion():
    h = sp.sqrt(2) / 2
    R = S.quat_to_R((h, 0, 0, h))
    assert [[sp.simplify(e) for e in row] for row in R] == [list(r) for r in Z90]


def test_power_is_the_same_in_both_frames():
    """Ad and Ad^T are dual (eq. 3): a wrench moved to the parent does the same power on the
    parent's twist as the child's wrench on the child's twist."""
    V, W = sp.symbols("V0:3", real=True), sp.symbols("W0:3", real=True)
    f, m = sp.symbols("f0:3", real=True), sp.symbols("m0:3", real=True)
    P = (sp.Integer(1), sp.Integer(2), sp.Integer(-1))
    child = S.twist_to_child(Z90, P, (V, W))
    parent_wrench = S.wrench_to_parent(Z90, P, (f, m))
    power_child = S.dot(f, child[0]) + S.dot(m, child[1])
    power_parent = S.dot(parent_wrench[0], V) + S.dot(parent_wrench[1], W)
    assert sp.expand(power_child - power_parent) == 0


def test_the_parallel_axes():
    """A point mass m at (l, 0, 0): first moment m l e_x, inertia at the origin m l^2 about y and z."""
    m, l = sp.symbols("m l", positive=True)
    zero = ((0, 0, 0), (0, 0, 0), (0, 0, 0))
    mass, h, I_O = S.inertia_at_origin(m, (l, 0, 0), zero)
    assert mass == m and [sp.simplify(e) for e in h] == [m * l, 0, 0]
    assert [[sp.simplify(e) for e in row] for row in I_O] == [[0, 0, 0], [0, m * l**2, 0], [0, 0, m * l**2]]


def test_the_kinetic_energy_of_a_spinning_translating_body():
    """1/2 m |V|^2 + 1/2 I w^2 for a body with its mass centre at its origin."""
    m, Iz, v, w = sp.symbols("m Iz v w", positive=True)
    inertia = S.inertia_at_origin(m, (0, 0, 0), ((1, 0, 0), (0, 1, 0), (0, 0, Iz)))
    T = S.kinetic_energy(inertia, ((v, 0, 0), (0, 0, w)))
    assert sp.simplify(T - (m * v**2 / 2 + Iz * w**2 / 2)) == 0
