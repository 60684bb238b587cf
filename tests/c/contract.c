/* The C contract of one generated model (compile with -fsanitize=address,undefined -DMODEL=<prefix>
 * -DPFX=<PREFIX>): every function, called where it must fail, returns an error status and leaves every
 * output as it was; a failed predictor-corrector step leaves its history as it was, so the next good
 * step is bit for bit the one an undisturbed run takes; the multi-step entry points refuse a bad
 * stepper, step count or step. argv: a good state (NX numbers). stdin: states to fail on (NX numbers
 * a line). Prints the number of failing calls checked; exits non-zero at the first breach. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#define N(x) ((int)(sizeof(x) / sizeof((x)[0])))

typedef F(real) real;
static const real SENTINEL = (real)-12345.25;
static long checked = 0;

static void fill(real *v, int n) { int i; for (i = 0; i < n; ++i) v[i] = SENTINEL; }

static void untouched(const char *what, int st, const real *v, int n)
{
    int i;
    if (st == M(OK)) return;
    checked++;
    for (i = 0; i < n; ++i) {
        if (v[i] != SENTINEL) { fprintf(stderr, "%s: status %d but output %d written\n", what, st, i); exit(10); }
    }
}

static int same(const void *a, const void *b, size_t n) { return memcmp(a, b, n) == 0; }

int main(int argc, char **argv)
{
    real good[M(NX)], bad[M(NX)], u[M(NIN) + 1] = {0}, p0[M(NP)], p[M(NPW)], pbad[M(NP)], pw2[M(NPW)];
    real xd[M(NX)], lam[M(NLAMBDA)], e[3], y[M(NY)], hol[M(NHOL) + 1], vel[M(NLAMBDA)], jac[M(NHOL_JAC) + 1];
    real xn[M(NX)], xs[3 * M(NX)], rows[2 * M(NX)], outs[2 * M(NX)];
    int status[2], i, k, st, done, probes = 0;
    F(abm_state) s, before, undisturbed;
    if (argc != M(NX) + 1) return 2;
    for (i = 0; i < M(NX); ++i) good[i] = (real)atof(argv[i + 1]);
    F(default_parameters)(p0);
    if (F(prepare)(p0, p) != M(OK)) return 6;

    /* prepare: a parameter that is not a number */
    for (i = 0; i < M(NP); ++i) pbad[i] = p0[i];
    if (M(NP) > 0) {
        pbad[0] = (real)NAN;
        fill(pw2, M(NPW));
        st = F(prepare)(pbad, pw2);
        if (st == M(OK)) { fprintf(stderr, "prepare accepted a NaN parameter\n"); return 11; }
        untouched("prepare", st, pw2, M(NPW));
    }

    /* the multi-step entry points refuse bad arguments and write nothing */
    F(abm_init)(&s);
    fill(xs, N(xs));
    st = F(integrate)(&s, good, u, p, (real)1e-3, 2, 7, xs, &done);
    if (st != M(ERR_ARGUMENT) || done != 0) { fprintf(stderr, "integrate took stepper 7 (%d)\n", st); return 12; }
    untouched("integrate(stepper 7)", st, xs, N(xs));
    st = F(integrate)(&s, good, u, p, (real)1e-3, -1, 0, xs, &done);
    if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "integrate took steps = -1 (%d)\n", st); return 12; }
    untouched("integrate(steps -1)", st, xs, N(xs));
    st = F(integrate)(&s, good, u, p, (real)NAN, 2, 0, xs, &done);
    if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "integrate took h = NaN (%d)\n", st); return 12; }
    untouched("integrate(h NaN)", st, xs, N(xs));

    /* every argument documented is checked (issue 33, item 7) */
    st = F(integrate)(&s, good, u, p, (real)1e-3, 2, 0, NULL, &done);
    if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "integrate took xs = NULL (%d)\n", st); return 12; }
    st = F(integrate)(NULL, good, u, p, (real)1e-3, 2, 1, xs, &done);
    if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "integrate took s = NULL for the predictor-corrector (%d)\n", st); return 12; }
    st = F(integrate)(&s, good, u, p, (real)1e-3, 2, 0, xs, NULL);
    if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "integrate took done = NULL (%d)\n", st); return 12; }
    untouched("integrate(NULL)", st, xs, N(xs));
    {
        real h = (real)0;
        long stats[3] = {-1, -1, -1};
        const real inf = (real)INFINITY;
        fill(xs, N(xs));
        st = F(adaptive)(good, u, p, (real)0, (real)1e-2, 2, inf, (real)1e-8, &h, xs, &done, stats);
        if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "adaptive took rtol = inf (%d)\n", st); return 12; }
        untouched("adaptive(rtol inf)", st, xs, N(xs));
        st = F(adaptive)(good, u, p, (real)0, (real)1e-2, 2, (real)1e-8, inf, &h, xs, &done, stats);
        if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "adaptive took atol = inf (%d)\n", st); return 12; }
        untouched("adaptive(atol inf)", st, xs, N(xs));
        st = F(adaptive)(good, u, p, (real)0, (real)1e-2, 2, (real)1e-8, (real)1e-8, &h, xs, NULL, stats);
        if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "adaptive took done = NULL (%d)\n", st); return 12; }
        /* complete: a position that is not finite (no argument of v_D, so it was passed through) */
        for (i = 0; i < M(NX); ++i) bad[i] = good[i];
        bad[M(X_POS_X)] = inf;
        fill(xn, M(NX));
        st = F(complete)(bad, p, xn);
        if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "complete took an infinite position (%d)\n", st); return 12; }
        untouched("complete(position inf)", st, xn, M(NX));
        /* a batch with a negative stride or a NULL array reads nothing and computes nothing */
        fill(outs, N(outs));
        status[0] = status[1] = 99;
        if (F(rhs_batch)(2, good, -M(NX), u, 0, p, 0, outs, status) != -1 || status[0] != 99) {
            fprintf(stderr, "rhs_batch took a negative stride\n"); return 12;
        }
        if (F(rhs_batch)(2, good, M(NX), u, 0, p, 0, NULL, status) != -1 || F(rhs_batch)(-1, good, 0, u, 0, p, 0, outs, status) != -1) {
            fprintf(stderr, "rhs_batch took a NULL output or n < 0\n"); return 12;
        }
        untouched("rhs_batch(stride -NX)", M(ERR_ARGUMENT), outs, N(outs));
        /* prepare and initial_state refuse a value beyond the loader's bound (|value| <= 1e6) */
        if (M(NP) > 0) {
            for (i = 0; i < M(NP); ++i) pbad[i] = p0[i];
            pbad[0] = (real)2e6;
            fill(pw2, M(NPW));
            st = F(prepare)(pbad, pw2);
            if (st != M(ERR_PARAMETER)) { fprintf(stderr, "prepare took a parameter of 2e6 (%d)\n", st); return 12; }
            untouched("prepare(2e6)", st, pw2, M(NPW));
        }
        {
            real init[M(NINIT)];
            F(initial_defaults)(init);
            init[0] = (real)2e6;
            fill(xn, M(NX));
            st = F(initial_state)(init, p, xn);
            if (st != M(ERR_ARGUMENT)) { fprintf(stderr, "initial_state took a value of 2e6 (%d)\n", st); return 12; }
            untouched("initial_state(2e6)", st, xn, M(NX));
        }
    }

    /* a warm predictor-corrector history, and the next good step of an undisturbed run */
    F(abm_init)(&s);
    for (k = 0; k < 6; ++k) {
        if (F(abm_step)(&s, good, u, p, (real)1e-3, good) != M(OK)) { fprintf(stderr, "warm-up failed\n"); return 7; }
    }
    undisturbed = s;
    {
        real x_und[M(NX)];
        if (F(abm_step)(&undisturbed, good, u, p, (real)1e-3, x_und) != M(OK)) return 7;

        for (;;) {
            int got = 0;
            for (i = 0; i < M(NX); ++i) {
                double v;
                got += scanf("%lf", &v);
                bad[i] = (real)v;
            }
            if (got != M(NX)) break;
            probes++;
            fill(xd, M(NX)); untouched("rhs", F(rhs)(bad, u, p, xd), xd, M(NX));
            fill(xd, M(NX)); fill(lam, M(NLAMBDA));
            st = F(dynamics)(bad, u, p, xd, lam);
            untouched("dynamics xdot", st, xd, M(NX)); untouched("dynamics lambda", st, lam, M(NLAMBDA));
            fill(e, 3); untouched("energy", F(energy)(bad, p, e), e, 3);
            fill(y, M(NY)); untouched("outputs", F(outputs)(bad, p, y), y, M(NY));
            fill(hol, N(hol)); fill(vel, M(NLAMBDA));
            st = F(residuals)(bad, p, hol, vel);
            untouched("residuals holonomic", st, hol, N(hol)); untouched("residuals velocity", st, vel, M(NLAMBDA));
            fill(hol, N(hol)); fill(jac, N(jac));
            st = F(holonomic_jacobian)(bad, p, hol, jac);
            untouched("holonomic_jacobian", st, hol, N(hol)); untouched("holonomic_jacobian J", st, jac, N(jac));
            fill(xn, M(NX)); untouched("project", F(project)(bad, p, xn), xn, M(NX));
            fill(xn, M(NX)); untouched("complete", F(complete)(bad, p, xn), xn, M(NX));
            fill(xn, M(NX)); untouched("rk4_step", F(rk4_step)(bad, u, p, (real)1e-3, xn), xn, M(NX));
            /* a failed predictor-corrector step: neither x_next nor the history changes */
            before = s;
            fill(xn, M(NX));
            st = F(abm_step)(&s, bad, u, p, (real)1e-3, xn);
            untouched("abm_step", st, xn, M(NX));
            if (st != M(OK) && !same(&s, &before, sizeof s)) { fprintf(stderr, "abm_step changed its history\n"); return 13; }
            if (st == M(OK)) s = before;       /* this probe happened to be admissible: forget it */
            /* a batch with one failing row: that row untouched, the other computed */
            for (i = 0; i < M(NX); ++i) { rows[i] = bad[i]; rows[M(NX) + i] = good[i]; }
            fill(outs, N(outs));
            F(rhs_batch)(2, rows, M(NX), u, 0, p, 0, outs, status);
            untouched("rhs_batch row 0", status[0], outs, M(NX));
            if (status[1] != M(OK) || outs[M(NX)] == SENTINEL) { fprintf(stderr, "rhs_batch lost the good row\n"); return 14; }
        }
        /* after every failed step, the next good one is exactly the undisturbed run's */
        if (F(abm_step)(&s, good, u, p, (real)1e-3, xn) != M(OK)) return 7;
        if (!same(xn, x_und, sizeof xn)) { fprintf(stderr, "a failed abm_step changed the next step\n"); return 15; }
    }
    printf("%d %ld\n", probes, checked);
    return 0;
}
