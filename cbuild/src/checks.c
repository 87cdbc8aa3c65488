/* Parameter checks that say which field failed and what range it allows.
 *
 * Messages name the field as the parameter file does ("controller.gamma",
 * "plant.substeps", "controller.max_torque[4]") and are one line, at most `size` bytes
 * (truncated, always terminated). The status is that of the first failing field. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"

int pycoop_report(char *message, size_t size, int status, const char *fmt, ...)
{
    va_list ap;
    if (message && size > 0) {
        va_start(ap, fmt);
        vsnprintf(message, size, fmt, ap);
        va_end(ap);
    }
    return status;
}

static int ok(char *message, size_t size)
{
    if (message && size > 0) message[0] = '\0';
    return PYCOOP_OK;
}

/* First non-finite entry of x[0..n-1], or -1. */
static int first_nonfinite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i])) return i;
    return -1;
}

#define FINITE_ARRAY(prefix, name, ptr, n)                                                                 \
    do {                                                                                                   \
        const int bad_ = first_nonfinite((ptr), (n));                                                      \
        if (bad_ >= 0)                                                                                     \
            return pycoop_report(message, size, PYCOOP_ERR_NONFINITE, prefix "." name "[%d]: expected a finite "   \
                          "number, got %g", bad_, (ptr)[bad_]);                                            \
    } while (0)

/* every kin entry a model folded into its kernels (kin_fixed, pycoop_model.h) must be that value */
#define KIN_AS_FOLDED(prefix, kin)                                                                         \
    do {                                                                                                   \
        int i_;                                                                                            \
        for (i_ = 0; m->kin_fixed && i_ < m->n_kin; ++i_)                                                  \
            if (!isnan(m->kin_fixed[i_]) && !((kin)[i_] == m->kin_fixed[i_]))                              \
                return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, prefix ".kin[%d] (%s): expected %.17g, "  \
                              "the value model %s folded into its kernels (its URDF chain), got %.17g",      \
                              i_, m->kin_names[i_], m->kin_fixed[i_], m->name, (kin)[i_]);                   \
    } while (0)

/* |c^2 + s^2 - 1| allowed of a grasp's (cos, sin) in kin: cos/sin of one angle in doubles are
 * within a few 1e-16 of the unit circle */
#define PYCOOP_UNIT_TOLERANCE 1e-12

/* A kin entry named "<arm>.grasp_cos" followed by "<arm>.grasp_sin" (the planar layout, symbolic/layout.py)
 * carries a grasp orientation as its cosine and sine: 1 if entry i starts such a pair. */
static int grasp_cos_sin_at(const pycoop_model *m, int i)
{
    const char *cos_name = m->kin_names[i], *sin_name, *dot = cos_name;
    size_t arm;
    while (*dot && *dot != '.') ++dot;
    if (*dot != '.' || dot[1] != 'g' || strcmp(dot + 1, "grasp_cos") || i + 1 >= m->n_kin) return 0;
    arm = (size_t)(dot - cos_name) + 1;
    sin_name = m->kin_names[i + 1];
    return !strncmp(sin_name, cos_name, arm) && !strcmp(sin_name + arm, "grasp_sin");
}

/* every grasp (cos, sin) pair of kin (grasp_cos_sin_at) must be a unit vector to 1e-12 */
#define KIN_GRASPS_UNIT(prefix, kin)                                                                       \
    do {                                                                                                   \
        int i_;                                                                                            \
        for (i_ = 0; i_ + 1 < m->n_kin; ++i_)                                                              \
            if (grasp_cos_sin_at(m, i_)) {                                                                 \
                const double c_ = (kin)[i_], s_ = (kin)[i_ + 1], e_ = c_ * c_ + s_ * s_ - 1.0;             \
                if (!(fabs(e_) <= PYCOOP_UNIT_TOLERANCE))                                                  \
                    return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, prefix ".kin[%d], kin[%d] (%s, %s): "  \
                                  "expected the cosine and sine of the grasp angle, a unit vector "          \
                                  "(|c^2 + s^2 - 1| <= %g), got (%.17g, %.17g), c^2 + s^2 - 1 = %.3g",     \
                                  i_, i_ + 1, m->kin_names[i_], m->kin_names[i_ + 1], PYCOOP_UNIT_TOLERANCE, \
                                  c_, s_, e_);                                                             \
                ++i_;                                                                                      \
            }                                                                                              \
    } while (0)

