/* The experiment's signals: the desired object trajectory and internal force, the
 * disturbances. The ellipse x²/2 + y² = r² is traced as x = cx − √2 r cos(ωt),
 * y = cy + r sin(ωt), ω = 2π/period: the paper's period on the ellipse it names (docs/
 * corrections.md, item 9). This is the planar experiment (object pose x, y, φ). */
#include <math.h>

#include "internal.h"

static const double TWO_PI = 6.283185307179586476925;

void pycoop_reference_eval(const pycoop_reference *r, int n_force, double t, double *pose, double *dpose,
                           double *ddpose, double *fd)
{
    const double w = TWO_PI / r->period, c = cos(w * t), s = sin(w * t);
    const double a = sqrt(2.0) * r->radius, b = r->radius, e = r->orientation_amplitude;
    const double wf = TWO_PI / r->force_period, sf = sin(wf * t);
    int i;
    pose[0] = r->center[0] - a * c;
    pose[1] = r->center[1] + b * s;
    pose[2] = r->orientation + e * s;
    dpose[0] = a * w * s;
    dpose[1] = b * w * c;
    dpose[2] = e * w * c;
    ddpose[0] = a * w * w * c;
    ddpose[1] = -b * w * w * s;
    ddpose[2] = -e * w * w * s;
    for (i = 0; i < n_force; ++i) fd[i] = r->force_offset[i] + r->force_amplitude[i] * sf;
}

/* 1 if offset + amplitude·s is offset, bit for bit, for every finite s: amplitude ±0 makes the
 * product ±0, and offset + ±0 is offset unless offset is −0 (−0 + +0 is +0). */
static int constant_channel(double offset, double amplitude)
{
    return amplitude == 0.0 && !(offset == 0.0 && signbit(offset));
}

void pycoop_disturbance_eval(const pycoop_disturbance *d, int n_joints, int n_task, double t, double *d_t,
                             double *d_o)
{
    const double phase = TWO_PI / d->period * t;
    double s;
    int i, constant = isfinite(phase);   /* then s = sin(phase) is finite */
    for (i = 0; i < n_joints && constant; ++i) constant = constant_channel(d->arm_offset[i], d->arm_amplitude[i]);
    for (i = 0; i < n_task && constant; ++i) constant = constant_channel(d->object_offset[i], d->object_amplitude[i]);
    if (constant) {   /* no disturbance, or constant ones (a scenario without [disturbance]): no sin */
        for (i = 0; i < n_joints; ++i) d_t[i] = d->arm_offset[i];
        for (i = 0; i < n_task; ++i) d_o[i] = d->object_offset[i];
        return;
    }
    s = sin(phase);
    for (i = 0; i < n_joints; ++i) d_t[i] = d->arm_offset[i] + d->arm_amplitude[i] * s;
    for (i = 0; i < n_task; ++i) d_o[i] = d->object_offset[i] + d->object_amplitude[i] * s;
}

int pycoop_reference_at(const pycoop_reference *r, int n_force, double t, double *pose, double *dpose,
                        double *ddpose, double *fd)
{
    double buf[3][3], forces[PYCOOP_MAX_FORCE];
    int i;
    if (!r || n_force < 1 || n_force > PYCOOP_MAX_FORCE) return PYCOOP_ERR_ARGUMENT;
    if (!isfinite(t) || !(r->period > 0) || !(r->force_period > 0)) return PYCOOP_ERR_ARGUMENT;
    pycoop_reference_eval(r, n_force, t, buf[0], buf[1], buf[2], forces);
    for (i = 0; i < 3; ++i) {
        if (pose) pose[i] = buf[0][i];
        if (dpose) dpose[i] = buf[1][i];
        if (ddpose) ddpose[i] = buf[2][i];
    }
    for (i = 0; fd && i < n_force; ++i) fd[i] = forces[i];
    return PYCOOP_OK;
}

int pycoop_wrap_angles(double *x, long n)
{
    long i;
    if (!x || n < 0) return PYCOOP_ERR_ARGUMENT;
    for (i = 0; i < n; ++i) x[i] = pycoop_wrap(x[i]);
    return PYCOOP_OK;
}
