/* The C API's initial state, as an embedding program calls it (compile with -DMODEL=<prefix>
 * -DPFX=<PREFIX>): default parameters, prepare, the initial values' defaults, then NAME=VALUE pairs
 * from argv by their index, then <prefix>_initial_state. Prints the status, then the state, one
 * number a line (%.17g); then the attitude back from the quaternion. */
#include <stdio.h>
#include <stdlib.h>

#include "model.h"

int main(int argc, char **argv)
{
    F(real) p[M(NP)], pw[M(NPW)], init[M(NINIT)], x[M(NX)], att[3];
    int i, st;
    F(default_parameters)(p);
    st = F(prepare)(p, pw);
    if (st != M(OK)) { printf("%d\n", st); return 0; }
    F(initial_defaults)(init);
    for (i = 1; i + 1 < argc; i += 2) { init[atoi(argv[i])] = (F(real))strtod(argv[i + 1], NULL); }
    st = F(initial_state)(init, pw, x);
    printf("%d\n", st);
    if (st != M(OK)) { return 0; }
    for (i = 0; i < M(NX); ++i) { printf("%.17g\n", (double)x[i]); }
    st = F(attitude_from_quat)(&x[M(X_QUAT_W)], att);
    if (st != M(OK)) { printf("attitude_from_quat: %d\n", st); return 1; }
    for (i = 0; i < 3; ++i) { printf("%.17g\n", (double)att[i]); }
    return 0;
}
