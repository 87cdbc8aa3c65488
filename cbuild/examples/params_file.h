/* params_file.h — read a pycoop parameter file (written by `pycoop export-params`).
 *
 * Format (plain text, UTF-8/ASCII, one field per line):
 *
 *     # comment            lines starting with '#' and blank lines are ignored
 *     NAME V1 V2 ...       a field name, then its values separated by blanks
 *
 * NAME is the path of a field of pycoop.h's structs: `controller.FIELD` for
 * pycoop_controller_params (nested: `controller.reference.FIELD`), `plant.FIELD` for
 * pycoop_plant_params (nested: `plant.disturbance.FIELD`), and `x0` for the initial state
 * (q then q̇ of arm a, 6 numbers). Every field must appear exactly once, with exactly as
 * many values as the field has elements (kin 22, theta/theta0/adaptation_gain 20, the
 * per-channel arrays 3, reference.center 2, scalars 1), in any order; an unknown name, a
 * repeat, a missing field or a wrong count is an error. Reals are read with strtod (write
 * them with 17 significant digits to round-trip exactly); delay_periods, adaptation_sign
 * and substeps are decimal integers. The writer emits the fields in pycoop.h's order:
 *
 *     controller.kin  controller.theta0  controller.adaptation_gain  controller.lambda_p
 *     controller.gamma  controller.kp  controller.ki  controller.boundary_layer
 *     controller.arm_disturbance_bound  controller.object_disturbance_bound
 *     controller.period  controller.delay_periods  controller.adaptation_sign
 *     controller.reference.{center radius period orientation orientation_amplitude
 *                           force_offset force_amplitude force_period}
 *     plant.kin  plant.theta
 *     plant.disturbance.{arm_offset arm_amplitude object_offset object_amplitude period}
 *     plant.substeps  plant.max_speed  plant.max_force
 *     x0
 *
 * Lines are at most PYCOOP_PARAMS_LINE_MAX - 1 characters. The reader allocates nothing
 * beyond the stdio FILE; it does not check the values (pycoop_controller_init does).
 */
#ifndef PYCOOP_PARAMS_FILE_H
#define PYCOOP_PARAMS_FILE_H

#include <stddef.h>

#include <pycoop.h>

#define PYCOOP_PARAMS_LINE_MAX 4096

typedef struct {
    pycoop_controller_params controller;
    pycoop_plant_params plant;
    double x0[2 * PYCOOP_N]; /* q (n) then q̇ (n) of arm a */
} pycoop_params_file;

/* Read `path` into *out. Returns 0 on success; otherwise -1 with a one-line message
 * ("file:line: what") in err (errlen bytes, may be 0). */
int pycoop_params_read(const char *path, pycoop_params_file *out, char *err, size_t errlen);

#endif
