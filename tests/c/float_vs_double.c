/* The float and the double build of one model, and a second model, linked into one program under
 * different prefixes (no symbol clash), run side by side over the free-bicycle 5 s run.
 * argv: the double initial state (NX numbers). Prints: max |diff| of roll, steer, V0y; max |height|
 * of the float build; then 0 status. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "bikef.h"
#include "biked.h"
#include "bikep.h"

int main(int argc, char **argv)
{
    double xd[BIKED_NX], pd0[BIKED_NP], pd[BIKED_NPW], ud[BIKED_NIN] = {0}, yd[BIKED_NY], hd[BIKED_NHOL], vd[BIKED_NLAMBDA];
    float xf[BIKEF_NX], pf0[BIKEF_NP], pf[BIKEF_NPW], uf[BIKEF_NIN] = {0}, yf[BIKEF_NY], hf[BIKEF_NHOL], vf[BIKEF_NLAMBDA];
    double pp0[BIKEP_NP], pp[BIKEP_NPW], xp[BIKEP_NX], dxp[BIKEP_NX], up[BIKEP_NIN] = {0};
    double droll = 0, dsteer = 0, dspeed = 0, hmax = 0;
    int i, k, st;
    if (argc != BIKED_NX + 1) return 2;
    for (i = 0; i < BIKED_NX; ++i) { xd[i] = atof(argv[i + 1]); xf[i] = (float)xd[i]; xp[i] = xd[i]; }
    bikef_default_parameters(pf0);
    biked_default_parameters(pd0);
    bikep_default_parameters(pp0);
    if (bikef_prepare(pf0, pf) || biked_prepare(pd0, pd) || bikep_prepare(pp0, pp)) return 5;
    if (bikep_rhs(xp, up, pp, dxp) != BIKEP_OK) return 3;
    if (bikef_project(xf, pf, xf) != BIKEF_OK) return 4;
    for (k = 0; k < 1000; ++k) {          /* 5 s at dt = 5 ms, RK4 */
        if ((st = biked_rk4_step(xd, ud, pd, 0.005, xd)) != BIKED_OK) return 10 + st;
        if ((st = bikef_rk4_step(xf, uf, pf, 0.005f, xf)) != BIKEF_OK) return 20 + st;
        biked_outputs(xd, pd, yd);
        bikef_outputs(xf, pf, yf);
        bikef_residuals(xf, pf, hf, vf);
        biked_residuals(xd, pd, hd, vd);
        droll = fmax(droll, fabs(yd[BIKED_Y_ROLL] - (double)yf[BIKEF_Y_ROLL]));
        dsteer = fmax(dsteer, fabs(yd[BIKED_Y_STEER] - (double)yf[BIKEF_Y_STEER]));
        dspeed = fmax(dspeed, fabs(xd[BIKED_X_V0Y] - (double)xf[BIKEF_X_V0Y]));
        for (i = 0; i < BIKEF_NHOL; ++i) hmax = fmax(hmax, fabs((double)hf[i]));
    }
    printf("%.6e %.6e %.6e %.6e\n", droll, dsteer, dspeed, hmax);
    return 0;
}
