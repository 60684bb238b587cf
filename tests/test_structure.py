"""The reduced dynamics as a controller designer uses it (issue 35, item 1): M(q) nu_dot = f(q, nu)
+ B(q) u with the rhs's own nu_dot, and the inverse dynamics, for every shipped model.

Beyond the identity itself (the three functions against the rhs), two checks through other
functions of the model: the kinetic energy of a consistent state is 1/2 nu^T M nu (the energy
function sums 1/2 eta_j^T M_j eta_j over the bodies instead), and the power of the joint torques
is nu^T B u = sum_j u_j rdot_j (the state's own joint rates). The inverse dynamics' torques are
checked by running them through the rhs, and its least-squares residual against numpy's (LAPACK)."""
from __future__ import annotations

import numpy as np
import pytest

from .conftest import MODELS, compiled

STEMS = sorted(p.stem for p in MODELS.glob("*.yaml"))


def states(cm, n=4, seed=35):
    """Consistent states: the model's start, then random independent velocities and joint angles
    a little away from it, projected and completed (v_D from nu)."""
    rng = np.random.default_rng(seed)
    p = cm.parameters()
    values = {"roll": 0.05, **{nm: 0.5 for nm in cm.interface.independent}}
    x0 = cm.initial_state(values, p)
    out = []
    for _ in range(n):
        x = x0.copy()
        x[cm.independent_slice] += 0.3 * rng.standard_normal(cm.interface.sizes.nv)
        out.append(cm.complete(x, p))
    return p, out, rng


@pytest.mark.parametrize("stem", STEMS)
def test_m_nu_dot_is_f_plus_b_u(stem):
    cm = compiled(stem)
    p, xs, rng = states(cm)
    for x in xs:
        u = rng.standard_normal(cm.nin)
        nud = cm.rhs(x, u, p)[cm.independent_slice]
        M, f, B = cm.mass_matrix(x, p), cm.bias(x, p), cm.input_map(x, p)
        scale = np.abs(M @ nud).max() + np.abs(f).max() + np.abs(B @ u).max(initial=0.0) + 1.0
        assert np.abs(M @ nud - f - B @ u).max() < 1e-12 * scale
        assert np.allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("stem", STEMS)
def test_the_structure_agrees_with_the_energy_and_the_power(stem):
    cm = compiled(stem)
    p, xs, rng = states(cm)
    rates = [cm.states.index(b.joint.rate) for b in cm.model.bodies[1:] if b.joint.type != "fixed"]
    for x in xs:
        nu = x[cm.independent_slice]
        kinetic = cm.energy(x, p)[0]
        assert abs(0.5 * nu @ cm.mass_matrix(x, p) @ nu - kinetic) < 1e-12 * max(1.0, abs(kinetic))
        u = rng.standard_normal(cm.nin)
        power = float(u @ x[rates]) if cm.nin else 0.0
        assert abs(nu @ cm.input_map(x, p) @ u - power) < 1e-12 * max(1.0, abs(power))


@pytest.mark.parametrize("stem", STEMS)
def test_the_inverse_dynamics(stem):
    cm = compiled(stem)
    p, xs, rng = states(cm)
    ind = cm.independent_slice
    for x in xs:
        M, f, B = cm.mass_matrix(x, p), cm.bias(x, p), cm.input_map(x, p)
        # what some torques produce, the inverse dynamics gives back (torques that produce it)
        u0 = rng.standard_normal(cm.nin)
        nud = cm.rhs(x, u0, p)[ind]
        u, residual, reached = cm.inverse_dynamics(x, nud, p)
        assert reached and np.abs(residual).max() < 1e-10 * (1 + np.abs(nud).max())
        assert np.abs(cm.rhs(x, u, p)[ind] - nud).max() < 1e-10 * (1 + np.abs(nud).max())
        # what no torque produces: least squares, as numpy's, and the residual says what is missing
        left = np.linalg.svd(B, full_matrices=True)[0][:, np.linalg.matrix_rank(B):] if cm.nin else np.eye(len(f))
        if left.shape[1] == 0:
            continue                    # fully actuated here: every acceleration is reachable
        wanted = nud + np.linalg.solve(M, left[:, 0])
        u, residual, reached = cm.inverse_dynamics(x, wanted, p)
        assert not reached
        assert np.abs(cm.rhs(x, u, p)[ind] + residual - wanted).max() < 1e-10 * (1 + np.abs(wanted).max())
        r = M @ wanted - f
        best = np.linalg.lstsq(B, r, rcond=None)[0] if cm.nin else np.zeros(0)
        assert abs(np.linalg.norm(B @ u - r) - np.linalg.norm(B @ best - r)) < 1e-10 * (1 + np.linalg.norm(r))


def test_an_under_actuated_bicycle_is_said_so():
    """The benchmark bicycle has torques at the steer and both wheels, none for the roll: a roll
    acceleration the torques cannot give is reported as such (the status, in words), with the
    torques that come closest, not dropped; the steer torque alone is found again exactly."""
    from mmsgen.core.errors import UsageError, status_text
    from mmsgen.core.interface import STATUS
    assert "under-actuated" in status_text(STATUS["MMS_UNDERACTUATED"])
    cm = compiled("bicycle_benchmark")
    p = cm.parameters()
    x = cm.initial_state({"V0y": 4.0, "Omega0y": 0.2}, p)
    ind = cm.independent_slice
    steer = np.array([0.5, 0.0, 0.0])
    nud = cm.rhs(x, steer, p)[ind]
    u, residual, reached = cm.inverse_dynamics(x, nud, p)
    assert reached and abs(u[0] - 0.5) < 1e-12
    roll = cm.interface.independent.index("Omega0y")
    wanted = nud.copy()
    wanted[roll] += 10.0                # 10 rad/s^2 more roll acceleration than the torques give
    u, residual, reached = cm.inverse_dynamics(x, wanted, p)
    assert not reached and abs(residual[roll]) > 1.0
    assert np.abs(cm.rhs(x, u, p)[ind] + residual - wanted).max() < 1e-9
    with pytest.raises(UsageError, match="one acceleration per independent velocity"):
        cm.inverse_dynamics(x, wanted[:2], p)