/* A kin entry named "<part>.R00" followed by "<part>.R01" ... "<part>.R22" (the spatial layout,
 * symbolic/spatial_chain.py: a placement's rotation, row-major) starts a 3×3 rotation matrix:
 * 1 if entry i does. */
static int rotation_at(const pycoop_model *m, int i)
{
    static const char *const keys[9] = {"R00", "R01", "R02", "R10", "R11", "R12", "R20", "R21", "R22"};
    const char *name = m->kin_names[i];
    size_t len = strlen(name), part;
    int k;
    if (i + 9 > m->n_kin || len < 4 || strcmp(name + len - 4, ".R00")) return 0;
    part = len - 3;   /* "<part>." */
    for (k = 1; k < 9; ++k) {
        const char *other = m->kin_names[i + k];
        if (strncmp(other, name, part) || strcmp(other + part, keys[k])) return 0;
    }
    return 1;
}

/* max |RᵀR − I| over the entries of the row-major 3×3 R */
static double orthonormality_error(const double *r)
{
    double worst = 0.0;
    int i, j, k;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            double dot = 0.0;
            for (k = 0; k < 3; ++k) dot += r[3 * k + i] * r[3 * k + j];
            dot -= i == j ? 1.0 : 0.0;
            if (!(fabs(dot) <= worst)) worst = fabs(dot);
        }
    return worst;
}

static double det3(const double *r)
{
    return r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
           r[2] * (r[3] * r[7] - r[4] * r[6]);
}

/* every rotation of kin (rotation_at) must be orthonormal to 1e-12 with determinant +1 */
#define KIN_ROTATIONS(prefix, kin)                                                                         \
    do {                                                                                                   \
        int i_;                                                                                            \
        for (i_ = 0; i_ + 9 <= m->n_kin; ++i_)                                                             \
            if (rotation_at(m, i_)) {                                                                      \
                const double e_ = orthonormality_error((kin) + i_), d_ = det3((kin) + i_);                 \
                if (!(e_ <= PYCOOP_UNIT_TOLERANCE) || !(d_ > 0))                                           \
                    return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, prefix ".kin[%d..%d] (%s..R22): "     \
                                  "expected a rotation matrix, row-major (max |R^T R - I| <= %g, det +1), "  \
                                  "got max |R^T R - I| = %.3g, det %.3g", i_, i_ + 8, m->kin_names[i_],      \
                                  PYCOOP_UNIT_TOLERANCE, e_, d_);                                          \
                i_ += 8;                                                                                   \
            }                                                                                              \
    } while (0)

/* 1 if Θ entry i is a mass: its name is "m" or ends in ".m" (symbolic/layout.py, spatial_chain.py) */
static int mass_at(const pycoop_model *m, int i)
{
    const char *name = m->theta_names[i];
    const size_t len = strlen(name);
    return !strcmp(name, "m") || (len >= 2 && !strcmp(name + len - 2, ".m"));
}

/* every mass of a Θ (mass_at) must be >= 0 */
#define THETA_MASSES(prefix, name, theta)                                                                  \
    do {                                                                                                   \
        int i_;                                                                                            \
        for (i_ = 0; i_ < m->n_theta; ++i_)                                                                \
            if (mass_at(m, i_) && !((theta)[i_] >= 0))                                                     \
                return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, prefix "." name "[%d] (%s): expected a "  \
                              "mass >= 0 kg, got %g", i_, m->theta_names[i_], (theta)[i_]);                \
    } while (0)

#define FINITE(prefix, name, value)                                                                        \
    do {                                                                                                   \
        if (!isfinite(value))                                                                              \
            return pycoop_report(message, size, PYCOOP_ERR_NONFINITE, prefix "." name ": expected a finite number, " \
                          "got %g", (double)(value));                                                       \
    } while (0)

/* each entry of ptr[0..n-1] must satisfy `cond` (written in terms of v_); `range` says it */
#define EACH(prefix, name, ptr, n, cond, range)                                                            \
    do {                                                                                                   \
        int i_;                                                                                            \
        for (i_ = 0; i_ < (n); ++i_) {                                                                     \
            const double v_ = (ptr)[i_];                                                                   \
            if (!(cond))                                                                                   \
                return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, prefix "." name "[%d]: expected " range   \
                              ", got %g", i_, v_);                                                         \
        }                                                                                                  \
    } while (0)

