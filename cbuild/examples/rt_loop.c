/* rt_loop.c — pycoop's controller in a real-time loop against the simulated C plant.
 *
 *   pycoop_rt_loop PARAMS [--model LIBRARY] [--rate HZ] [--duration S] [--no-sleep] [--no-rt]
 *
 * PARAMS is a parameter file (format: params_file.h; write one with
 * `pycoop export-params seed --out seed.params`): the controller's and the plant's structs
 * of pycoop.h, one line per field, x0 = (q, q̇) of arm a and qc0, arm b's joints. The model is
 * the built-in planar one (linked), or with --model a model library loaded at start (dlopen; its
 * table `<prefix>model` with the prefix the params file names, e.g. a spatial model from the
 * cache: the file's "# model library:" comment gives its path), refused unless its size and
 * SHA-256 are those the file's `library` line records.
 *
 * Every tick k (simulated time t_k = k h, h = controller.period) the loop
 *   1. sleeps to its absolute deadline start + k / rate (clock_nanosleep, CLOCK_MONOTONIC,
 *      TIMER_ABSTIME);
 *   2. "measures": pycoop_plant_eval gives the internal force f(t_k^-) (the plant at x under
 *      the previous torque), arm b's joints q_c and rates q̇_c;
 *   3. steps the controller (the call timed with clock_gettime);
 *   4. advances the plant over [t_k, t_k + h] with the new torque held (pycoop_plant_advance).
 * This is the tick of pycoop_simulate, so the errors printed match `pycoop simulate`.
 * Ticks run k = 0 .. round(duration / h) (as many as pycoop_simulate's rows): --duration is
 * simulated seconds whatever --rate is. The wall-clock rate and the controller's rate 1/h are
 * separate: when they differ the plant runs at rate·h times real time (a note says so).
 * Bounds, checked before anything is allocated: 1 <= --rate <= 1e6 Hz, at most RT_MAX_TICKS
 * ticks (duration / h).
 *
 * Real time: mlockall(MCL_CURRENT | MCL_FUTURE) and SCHED_FIFO priority 80 are tried at
 * start; when refused the loop says so in one line and runs without them. --no-sleep runs the
 * ticks back to back (tests, valgrind) and then does not ask for SCHED_FIFO (a busy loop at
 * real-time priority would starve the CPU it runs on); no deadlines are counted. --no-rt
 * asks for neither (to compare with the default policy and paging).
 *
 * A deadline is missed when a tick starts (wakes) more than one period after its deadline.
 * The schedule is not shifted after a miss: later ticks catch up.
 *
 * Output: the latency of pycoop_controller_step (p50, p99, p99.9, max, ns; nearest rank),
 * the wake-up latency, missed deadlines, and the tracking error max |e_p| and force error
 * max |e_f| over the last simulated second (pycoop_controller_errors). A non-zero status
 * prints pycoop_status_message and the simulated time and exits 1; bad usage exits 2.
 *
 * All memory (the ~50 kB controller, the latency buffers) is allocated before the loop.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include <dlfcn.h>
#include <pycoop.h>
#include <pycoop_planar_kernels.h>

#include "params_file.h"
#include "sha256.h"

/* The model this loop runs: the built-in planar model, linked as libpycoop_planar. */
PYCOOP_EXPORT const pycoop_model *pycoop_planar_model(void);

#define NS_PER_S 1000000000LL
#define RT_MAX_TICKS 10000000L /* ticks of one run: 2 latency buffers of 8 bytes each per tick */
#define RT_MIN_RATE 1.0        /* Hz: the deadlines start + k / rate stay far below 2^63 ns */
#define RT_MAX_RATE 1e6

static pycoop_controller controller; /* static: ~100 kB, never on the stack */

static long long ns_of(const struct timespec *ts) { return (long long)ts->tv_sec * NS_PER_S + ts->tv_nsec; }

static struct timespec timespec_of(long long ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(ns / NS_PER_S);
    ts.tv_nsec = (long)(ns % NS_PER_S);
    return ts;
}

static long long now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ns_of(&ts);
}

static int compare_ll(const void *a, const void *b)
{
    const long long x = *(const long long *)a, y = *(const long long *)b;
    return (x > y) - (x < y);
}

/* nearest-rank percentile of sorted[0..n-1] */
static long long percentile(const long long *sorted, long n, double pct)
{
    long rank = (long)ceil(pct / 100.0 * (double)n);
    if (rank < 1) rank = 1;
    if (rank > n) rank = n;
    return sorted[rank - 1];
}

