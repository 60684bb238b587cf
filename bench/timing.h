/* Timing helpers shared by the bench harnesses. */
#ifndef MMSGEN_BENCH_TIMING_H
#define MMSGEN_BENCH_TIMING_H
#define _POSIX_C_SOURCE 199309L
#include <stdlib.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}
#endif
