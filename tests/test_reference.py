"""The generated C against the independent numeric reference (spinning body frames, dense adjoints,
complex-step derivatives, SVD null space) at random admissible states of both bicycles."""
from __future__ import annotations

import numpy as np
import pytest

from mmsgen.analysis.reference import Reference, quat_to_R

from .agreement import assert_agrees_with_reference


def random_states(cm, rng, count):
    for _ in range(count):
        vals = {"yaw": rng.uniform(-np.pi, np.pi), "roll": rng.uniform(-0.6, 0.6), "r1": rng.uniform(-0.9, 0.9),
                "r2": rng.uniform(-np.pi, np.pi), "r3": rng.uniform(-np.pi, np.pi),
                "x": rng.normal() * 5, "y": rng.normal() * 5,
                "V0y": rng.normal() * 4, "Omega0y": rng.normal(), "r1dot": rng.normal() * 2}
        yield cm.initial_state(vals), rng.normal(size=cm.nin) * 5


@pytest.mark.parametrize("which", ["bike", "paper_bike"])
def test_c_agrees_with_reference(which, request):
    cm = request.getfixturevalue(which)
    worst = assert_agrees_with_reference(cm, random_states(cm, np.random.default_rng(2017), 1000), energy=1e-12)
    assert worst["states"] == 1000


def test_c_matches_reference_off_the_manifold(bike):
    """The dynamics are defined (and agree) for states that violate the holonomic constraints too,
    so a linearisation may perturb them freely."""
    ref = Reference(bike.model, independent=bike.meta["independent"])
    p = bike.parameters()
    x = bike.initial_state({"roll": 0.2, "r1": 0.3, "V0y": 3.0, "Omega0y": 0.2})
    x[4] += 0.01
    u = np.zeros(bike.nin)
    assert np.max(np.abs(bike.rhs(x, u, p) - ref.rhs(x, u))) < 1e-10


def test_singular_states_are_reported(bike):
    """At steer ~ 1.6017 rad the block of the dependent velocities for (V0y, Omega0y, r1dot) is
    singular while (A, B) keeps rank 6 (pitfalls note 7): nothing in the mechanics is singular, so
    rhs and dynamics are OK there and agree with the reference (which projects on the kernel by an
    SVD, no block to invert), at the singular steer itself and beside it; only completing a state
    from nu, which nu cannot do there, says SINGULAR. A bicycle on its side has no lowest rim point:
    CONTACT."""
    import scipy.optimize
    p = bike.parameters()
    ref = Reference(bike.model, independent=bike.meta["independent"])
    dep = [bike.model.velocity_names.index(v) for v in bike.meta["dependent"]]
    x = bike.initial_state({"V0y": 1.0, "Omega0y": 0.3, "r1dot": -0.5})

    def det(r1):
        r = x[7:10].copy()
        r[0] = r1
        return np.linalg.det(ref.constraint_matrix(np.eye(3), r)[:, dep])

    r1s = scipy.optimize.brentq(det, 1.55, 1.65, xtol=1e-15)
    assert abs(r1s - 1.6017) < 1e-3
    assert np.linalg.matrix_rank(ref.constraint_matrix(np.eye(3), np.array([r1s, 0, 0]))) == 6
    out = np.zeros(bike.nx)
    for r1 in (r1s, r1s - 1e-3, r1s + 1e-3, r1s + 1e-9):
        y = x.copy()
        y[7] = r1
        # a velocity on the kernel there (off it, the ways of writing Cdot v differ by terms in C v):
        # x's, less its part across the kernel
        C = ref.constraint_matrix(quat_to_R(y[:4]), y[7:10])
        v = ref.state_velocity(y)
        v -= np.linalg.pinv(C) @ (C @ v)
        y[bike.independent_slice], y[bike.dependent_slice] = v[ref.independent], v[ref.dependent]
        assert bike._call("rhs", [y, np.zeros(3), p], out, check=False) == 0
        assert np.all(np.isfinite(out))
        assert np.abs(out - ref.rhs(y, np.zeros(3))).max() < 1e-9 * max(1.0, np.abs(out).max())
    y = x.copy()
    y[7] = r1s
    assert bike._call("complete", [y, p], out, check=False) == 1      # SINGULAR: nu does not fix v_D
    lying = bike.initial_state({})
    c = np.cos(np.pi / 4)
    lying[:4] = [c, 0.0, c, 0.0]           # rolled by 90 degrees about n0: the wheels lie flat
    assert bike._call("rhs", [lying, np.zeros(3), p], out, check=False) == 3  # CONTACT


def test_the_agreement_check_can_fail(bike):
    """The shared check notices a disagreement far below any physical effect: the C's state
    derivative off by 1e-8 in one entry fails it."""
    class Off:
        def __getattr__(self, name):
            return getattr(bike, name)

        def dynamics(self, x, u, p):
            xd, lam = bike.dynamics(x, u, p)
            xd[-1] += 1e-8
            return xd, lam
    states = list(random_states(bike, np.random.default_rng(1), 3))
    assert_agrees_with_reference(bike, states)
    with pytest.raises(AssertionError, match="rhs"):
        assert_agrees_with_reference(Off(), states)
