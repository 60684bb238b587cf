/* Timing harness for the Kane's-method peer (bench/peer_kane.py): argv = 10 state values then the
 * parameters. Prints one JSON object: rhs ns, RK4 step ns, 5 s at dt = 5 ms with RK4, and xdot. */
#include "timing.h"
#include <stdio.h>

int peer_rhs(const double x[10], const double p[], double xdot[10]);


static void rk4(const double x[10], const double *p, double h, double out[10])
{
    double k1[10], k2[10], k3[10], k4[10], t[10];
    int i;
    peer_rhs(x, p, k1);
    for (i = 0; i < 10; ++i) t[i] = x[i] + 0.5 * h * k1[i];
    peer_rhs(t, p, k2);
    for (i = 0; i < 10; ++i) t[i] = x[i] + 0.5 * h * k2[i];
    peer_rhs(t, p, k3);
    for (i = 0; i < 10; ++i) t[i] = x[i] + h * k3[i];
    peer_rhs(t, p, k4);
    for (i = 0; i < 10; ++i) out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

#define REPEATS 9
int main(int argc, char **argv)
{
    double x[10], xd[10], xn[10], p[64], t_rhs[REPEATS], t_rk4[REPEATS], t_sim[REPEATS], sink = 0;
    int i, r, k, np = argc - 11, n_calls = 200000;
    if (np < 1 || np > 64) return 2;
    for (i = 0; i < 10; ++i) x[i] = atof(argv[1 + i]);
    for (i = 0; i < np; ++i) p[i] = atof(argv[11 + i]);
    peer_rhs(x, p, xd);
    for (r = 0; r < REPEATS; ++r) {
        double t0 = now(), y[10];
        for (k = 0; k < n_calls; ++k) {
            x[9] += 1e-12;
            peer_rhs(x, p, xn);
            sink += xn[9];
        }
        t_rhs[r] = (now() - t0) / n_calls;
        t0 = now();
        for (k = 0; k < n_calls / 10; ++k) { rk4(x, p, 1e-6, xn); sink += xn[9]; }
        t_rk4[r] = (now() - t0) / (n_calls / 10);
        for (i = 0; i < 10; ++i) y[i] = x[i];
        t0 = now();
        for (k = 0; k < 1000; ++k) rk4(y, p, 0.005, y);
        t_sim[r] = now() - t0;
        sink += y[0];
    }
    qsort(t_rhs, REPEATS, sizeof(double), cmp);
    qsort(t_rk4, REPEATS, sizeof(double), cmp);
    qsort(t_sim, REPEATS, sizeof(double), cmp);
    printf("{\"rhs_ns\": [%.3f, %.3f, %.3f], \"rk4_step_ns\": [%.3f, %.3f, %.3f], \"sim5s_rk4_ms\": [%.4f, %.4f, %.4f], "
           "\"xdot\": [", 1e9 * t_rhs[0], 1e9 * t_rhs[REPEATS / 2], 1e9 * t_rhs[REPEATS - 1], 1e9 * t_rk4[0],
           1e9 * t_rk4[REPEATS / 2], 1e9 * t_rk4[REPEATS - 1], 1e3 * t_sim[0], 1e3 * t_sim[REPEATS / 2],
           1e3 * t_sim[REPEATS - 1]);
    for (i = 0; i < 10; ++i) printf("%.17g%s", xd[i], i < 9 ? ", " : "");
    printf("], \"sink\": %g}\n", sink);
    return 0;
}