static double max_abs(const double *x, int n)
{
    double m = 0.0;
    int i;
    for (i = 0; i < n; ++i) m = fabs(x[i]) > m ? fabs(x[i]) : m;
    return m;
}

static void usage(FILE *to)
{
    fprintf(to, "usage: pycoop_rt_loop PARAMS [--model LIBRARY] [--rate HZ] [--duration S] [--no-sleep] [--no-rt]\n"
                "  PARAMS      parameter file (pycoop export-params SCENARIO --out PARAMS)\n"
                "  --model LIBRARY  the model library the file was written for (default: the built-in planar)\n"
                "  --rate HZ   loop rate, ticks per wall-clock second (default 1000; 1 to 1e6)\n"
                "  --duration S  simulated seconds (default 5), whatever --rate is\n"
                "  --no-sleep  run the ticks back to back, no SCHED_FIFO, no deadlines\n"
                "  --no-rt     ask for neither mlockall nor SCHED_FIFO\n");
}

static int parse_positive(const char *text, double *out)
{
    char *end;
    double v = strtod(text, &end);
    if (end == text || *end || !(v > 0) || !(v < 1e12)) return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    static pycoop_params_file pf;
    const char *path = 0, *library = 0;
    double rate = 1000.0, duration = 5.0, h;
    int no_sleep = 0, no_rt = 0, i, status = PYCOOP_OK;
    const char *where = "";
    char err[512];
    long steps, k, ticks = 0, missed = 0;
    long long period_ns, start, *latency, *wake;
    const pycoop_model *model = pycoop_planar_model();
    double x[2 * PYCOOP_MAX_COORDINATES], qc[PYCOOP_MAX_CARRIED], dqc[PYCOOP_MAX_CARRIED];
    double q[PYCOOP_MAX_JOINTS], dq[PYCOOP_MAX_JOINTS], f[PYCOOP_MAX_FORCE], tau[PYCOOP_MAX_JOINTS];
    double e_p[PYCOOP_MAX_COORDINATES], e_f[PYCOOP_MAX_FORCE];
    static double *memory; /* static: reachable until exit, like pf */
    int n, nc, nj, nt;
    double ep_late = 0.0, ef_late = 0.0, t_end, t = 0.0;
    long long t_begin, t_finish;

    for (i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--rate") && i + 1 < argc) {
            if (parse_positive(argv[++i], &rate) || rate < RT_MIN_RATE || rate > RT_MAX_RATE) {
                fprintf(stderr, "pycoop_rt_loop: bad --rate '%s': expected %g to %g Hz\n", argv[i], RT_MIN_RATE,
                        RT_MAX_RATE);
                return 2;
            }
        } else if (!strcmp(argv[i], "--duration") && i + 1 < argc) {
            if (parse_positive(argv[++i], &duration)) { fprintf(stderr, "pycoop_rt_loop: bad --duration '%s'\n", argv[i]); return 2; }
        } else if (!strcmp(argv[i], "--no-sleep")) {
            no_sleep = 1;
        } else if (!strcmp(argv[i], "--model") && i + 1 < argc) {
            library = argv[++i];
        } else if (!strcmp(argv[i], "--no-rt")) {
            no_rt = 1;
        } else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return 0;
        } else if (argv[i][0] != '-' && !path) {
            path = argv[i];
        } else {
            fprintf(stderr, "pycoop_rt_loop: unexpected argument '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    if (!path) { usage(stderr); return 2; }

    /* ---- initialisation: everything allocated and checked here ---- */
    if (library) {   /* the model library the params file was written for, its table by prefix */
        char prefix[128], symbol[160];
        void *handle;
        const pycoop_model *(*table)(void);
        char want_sha[65], got_sha[65];
        long want_size, got_size;
        if (pycoop_params_model(path, prefix, sizeof prefix, err, sizeof err) ||
            pycoop_params_library(path, &want_size, want_sha, err, sizeof err)) {
            fprintf(stderr, "pycoop_rt_loop: %s\n", err);
            return 2;
        }
        /* the library the file was written for, byte for byte, before it is mapped */
        if (pycoop_sha256_file(library, &got_size, got_sha)) {
            fprintf(stderr, "pycoop_rt_loop: --model %s: %s\n", library, strerror(errno));
            return 2;
        }
        if (got_size != want_size || strcmp(got_sha, want_sha)) {
            fprintf(stderr, "pycoop_rt_loop: --model %s: %ld bytes, SHA-256 %.16s...; %s was written for a library "
                    "of %ld bytes, SHA-256 %.16s... (a truncated or another library: regenerate the model, or "
                    "export the params file again)\n", library, got_size, got_sha, path, want_size, want_sha);
            return 2;
        }
        if (!(handle = dlopen(library, RTLD_NOW | RTLD_LOCAL))) {
            fprintf(stderr, "pycoop_rt_loop: --model %s: %s\n", library, dlerror());
            return 2;
        }
        snprintf(symbol, sizeof symbol, "%smodel", prefix);
        *(void **)(&table) = dlsym(handle, symbol);
        if (!table) {
            fprintf(stderr, "pycoop_rt_loop: --model %s: no %s (the params file's prefix)\n", library, symbol);
            return 2;
        }
        model = table();
    }
    if ((status = pycoop_model_check(model))) {
        fprintf(stderr, "pycoop_rt_loop: %s\n", pycoop_status_message(status));
        return 2;
    }
    n = model->n_coordinates, nc = model->n_carried, nj = model->n_joints, nt = model->n_force;
    if (pycoop_params_read(path, model, &pf, err, sizeof err)) {
        char prefix[128], ignored[256];
        fprintf(stderr, "pycoop_rt_loop: %s\n", err);
        if (!library && !pycoop_params_model(path, prefix, sizeof prefix, ignored, sizeof ignored) &&
            strcmp(prefix, model->prefix))
            fprintf(stderr, "pycoop_rt_loop: %s was written for the model library with prefix %s, not the built-in "
                            "planar model: pass --model LIBRARY (the file's \"# model library:\" line gives its path)\n",
                    path, prefix);
        return 2;
    }
    memory = malloc((size_t)pycoop_controller_memory_size(model) * sizeof(double));
    if (!memory) {
        fprintf(stderr, "pycoop_rt_loop: out of memory\n");
        pycoop_params_free(&pf);
        return 2;
    }
    if ((status = pycoop_controller_params_check(&pf.controller, err, sizeof err)) ||
        (status = pycoop_controller_init(&controller, &pf.controller, memory, pycoop_controller_memory_size(model)))) {
        printf("pycoop_controller_init: %s: %s (status %d) at t = 0 s\n", path,
               err[0] ? err : pycoop_status_message(status), status);
        return 1;
    }
    if ((status = pycoop_plant_params_check(&pf.plant, err, sizeof err))) {
        printf("plant params: %s: %s (status %d) at t = 0 s\n", path, err, status);
        return 1;
    }
    h = pf.controller.period;
    if (!(duration / h <= (double)RT_MAX_TICKS)) { /* before any cast: no float-to-integer overflow */
        fprintf(stderr, "pycoop_rt_loop: --duration %g s is %.4g ticks of %g s, more than %ld\n", duration,
                duration / h, h, RT_MAX_TICKS);
        return 2;
    }
    steps = (long)floor(duration / h + 0.5);
    if (steps < 1) steps = 1;
    t_end = (double)steps * h;
    period_ns = (long long)floor(1e9 / rate + 0.5);
    if (period_ns < 1) period_ns = 1;
    latency = malloc((size_t)(steps + 1) * sizeof *latency);
    wake = malloc((size_t)(steps + 1) * sizeof *wake);
    if (!latency || !wake) {
        fprintf(stderr, "pycoop_rt_loop: out of memory for %ld ticks\n", steps + 1);
        free(latency);
        free(wake);
        return 2;
    }
    memset(latency, 0, (size_t)(steps + 1) * sizeof *latency); /* touch the pages before locking */
    memset(wake, 0, (size_t)(steps + 1) * sizeof *wake);

    printf("pycoop_rt_loop: libpycoop %s, model %.12s, params %s\n", pycoop_version(), model->hash, path);
    if (no_rt)
        printf("memory: --no-rt, mlockall not requested\n");
    else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
        printf("memory: mlockall(MCL_CURRENT|MCL_FUTURE) ok\n");
    else
        printf("memory: mlockall not permitted (%s); pages may fault\n", strerror(errno));
    if (no_sleep || no_rt) {
        printf("scheduling: %s, SCHED_FIFO not requested\n", no_rt ? "--no-rt" : "--no-sleep");
    } else {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = 80;
        if (sched_get_priority_max(SCHED_FIFO) < sp.sched_priority) sp.sched_priority = sched_get_priority_max(SCHED_FIFO);
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
            printf("scheduling: SCHED_FIFO priority %d\n", sp.sched_priority);
        else
            printf("scheduling: SCHED_FIFO not permitted (%s); running under the default policy\n", strerror(errno));
    }
    {   /* pre-fault some stack for the loop */
        volatile char stack[64 * 1024];
        memset((char *)stack, 0, sizeof stack);
    }
    if (fabs(rate * h - 1.0) > 1e-9)
        printf("note: loop rate %g Hz, controller rate %g Hz: the plant runs at %g x real time\n", rate, 1.0 / h,
               rate * h);
    printf("running %ld ticks at %g Hz%s (%g s simulated)\n", steps + 1, rate,
           no_sleep ? " without sleeping" : "", t_end);
    fflush(stdout);

    /* ---- the loop: no allocation, no I/O ---- */
    memcpy(x, pf.x0, (size_t)(2 * n) * sizeof(double));
    memcpy(qc, pf.qc0, (size_t)nc * sizeof(double));   /* the carried coordinates: the closure's warm start */
    memset(tau, 0, sizeof tau);
    t_begin = now_ns();
    start = t_begin + period_ns; /* first deadline one period ahead */
    for (k = 0; k <= steps; ++k) {
        const long long deadline = start + (long long)k * period_ns;
        long long woke, t0, t1;
        t = (double)k * h;
        if (!no_sleep) {
            struct timespec ts = timespec_of(deadline);
            int rc;
            while ((rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, 0)) == EINTR) {}
            woke = now_ns();
            wake[k] = woke - deadline;
            if (woke > deadline + period_ns) ++missed;
        }
        /* measure: f(t_k^-) under the previous torque; the carried coordinates from the closure */
        if ((status = pycoop_plant_eval(&pf.plant, t, x, tau, 0, f, 0, qc, dqc))) {
            where = "pycoop_plant_eval";
            break;
        }
        /* every joint in arm order, as a robot's encoders give them */
        for (i = 0; i < n; ++i) q[model->coordinate_joint[i]] = x[i], dq[model->coordinate_joint[i]] = x[n + i];
        for (i = 0; i < nc; ++i) q[model->coordinate_joint[n + i]] = qc[i], dq[model->coordinate_joint[n + i]] = dqc[i];
        if (max_abs(dq, nj) > pf.plant.max_speed || max_abs(f, nt) > pf.plant.max_force) {
            status = PYCOOP_ERR_BOUND;
            where = max_abs(f, nt) > pf.plant.max_force ? "plant (|f| > max_force)" : "plant (|dq| > max_speed)";
            break;
        }
        t0 = now_ns();
        status = pycoop_controller_step(&controller, t, q, dq, f, tau);
        t1 = now_ns();
        if (status) { where = "pycoop_controller_step"; break; }
        latency[k] = t1 - t0;
        ++ticks;
        if (t >= t_end - 1.0) {
            pycoop_controller_errors(&controller, e_p, 0, e_f);
            if (max_abs(e_p, n) > ep_late) ep_late = max_abs(e_p, n);
            if (max_abs(e_f, nt) > ef_late) ef_late = max_abs(e_f, nt);
        }
        if (k == steps) break;
        /* qc: the carried warm start of an iterative model's closure */
        if ((status = pycoop_plant_advance(&pf.plant, t, h, tau, x, qc))) {
            where = "pycoop_plant_advance";
            break;
        }
    }
    t_finish = now_ns();

    /* ---- report ---- */
    if (status) {
        printf("error: %s: %s (status %d) at t = %.6f s (tick %ld)\n", where, pycoop_status_message(status), status,
               t, k);
        free(latency);
        free(wake);
        return 1;
    }
    printf("ran %ld ticks in %.3f s wall\n", ticks, (double)(t_finish - t_begin) / 1e9);
    qsort(latency, (size_t)ticks, sizeof *latency, compare_ll);
    printf("controller step latency (ns): p50 %lld p99 %lld p99.9 %lld max %lld\n", percentile(latency, ticks, 50.0),
           percentile(latency, ticks, 99.0), percentile(latency, ticks, 99.9), latency[ticks - 1]);
    if (no_sleep) {
        printf("missed deadlines: n/a (--no-sleep)\n");
    } else {
        qsort(wake, (size_t)ticks, sizeof *wake, compare_ll);
        printf("wake-up latency (ns): p50 %lld p99 %lld p99.9 %lld max %lld\n", percentile(wake, ticks, 50.0),
               percentile(wake, ticks, 99.0), percentile(wake, ticks, 99.9), wake[ticks - 1]);
        printf("missed deadlines: %ld of %ld (tick started more than one period, %lld ns, after its deadline)\n",
               missed, ticks, period_ns);
    }
    printf("tracking error (max |e_p| over the last second): %.6e rad\n", ep_late);
    printf("force error (max |e_f| over the last second): %.6e\n", ef_late);
    free(latency);
    free(wake);
    return 0;
}
