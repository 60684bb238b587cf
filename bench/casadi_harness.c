/* Timing harness for a CasADi-generated function of the rhs (CasADi's own code generator, on the
 * functions of `mmsgen casadi`): compile with
 *   cc -O2 -std=c99 -DFN=<name> -DNX=<nx> -DNIN=<nin> -DNP=<np> casadi_harness.c <name>.c -lm
 * and pass the state (NX numbers), then the parameters (NP numbers; none when FN has no p input).
 * Prints one JSON object: the rhs time [min, median, max] in ns and the first xdot entries. */
#include "timing.h"
#include <stdio.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)

typedef long long int casadi_int;
int FN(const double **arg, double **res, casadi_int *iw, double *w, int mem);
int CAT(FN, _work)(casadi_int *sz_arg, casadi_int *sz_res, casadi_int *sz_iw, casadi_int *sz_w);

#define REPEATS 9
int main(int argc, char **argv)
{
    static double w[1 << 16];
    static casadi_int iw[1 << 10];
    double x[NX], x0[NX], u[NIN + 1] = {0}, p[NP + 1], xd[NX], t[REPEATS], sink = 0.0;
    const double *arg[8];
    double *res[8];
    casadi_int n_arg, n_res, n_iw, n_w;
    int i, r, k, n_calls = 200000;
    if (argc != 1 + NX + WITH_P * NP) { fprintf(stderr, "need %d values\n", NX + WITH_P * NP); return 2; }
    for (i = 0; i < NX; ++i) x0[i] = x[i] = atof(argv[1 + i]);
    for (i = 0; i < WITH_P * NP; ++i) p[i] = atof(argv[1 + NX + i]);
    CAT(FN, _work)(&n_arg, &n_res, &n_iw, &n_w);
    if (n_w > (casadi_int)(sizeof w / sizeof w[0]) || n_iw > (casadi_int)(sizeof iw / sizeof iw[0]) || n_arg > 8 || n_res > 8) {
        fprintf(stderr, "work arrays too small\n");
        return 3;
    }
    arg[0] = x;
    arg[1] = u;
    arg[2] = p;
    res[0] = xd;
    for (r = 0; r < REPEATS; ++r) {
        double t0 = now();
        for (k = 0; k < n_calls; ++k) {
            x[NX - 1] += 1e-12;   /* defeat hoisting, as bench/harness.c does */
            FN(arg, res, iw, w, 0);
            sink += xd[NX - 1];
        }
        t[r] = (now() - t0) / n_calls;
    }
    for (i = 0; i < NX; ++i) x[i] = x0[i];
    FN(arg, res, iw, w, 0);
    qsort(t, REPEATS, sizeof(double), cmp);
    printf("{\"rhs_ns\": [%.3f, %.3f, %.3f], \"xdot\": [", 1e9 * t[0], 1e9 * t[REPEATS / 2], 1e9 * t[REPEATS - 1]);
    for (i = 0; i < NX; ++i) printf("%s%.17g", i ? ", " : "", xd[i]);
    printf("], \"sink\": %g}\n", sink);
    return 0;
}
