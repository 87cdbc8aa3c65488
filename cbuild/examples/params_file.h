/* params_file.h — read a pycoop parameter file (written by `pycoop export-params`).
 *
 * Format (plain text, UTF-8/ASCII, one field per line):
 *
 *     # comment            lines starting with '#' and blank lines are ignored
 *     NAME V1 V2 ...       a field name, then its values separated by blanks
 *
 * NAME is the path of a field of pycoop.h's structs: `controller.FIELD` for
 * pycoop_controller_params (nested: `controller.reference.FIELD`), `plant.FIELD` for
 * pycoop_plant_params (nested: `plant.disturbance.FIELD`), `model` (the model's name and hash,
 * checked against the model the program links), `library` (the size in bytes and SHA-256 of the
 * model library the file was written for, which a program checks before it loads that library:
 * pycoop_params_library), `x0` for the initial state (the independent coordinates q then
 * their rates q̇, 2 n_coordinates numbers) and `qc0` for the carried coordinates at the start
 * (n_carried). Every field must appear exactly once, with exactly as many values as the
 * field has elements — the model-sized arrays kin (model->n_kin) and theta/theta0/
 * adaptation_gain (model->n_theta); the fixed arrays of pycoop.h whole, at their capacity
 * (PYCOOP_MAX_COORDINATES per coordinate, PYCOOP_MAX_JOINTS per joint, PYCOOP_MAX_FORCE per
 * force channel, PYCOOP_MAX_TASK per object wrench entry, of which the model uses the first
 * n_coordinates, n_joints, n_force or n_task; reference.center 2; reference.path
 * PYCOOP_MAX_PATH); scalars 1 — in any order; an unknown name, a repeat, a missing field or a wrong count is
 * an error. Reals are read with strtod (write them with 17 significant digits to round-trip
 * exactly); delay_periods, adaptation_sign and substeps are decimal integers. The writer emits
 * the fields in pycoop.h's order:
 *
 *     model NAME HASH PREFIX
 *     library BYTES SHA256
 *     controller.kin  controller.theta0  controller.adaptation_gain  controller.lambda_p
 *     controller.gamma  controller.kp  controller.ki  controller.boundary_layer
 *     controller.arm_disturbance_bound  controller.object_disturbance_bound
 *     controller.period  controller.delay_periods  controller.adaptation_sign
 *     controller.reference.{center radius period orientation orientation_amplitude
 *                           force_offset force_amplitude force_period path}
 *     controller.max_speed  controller.max_force  controller.max_torque (PYCOOP_MAX_JOINTS)
 *     controller.max_position (PYCOOP_MAX_JOINTS)  controller.max_closure  controller.q_start
 *     plant.kin  plant.theta
 *     plant.disturbance.{arm_offset arm_amplitude object_offset object_amplitude period}
 *     plant.substeps  plant.max_speed  plant.max_force
 *     x0  qc0
 *
 * Lines are at most PYCOOP_PARAMS_LINE_MAX - 1 characters (without the newline); a NUL byte is
 * an error. The reader allocates the
 * model-sized arrays (pycoop_params_free releases them); it does not check the values
 * (pycoop_controller_init does).
 */
#ifndef PYCOOP_PARAMS_FILE_H
#define PYCOOP_PARAMS_FILE_H

#include <stddef.h>

#include <pycoop.h>

#define PYCOOP_PARAMS_LINE_MAX 4096

typedef struct {
    pycoop_controller_params controller; /* .model and .plant.model are the model read for */
    pycoop_plant_params plant;
    double x0[2 * PYCOOP_MAX_COORDINATES]; /* q (n_coordinates) then q̇ (n_coordinates) */
    double qc0[PYCOOP_MAX_CARRIED];        /* the carried coordinates at the start (an iterative
                                            * model's warm start) */
    double *storage;                     /* the model-sized arrays, one allocation */
} pycoop_params_file;

/* Read `path`, written for `model`, into *out. Returns 0 on success; otherwise -1 with a
 * one-line message ("file:line: what") in err (errlen bytes, may be 0). */
int pycoop_params_read(const char *path, const pycoop_model *model, pycoop_params_file *out, char *err,
                       size_t errlen);
/* The symbol prefix of the model a file was written for (its `model NAME HASH PREFIX` line),
 * so that a program can find `<prefix>model` in a model library before reading the rest. */
int pycoop_params_model(const char *path, char *prefix, size_t size, char *err, size_t errlen);
/* The size (bytes) and SHA-256 (64 lower-case hex digits) of the model library a file was written
 * for (its `library BYTES SHA256` line): check them before loading the library. */
int pycoop_params_library(const char *path, long *bytes, char sha256[65], char *err, size_t errlen);
/* Release what pycoop_params_read allocated (safe on a zeroed or already freed struct). */
void pycoop_params_free(pycoop_params_file *pf);

#endif
