/* Sanitised run of one generated model (compile with -fsanitize=address,undefined -DMODEL=<prefix>
 * -DPFX=<PREFIX>): STEPS steps (1e5) from the state in argv, then probes read from stdin (NX numbers
 * per line) through every function. A probe either gets an error status or finite outputs.
 * Prints: steps done, probes, probes with an error status, status histogram. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "model.h"

static int finite_all(const double *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) if (!isfinite(v[i])) return 0;
    return 1;
}

#ifndef STEPS
#define STEPS 100000     /* RK4 and predictor-corrector steps of 1 ms, alternating */
#endif

int main(int argc, char **argv)
{
    double x[M(NX)], xn[M(NX)], xd[M(NX)], u[M(NIN) + 1] = {0}, p0[M(NP)], p[M(NPW)], lam[M(NLAMBDA)], e[3], y[M(NY)];
    double hol[M(NHOL) + 1], vel[M(NLAMBDA)];
    int i, k, st, probes = 0, errors = 0, hist[16] = {0}, steps = 0;
    F(abm_state) s;
    if (argc != M(NX) + 1) return 2;
    for (i = 0; i < M(NX); ++i) x[i] = atof(argv[i + 1]);
    F(default_parameters)(p0);
    if (F(prepare)(p0, p) != M(OK)) return 6;
    F(abm_init)(&s);
    for (k = 0; k < STEPS; ++k) {
        st = (k % 2) ? F(rk4_step)(x, u, p, 1e-3, xn) : F(abm_step)(&s, x, u, p, 1e-3, xn);
        if (st != M(OK)) { fprintf(stderr, "step %d: status %d\n", k, st); return 3; }
        if (!finite_all(xn, M(NX))) { fprintf(stderr, "NaN at step %d\n", k); return 4; }
        for (i = 0; i < M(NX); ++i) x[i] = xn[i];
        steps++;
    }
    for (;;) {
        int got = 0, bad = 0;
        for (i = 0; i < M(NX); ++i) got += scanf("%lf", &x[i]);
        if (got != M(NX)) break;
        probes++;
        st = F(dynamics)(x, u, p, xd, lam);
        hist[st & 15]++;
        if (st == M(OK) && (!finite_all(xd, M(NX)) || !finite_all(lam, M(NLAMBDA)))) bad = 1;
        st = F(rhs)(x, u, p, xd);
        if (st == M(OK) && !finite_all(xd, M(NX))) bad = 1;
        if (st != M(OK)) errors++;
        st = F(energy)(x, p, e);
        if (st == M(OK) && !finite_all(e, 3)) bad = 1;
        st = F(outputs)(x, p, y);
        if (st == M(OK) && !finite_all(y, M(NY))) bad = 1;
        st = F(residuals)(x, p, hol, vel);
        if (st == M(OK) && (!finite_all(hol, M(NHOL)) || !finite_all(vel, M(NLAMBDA)))) bad = 1;
        st = F(project)(x, p, xn);
        if (st == M(OK) && !finite_all(xn, M(NX))) bad = 1;
        st = F(rk4_step)(x, u, p, 1e-3, xn);
        if (st == M(OK) && !finite_all(xn, M(NX))) bad = 1;
        if (bad) { fprintf(stderr, "probe %d: status OK with a non-finite output\n", probes); return 5; }
    }
    printf("%d %d %d", steps, probes, errors);
    for (i = 0; i < 8; ++i) printf(" %d", hist[i]);
    printf("\n");
    return 0;
}
