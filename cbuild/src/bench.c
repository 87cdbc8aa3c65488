/* Timing loops for `pycoop bench`: the generated kernels and the controller step, timed in C
 * with a monotonic clock so that no Python overhead enters the figures. */
#define _POSIX_C_SOURCE 199309L
#include <string.h>
#include <time.h>

#include "internal.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const struct {
    const char *name;
    pycoop_kernel fn;
} KERNELS[] = {
    {"pycoop_closure", pycoop_closure}, {"pycoop_terms", pycoop_terms},
    {"pycoop_regressor", pycoop_regressor}, {"pycoop_forward_dynamics", pycoop_forward_dynamics},
    {"pycoop_control_terms", pycoop_control_terms}, {"pycoop_object_state", pycoop_object_state},
    {"pycoop_energy", pycoop_energy}, {"pycoop_desired", pycoop_desired},
    {"pycoop_plant_rhs", pycoop_plant_rhs},
};

PYCOOP_EXPORT int pycoop_bench_kernel(const char *name, const double *const *in, int n_in,
                                      double *const *out, int n_out, long iterations, double *ns);
PYCOOP_EXPORT int pycoop_bench_controller(pycoop_controller *c, const double *q, const double *dq,
                                          const double *f, long iterations, double *ns_samples);

/* Mean ns per call of the kernel called `name` over `iterations` calls. */
int pycoop_bench_kernel(const char *name, const double *const *in, int n_in, double *const *out, int n_out,
                        long iterations, double *ns)
{
    long i;
    double start;
    int status = PYCOOP_OK, k = -1, j;
    for (j = 0; name && j < (int)(sizeof KERNELS / sizeof KERNELS[0]); ++j)
        if (!strcmp(KERNELS[j].name, name)) k = j;
    if (k < 0 || iterations < 1 || !ns) return PYCOOP_ERR_ARGUMENT;
    start = now();
    for (i = 0; i < iterations && !status; ++i) status = pycoop_call(KERNELS[k].fn, in, n_in, out, n_out);
    *ns = 1e9 * (now() - start) / (double)iterations;
    return status;
}

/* ns of each of `iterations` controller steps at a fixed measurement (one sample per step). */
int pycoop_bench_controller(pycoop_controller *c, const double *q, const double *dq, const double *f,
                            long iterations, double *ns_samples)
{
    double tau[2 * PYCOOP_N];
    long i;
    int status;
    if (!c || !q || !dq || !f || !ns_samples || iterations < 1) return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < iterations; ++i) {
        const double start = now();
        status = pycoop_controller_step(c, (double)i * c->p.period, q, dq, f, tau);
        ns_samples[i] = 1e9 * (now() - start);
        if (status) return status;
    }
    return PYCOOP_OK;
}
