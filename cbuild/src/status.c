/* Version and the status table of libpycoop (the one source of codes, names and messages). */
#include <stddef.h>

#include "pycoop.h"

static const pycoop_status_info STATUSES[] = {
    {PYCOOP_OK, "PYCOOP_OK", "ok"},
    {PYCOOP_ERR_ARGUMENT, "PYCOOP_ERR_ARGUMENT", "bad argument (null pointer or value out of range)"},
    {PYCOOP_ERR_NONFINITE, "PYCOOP_ERR_NONFINITE", "non-finite input or state"},
    {PYCOOP_ERR_SINGULAR, "PYCOOP_ERR_SINGULAR", "singular configuration (Jacobian or closure)"},
    {PYCOOP_ERR_BOUND, "PYCOOP_ERR_BOUND", "divergence bound exceeded"},
    {PYCOOP_ERR_KERNEL, "PYCOOP_ERR_KERNEL", "generated kernel failed"},
    {PYCOOP_ERR_DIMENSION, "PYCOOP_ERR_DIMENSION", "array length differs from the dimension expected"},
    {PYCOOP_ERR_MODEL, "PYCOOP_ERR_MODEL", "model table missing, of another ABI version, or inconsistent"},
    {PYCOOP_ERR_OVERFLOW, "PYCOOP_ERR_OVERFLOW", "numerical overflow: a result is not finite although the inputs are"},
    {PYCOOP_ERR_MEASUREMENT, "PYCOOP_ERR_MEASUREMENT",
     "implausible measurement (|q|, |dq| or |f| beyond the controller's max_position, max_speed or max_force, "
     "arm b beyond max_closure off the closure, or a time not after the last step's by at most "
     "PYCOOP_MAX_TICK_GAP periods)"},
    {PYCOOP_ERR_NO_CONVERGENCE, "PYCOOP_ERR_NO_CONVERGENCE",
     "Newton on the closure or the inverse kinematics did not converge (or, at the first step, not near q_start)"},
    {PYCOOP_ERR_BRANCH, "PYCOOP_ERR_BRANCH",
     "the closure jumped from its warm start to another branch of arm b's inverse kinematics"},
    {PYCOOP_ERR_HALF_TURN, "PYCOOP_ERR_HALF_TURN",
     "a tip is turned by 180° from its target (arm b's from its grasp: another root of the closure; "
     "arm a's from its desired pose: another root of the inverse kinematics)"},
};
#define N_STATUSES ((int)(sizeof STATUSES / sizeof STATUSES[0]))

const char *pycoop_version(void) { return PYCOOP_VERSION; }

const pycoop_status_info *pycoop_statuses(int *count)
{
    if (count) *count = N_STATUSES;
    return STATUSES;
}

const char *pycoop_status_message(int status)
{
    int i;
    for (i = 0; i < N_STATUSES; ++i)
        if (STATUSES[i].code == status) return STATUSES[i].message;
    return "unknown status";
}
