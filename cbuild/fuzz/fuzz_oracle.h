/* The checks both fuzz drivers judge results by (fuzz_pycoop.c, fuzz_spatial.c). */
#ifndef PYCOOP_FUZZ_ORACLE_H
#define PYCOOP_FUZZ_ORACLE_H

#include <math.h>

#include <pycoop.h>

/* 1 if every one of the k values is finite */
static int finite(const double *x, int k)
{
    int i;
    for (i = 0; i < k; ++i)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* 1 if s is a status of the runtime's table (pycoop_statuses) */
static int known_status(int s)
{
    int count, i;
    const pycoop_status_info *t = pycoop_statuses(&count);
    for (i = 0; i < count; ++i)
        if (t[i].code == s) return 1;
    return 0;
}

#endif
