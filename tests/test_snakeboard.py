"""The snakeboard (models/snakeboard.yaml): redundant supports on the ground, the steering
kinematics of opposite platform angles, energy and every row over 10 s, and the C against the
numeric reference.

Kinematics: with the platforms turned by phi and -phi, their skates forbid the sideways velocity
-sin(+-phi) V0x + cos(phi) (V0y +- l Omega0z) at the board's ends (x = +-l), so V0y = 0 and the
board turns at Omega0z = V0x tan(phi) / l about the point where the two wheel axes cross."""
from __future__ import annotations


import numpy as np
import pytest

from mmsgen.core.errors import ValidityWarning


from .agreement import assert_agrees_with_reference
from .conftest import MODELS, compiled, mmsgen_info


@pytest.fixture(scope="module")
def board():
    return compiled("snakeboard")


def test_info_reports_the_redundant_support():
    out = mmsgen_info(MODELS / "snakeboard.yaml")
    assert "constraints: 6 rows, rank 5" in out and "9 velocities - 5 constraints = 4" in out


@pytest.mark.parametrize("phi", [0.2, -0.45])
def test_opposite_platforms_turn_the_board(board, phi):
    par = board.model.defaults()
    p = board.parameters()
    x = board.initial_state({"phif": phi, "phib": -phi, "V0x": 1.3}, p)
    y = dict(zip(board.outputs, board.named_outputs(x, p)))
    assert abs(y["V0y"]) < 1e-12
    assert abs(y["Omega0z"] - 1.3 * np.tan(phi) / par["l"]) < 1e-12


def test_energy_and_constraints_over_10_s(board):
    """Free motion (no torques): the platforms swing on their springs and trade energy with the
    board, which rocks back and forth (V0x between -1 and 1) while the rotor spins; the platforms'
    fast swings (10 rad/s) dominate RK4's drift."""
    p = board.parameters()
    x0 = board.initial_state({"V0x": 1.0, "psidot": 1.0, "phif": 0.2, "phib": -0.1}, p)
    with pytest.warns(ValidityWarning, match='back_side'):   # a one-sided support pulls when the board rocks
        run = board.simulate(x0, 10.0, 1e-3, "rk4")
    E = run["energy"]
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9
    for name in board.meta["holonomic"] + board.meta["velocity_rows"]:
        assert np.max(np.abs(run[name])) < 1e-10, name
    assert np.ptp(run["yaw"]) > 0.02 and np.ptp(run["phif"]) > 0.5 and np.min(run["V0x"]) < -0.5


def test_c_agrees_with_reference(board):
    """At random states; C^T lambda is compared, the multipliers of the redundant set not being unique."""
    p = board.parameters()
    rng = np.random.default_rng(12)
    states = [(board.initial_state({"yaw": rng.uniform(-3, 3), "phif": rng.uniform(-1, 1), "phib": rng.uniform(-1, 1),
                                    "psi": rng.normal(), "V0x": rng.normal(), "psidot": rng.normal(),
                                    "phifdot": rng.normal(), "phibdot": rng.normal()}, p), rng.normal(size=board.nin))
              for _ in range(100)]
    assert_agrees_with_reference(board, states, multipliers=None, forces=1e-9)
