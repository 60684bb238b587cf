/* Timing harness for a generated model: compile with
 *   cc -O2 -DMODEL=<prefix> -I<dir> harness.c <dir>/<prefix>.c -lm
 * and pass the initial state (NX numbers) on the command line. Prints one JSON object. */
#include "timing.h"
#include <stdio.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define STR_(a) #a
#define STR(a) STR_(a)
#include STR(MODEL.h)

#define F(name) CAT(MODEL, CAT(_, name))
#define NX_ CAT(PFX, _NX)


/* RK4 on the rhs alone, as the peer's harness steps its model: no projection on the contact
 * manifold (what <prefix>_rk4_step adds), for a like-for-like comparison. */
static int rk4_plain(const double x[NX_], const double *u, const double *p, double h, double out[NX_])
{
    double k1[NX_], k2[NX_], k3[NX_], k4[NX_], t[NX_];
    int i;
    if (F(rhs)(x, u, p, k1) != 0) return 1;
    for (i = 0; i < NX_; ++i) t[i] = x[i] + 0.5 * h * k1[i];
    if (F(rhs)(t, u, p, k2) != 0) return 1;
    for (i = 0; i < NX_; ++i) t[i] = x[i] + 0.5 * h * k2[i];
    if (F(rhs)(t, u, p, k3) != 0) return 1;
    for (i = 0; i < NX_; ++i) t[i] = x[i] + h * k3[i];
    if (F(rhs)(t, u, p, k4) != 0) return 1;
    for (i = 0; i < NX_; ++i) out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}

#define REPEATS 9
int main(int argc, char **argv)
{
    double x[NX_], xn[NX_], xd[NX_], u[CAT(PFX, _NIN) + 1] = {0}, p0[CAT(PFX, _NP)], p[CAT(PFX, _NPW)];
    double t_rhs[REPEATS], t_rk4[REPEATS], t_sim_abm[REPEATS], t_sim_rk4[REPEATS], t_sim_plain[REPEATS], sink = 0.0;
    int i, r, k, n_calls = 200000;
    if (argc != NX_ + 1) { fprintf(stderr, "need %d state values\n", NX_); return 2; }
    for (i = 0; i < NX_; ++i) x[i] = atof(argv[i + 1]);
    F(default_parameters)(p0);
    if (F(prepare)(p0, p) != 0) return 3;
    for (r = 0; r < REPEATS; ++r) {
        double t0 = now();
        for (k = 0; k < n_calls; ++k) {
            x[NX_ - 1] += 1e-12;   /* defeat hoisting */
            F(rhs)(x, u, p, xd);
            sink += xd[NX_ - 1];
        }
        t_rhs[r] = (now() - t0) / n_calls;
        t0 = now();
        for (k = 0; k < n_calls / 10; ++k) {
            F(rk4_step)(x, u, p, 1e-6, xn);
            sink += xn[NX_ - 1];
        }
        t_rk4[r] = (now() - t0) / (n_calls / 10);
        {
            double y[NX_];
            F(abm_state) s;
            for (i = 0; i < NX_; ++i) y[i] = x[i];
            F(abm_init)(&s);
            t0 = now();
            for (k = 0; k < 1000; ++k) {          /* 5 s at dt = 5 ms */
                if (F(abm_step)(&s, y, u, p, 0.005, y) != 0) { fprintf(stderr, "abm failed\n"); return 1; }
            }
            t_sim_abm[r] = now() - t0;
            sink += y[0];
            for (i = 0; i < NX_; ++i) y[i] = x[i];
            t0 = now();
            for (k = 0; k < 1000; ++k) {
                if (F(rk4_step)(y, u, p, 0.005, y) != 0) { fprintf(stderr, "rk4 failed\n"); return 1; }
            }
            t_sim_rk4[r] = now() - t0;
            sink += y[0];
            for (i = 0; i < NX_; ++i) y[i] = x[i];
            t0 = now();
            for (k = 0; k < 1000; ++k) {
                if (rk4_plain(y, u, p, 0.005, y) != 0) { fprintf(stderr, "plain rk4 failed\n"); return 1; }
            }
            t_sim_plain[r] = now() - t0;
            sink += y[0];
        }
    }
    qsort(t_rhs, REPEATS, sizeof(double), cmp);
    qsort(t_rk4, REPEATS, sizeof(double), cmp);
    qsort(t_sim_abm, REPEATS, sizeof(double), cmp);
    qsort(t_sim_rk4, REPEATS, sizeof(double), cmp);
    qsort(t_sim_plain, REPEATS, sizeof(double), cmp);
    printf("{\"rhs_ns\": [%.3f, %.3f, %.3f], \"rk4_step_ns\": [%.3f, %.3f, %.3f], "
           "\"sim5s_abm_ms\": [%.4f, %.4f, %.4f], \"sim5s_rk4_ms\": [%.4f, %.4f, %.4f], "
           "\"sim5s_rk4_plain_ms\": [%.4f, %.4f, %.4f], \"sink\": %g}\n",
           1e9 * t_rhs[0], 1e9 * t_rhs[REPEATS / 2], 1e9 * t_rhs[REPEATS - 1],
           1e9 * t_rk4[0], 1e9 * t_rk4[REPEATS / 2], 1e9 * t_rk4[REPEATS - 1],
           1e3 * t_sim_abm[0], 1e3 * t_sim_abm[REPEATS / 2], 1e3 * t_sim_abm[REPEATS - 1],
           1e3 * t_sim_rk4[0], 1e3 * t_sim_rk4[REPEATS / 2], 1e3 * t_sim_rk4[REPEATS - 1],
           1e3 * t_sim_plain[0], 1e3 * t_sim_plain[REPEATS / 2], 1e3 * t_sim_plain[REPEATS - 1], sink);
    return 0;
}