#define ONE(prefix, name, value, cond, range)                                                              \
    do {                                                                                                   \
        const double v_ = (value);                                                                         \
        if (!(cond))                                                                                       \
            return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, prefix "." name ": expected " range ", got %g", \
                          v_);                                                                             \
    } while (0)

int pycoop_controller_params_check(const pycoop_controller_params *p, char *message, size_t size)
{
    const pycoop_model *m;
    int n, nj, nf, nt, np, i;
    char why[256];
    if (!p) return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "controller params: null pointer");
    m = p->model;
    if (pycoop_model_check_message(m, why, sizeof why))
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "controller.%s", why);
    if (!m->n_path && m->n_pose != 3) /* no path kernel: the runtime's reference is the planar ellipse */
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "controller.model: n_pose %d and no path kernel; the "
                      "runtime's own reference (the planar ellipse) needs 3", m->n_pose);
    if (!p->kin) return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "controller.kin: null pointer");
    if (!p->theta0) return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "controller.theta0: null pointer");
    if (!p->adaptation_gain)
        return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "controller.adaptation_gain: null pointer");
    n = m->n_coordinates, nj = m->n_joints, nf = m->n_force, nt = m->n_task, np = m->n_theta;
    FINITE_ARRAY("controller", "kin", p->kin, m->n_kin);
    KIN_AS_FOLDED("controller", p->kin);
    KIN_GRASPS_UNIT("controller", p->kin);
    KIN_ROTATIONS("controller", p->kin);
    FINITE_ARRAY("controller", "theta0", p->theta0, np);
    THETA_MASSES("controller", "theta0", p->theta0);
    FINITE_ARRAY("controller", "adaptation_gain", p->adaptation_gain, np);
    FINITE_ARRAY("controller", "lambda_p", p->lambda_p, n);
    FINITE("controller", "gamma", p->gamma);
    FINITE_ARRAY("controller", "kp", p->kp, nf);
    FINITE_ARRAY("controller", "ki", p->ki, nf);
    FINITE("controller", "boundary_layer", p->boundary_layer);
    FINITE_ARRAY("controller", "arm_disturbance_bound", p->arm_disturbance_bound, nj);
    FINITE_ARRAY("controller", "object_disturbance_bound", p->object_disturbance_bound, nt);
    FINITE("controller", "period", p->period);
    FINITE_ARRAY("controller", "reference.center", p->reference.center, 2);
    FINITE("controller", "reference.radius", p->reference.radius);
    FINITE("controller", "reference.period", p->reference.period);
    FINITE("controller", "reference.orientation", p->reference.orientation);
    FINITE("controller", "reference.orientation_amplitude", p->reference.orientation_amplitude);
    FINITE_ARRAY("controller", "reference.force_offset", p->reference.force_offset, nf);
    FINITE_ARRAY("controller", "reference.force_amplitude", p->reference.force_amplitude, nf);
    FINITE_ARRAY("controller", "reference.path", p->reference.path, m->n_path);
    FINITE("controller", "reference.force_period", p->reference.force_period);
    FINITE("controller", "max_speed", p->max_speed);
    FINITE("controller", "max_force", p->max_force);
    FINITE_ARRAY("controller", "max_torque", p->max_torque, nj);

    ONE("controller", "period", p->period, v_ >= PYCOOP_MIN_PERIOD && v_ <= PYCOOP_MAX_PERIOD,
        "a period in [1e-07, 10] s");
    if (p->delay_periods < 0 || p->delay_periods > PYCOOP_MAX_DELAY)
        return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "controller.delay_periods: expected 0 to %d periods, "
                      "got %d", PYCOOP_MAX_DELAY, p->delay_periods);
    if (p->adaptation_sign != 1 && p->adaptation_sign != -1)
        return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "controller.adaptation_sign: expected +1 or -1, got %d",
                      p->adaptation_sign);
    ONE("controller", "gamma", p->gamma, v_ >= 0, ">= 0");
    EACH("controller", "adaptation_gain", p->adaptation_gain, np, v_ >= 0, ">= 0");
    EACH("controller", "lambda_p", p->lambda_p, n, v_ > 0, "> 0");
    EACH("controller", "kp", p->kp, nf, v_ >= 0, ">= 0");
    EACH("controller", "ki", p->ki, nf, v_ >= 0, ">= 0");
    EACH("controller", "arm_disturbance_bound", p->arm_disturbance_bound, nj, v_ >= 0, ">= 0");
    EACH("controller", "object_disturbance_bound", p->object_disturbance_bound, nt, v_ >= 0, ">= 0");
    ONE("controller", "reference.period", p->reference.period, v_ > 0, "> 0");
    ONE("controller", "reference.force_period", p->reference.force_period, v_ > 0, "> 0");
    if (m->n_path == PYCOOP_PATH_SIZE) {
        ONE("controller", "reference.path[6] (radius)", p->reference.path[PYCOOP_PATH_RADIUS], v_ >= 0, ">= 0 m");
        ONE("controller", "reference.path[8] (period)", p->reference.path[PYCOOP_PATH_PERIOD], v_ > 0, "> 0 s");
        for (i = 0; i < 3; ++i) {
            const double k = p->reference.path[PYCOOP_PATH_HARMONIC + i];
            if (!(k > 0))
                return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "controller.reference.path[%d] (harmonic_%c): "
                              "expected > 0, got %g", PYCOOP_PATH_HARMONIC + i, "xyz"[i], k);
        }
    }
    ONE("controller", "max_speed", p->max_speed, v_ > 0, "> 0");
    ONE("controller", "max_force", p->max_force, v_ > 0, "> 0");
    EACH("controller", "max_torque", p->max_torque, nj, v_ > 0, "> 0");
    FINITE_ARRAY("controller", "max_position", p->max_position, nj);
    FINITE("controller", "max_closure", p->max_closure);
    FINITE_ARRAY("controller", "q_start", p->q_start, n);
    EACH("controller", "max_position", p->max_position, nj, v_ > 0, "> 0");
    ONE("controller", "max_closure", p->max_closure, v_ > 0, "> 0");
    return ok(message, size);
}

