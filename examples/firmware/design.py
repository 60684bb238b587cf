"""Design the example's steer controller from the linear model and write gains.h.

LQR on the lean-steer block of the benchmark bicycle at 3 m/s (below the weave speed: the free
bicycle is unstable there), with the steer torque as the only input.
Run: .venv/bin/python examples/firmware/design.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.linalg

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from mmsgen import api  # noqa: E402
from mmsgen.analysis import linear  # noqa: E402

SPEED = 3.0
Q = np.diag([10.0, 1.0, 1.0, 0.1])
R = np.array([[1.0]])


def gains():
    model = api.load(ROOT / "models" / "bicycle_benchmark.yaml")
    cm = api.compile(api.generate(model), model)
    A, B, names, inputs = linear.state_space(cm, SPEED)
    assert names == ["rot_y", "r1", "Omega0y", "r1dot"], names
    b = B[:, [inputs.index("tau_r1")]]
    P = scipy.linalg.solve_continuous_are(A, b, Q, R)
    K = np.linalg.solve(R, b.T @ P)[0]
    closed = np.linalg.eigvals(A - b @ K[None, :])
    return K, np.linalg.eigvals(A), closed


def main():
    K, open_ev, closed_ev = gains()
    text = f"""/* Steer controller gains for the example firmware loop, written by design.py: do not edit.
 * LQR on the linear lean-steer model of the benchmark bicycle at V0y = {SPEED} m/s
 * (mmsgen.analysis.linear.state_space), Q = diag({", ".join(str(float(q)) for q in np.diag(Q))}), R = {R[0, 0]}.
 * tau_r1 = -(K_ROLL roll + K_STEER r1 + K_ROLL_RATE Omega0y + K_STEER_RATE r1dot)
 * open-loop eigenvalues:   {', '.join(f'{e.real:.4f}{e.imag:+.4f}i' for e in open_ev)}
 * closed-loop eigenvalues: {', '.join(f'{e.real:.4f}{e.imag:+.4f}i' for e in closed_ev)}
 */
#ifndef GAINS_H
#define GAINS_H
#define DESIGN_SPEED {SPEED!r}f
#define K_ROLL {float(K[0])!r}f
#define K_STEER {float(K[1])!r}f
#define K_ROLL_RATE {float(K[2])!r}f
#define K_STEER_RATE {float(K[3])!r}f
#endif
"""
    (HERE / "gains.h").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
