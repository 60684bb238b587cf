/* Steer controller gains for the example firmware loop, written by design.py: do not edit.
 * LQR on the linear lean-steer model of the benchmark bicycle at V0y = 3.0 m/s
 * (mmsgen.analysis.linear.state_space), Q = diag(10.0, 1.0, 1.0, 0.1), R = 1.0.
 * tau_r1 = -(K_ROLL roll + K_STEER r1 + K_ROLL_RATE Omega0y + K_STEER_RATE r1dot)
 * open-loop eigenvalues:   1.7068+2.3158i, 1.7068-2.3158i, -2.6337+0.0000i, -10.3510+0.0000i
 * closed-loop eigenvalues: -10.4167+0.0000i, -1.8555+2.3951i, -1.8555-2.3951i, -2.6729+0.0000i
 */
#ifndef GAINS_H
#define GAINS_H
#define DESIGN_SPEED 3.0f
#define K_ROLL 19.079472849552737f
#define K_STEER 15.244864987056381f
#define K_ROLL_RATE 4.801672750695888f
#define K_STEER_RATE 1.5341949563650692f
#endif
