/* Timing loops for `pycoop bench`: a model's generated kernels and the controller step, timed
 * in C with a monotonic clock so that no Python overhead enters the figures. */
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

PYCOOP_EXPORT int pycoop_bench_kernel(const pycoop_model *m, int slot, const double *const *in, int n_in,
                                      double *const *out, int n_out, long iterations, double *ns);
PYCOOP_EXPORT int pycoop_bench_controller(pycoop_controller *c, const double *q, const double *dq,
                                          const double *f, long iterations, double *ns_samples);

/* Mean ns per call of kernel `slot` of model m over `iterations` calls. */
int pycoop_bench_kernel(const pycoop_model *m, int slot, const double *const *in, int n_in, double *const *out,
                        int n_out, long iterations, double *ns)
{
    long i;
    double start;
    int status = PYCOOP_OK;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (slot < 0 || slot >= PYCOOP_N_KERNELS || iterations < 1 || !ns) return PYCOOP_ERR_ARGUMENT;
    start = now();
    for (i = 0; i < iterations && !status; ++i) status = pycoop_call(m, slot, in, n_in, out, n_out);
    *ns = 1e9 * (now() - start) / (double)iterations;
    return status;
}

/* ns of each of `iterations` controller steps at a fixed measurement (one sample per step). */
int pycoop_bench_controller(pycoop_controller *c, const double *q, const double *dq, const double *f,
                            long iterations, double *ns_samples)
{
    double tau[2 * PYCOOP_MAX_DOF];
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
