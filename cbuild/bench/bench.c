/* libpycoop_bench: the timing loops of `pycoop bench` (pycoop.benchmarks), a library of its own
 * linked to the runtime libpycoop. It times a model's generated kernels and the controller step in
 * C with a monotonic clock, so that no Python overhead enters the figures, and uses only the
 * installed headers (pycoop.h, pycoop_model.h): what it times is what a user's C loop calls. */
#define _POSIX_C_SOURCE 199309L
#include <stdlib.h>
#include <time.h>

#include "pycoop.h"

PYCOOP_EXPORT int pycoop_bench_kernel(const pycoop_model *m, int slot, const double *const *in, int n_in,
                                      double *const *out, int n_out, long iterations, double *ns);
PYCOOP_EXPORT int pycoop_bench_controller(pycoop_controller *c, const double *q, const double *dq,
                                          const double *f, long iterations, double *ns_samples);

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Mean ns per call of kernel `slot` of model m over `iterations` calls, through the table's entry
 * point with CasADi's ABI: the n_in inputs and n_out outputs (NULL outputs skipped), the kernel's
 * other argument and result slots NULL, its work arrays allocated once before the clock starts.
 * PYCOOP_ERR_ARGUMENT also where the work arrays cannot be allocated. */
int pycoop_bench_kernel(const pycoop_model *m, int slot, const double *const *in, int n_in, double *const *out,
                        int n_out, long iterations, double *ns)
{
    const pycoop_kernel *k;
    const double *arg[64];
    double *res[64];
    int *iw;
    double *w, start;
    long i;
    int j, status = PYCOOP_OK;
    if (pycoop_model_check(m)) return PYCOOP_ERR_MODEL;
    if (slot < 0 || slot >= PYCOOP_N_KERNELS || !m->kernels[slot].eval || iterations < 1 || !ns || !in || !out)
        return PYCOOP_ERR_ARGUMENT;
    k = &m->kernels[slot];
    if (n_in < 0 || n_in > k->sz_arg || n_out < 0 || n_out > k->sz_res) return PYCOOP_ERR_ARGUMENT;
    for (j = 0; j < k->sz_arg; ++j) arg[j] = j < n_in ? in[j] : 0;
    for (j = 0; j < k->sz_res; ++j) res[j] = j < n_out ? out[j] : 0;
    iw = malloc((size_t)(k->sz_iw > 0 ? k->sz_iw : 1) * sizeof(int));
    w = malloc((size_t)(k->sz_w > 0 ? k->sz_w : 1) * sizeof(double));
    if (!iw || !w) {
        free(iw);
        free(w);
        return PYCOOP_ERR_ARGUMENT;
    }
    start = now();
    for (i = 0; i < iterations && !status; ++i)
        if (k->eval(arg, res, iw, w, 0)) status = PYCOOP_ERR_KERNEL;
    *ns = 1e9 * (now() - start) / (double)iterations;
    free(iw);
    free(w);
    return status;
}

/* ns of each of `iterations` controller steps at a fixed measurement (one sample per step, time
 * advancing by the controller's period). */
int pycoop_bench_controller(pycoop_controller *c, const double *q, const double *dq, const double *f,
                            long iterations, double *ns_samples)
{
    double tau[PYCOOP_MAX_JOINTS];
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