int pycoop_plant_params_check(const pycoop_plant_params *p, char *message, size_t size)
{
    const pycoop_model *m;
    int n, nt;
    char why[256];
    if (!p) return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "plant params: null pointer");
    m = p->model;
    if (pycoop_model_check_message(m, why, sizeof why))
        return pycoop_report(message, size, PYCOOP_ERR_MODEL, "plant.%s", why);
    if (!p->kin) return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "plant.kin: null pointer");
    if (!p->theta) return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "plant.theta: null pointer");
    n = m->n_joints, nt = m->n_task;
    FINITE_ARRAY("plant", "kin", p->kin, m->n_kin);
    KIN_AS_FOLDED("plant", p->kin);
    KIN_GRASPS_UNIT("plant", p->kin);
    KIN_ROTATIONS("plant", p->kin);
    FINITE_ARRAY("plant", "theta", p->theta, m->n_theta);
    THETA_MASSES("plant", "theta", p->theta);
    FINITE_ARRAY("plant", "disturbance.arm_offset", p->disturbance.arm_offset, n);
    FINITE_ARRAY("plant", "disturbance.arm_amplitude", p->disturbance.arm_amplitude, n);
    FINITE_ARRAY("plant", "disturbance.object_offset", p->disturbance.object_offset, nt);
    FINITE_ARRAY("plant", "disturbance.object_amplitude", p->disturbance.object_amplitude, nt);
    FINITE("plant", "disturbance.period", p->disturbance.period);
    FINITE("plant", "max_speed", p->max_speed);
    FINITE("plant", "max_force", p->max_force);
    ONE("plant", "disturbance.period", p->disturbance.period, v_ > 0, "> 0");
    if (p->substeps < 1 || p->substeps > PYCOOP_MAX_SUBSTEPS)
        return pycoop_report(message, size, PYCOOP_ERR_ARGUMENT, "plant.substeps: expected 1 to %d RK4 steps per period, "
                      "got %d", PYCOOP_MAX_SUBSTEPS, p->substeps);
    ONE("plant", "max_speed", p->max_speed, v_ > 0, "> 0");
    ONE("plant", "max_force", p->max_force, v_ > 0, "> 0");
    return ok(message, size);
}
