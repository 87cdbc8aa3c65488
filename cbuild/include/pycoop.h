/* pycoop.h — the one stable C header of libpycoop.
 *
 * C users include only this file. It declares the version, the dimensions, the status
 * codes and the hand-written runtime (controller, plant, simulation loop); the generated
 * kernels (CasADi ABI: f(arg, res, iw, w, mem), column-major dense outputs) come from
 * pycoop_model.h, which this header includes.
 */
#ifndef PYCOOP_H
#define PYCOOP_H

#include "pycoop_model.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#  define PYCOOP_EXPORT __declspec(dllexport)
#else
#  define PYCOOP_EXPORT __attribute__((visibility("default")))
#endif

#define PYCOOP_VERSION "0.1.0"
#define PYCOOP_VERSION_MAJOR 0
#define PYCOOP_VERSION_MINOR 1
#define PYCOOP_VERSION_PATCH 0

/* Dimensions (checked against generated/manifest.json by the tests). */
#define PYCOOP_N 3          /* joints per arm = dimension of a planar wrench */
#define PYCOOP_N_KIN 22     /* kinematic parameter vector kin */
#define PYCOOP_N_THETA 20   /* inertial parameter vector Θ */

/* Status codes returned by every runtime function. */
typedef enum {
    PYCOOP_OK = 0,
    PYCOOP_ERR_ARGUMENT = 1,    /* a null pointer or a dimension/size out of range */
    PYCOOP_ERR_NONFINITE = 2,   /* an input or a state is NaN or infinite */
    PYCOOP_ERR_SINGULAR = 3,    /* a Jacobian is singular or the closure has no solution */
    PYCOOP_ERR_BOUND = 4,       /* a divergence bound (speed, force) was exceeded */
    PYCOOP_ERR_KERNEL = 5       /* a generated kernel returned non-zero */
} pycoop_status;

PYCOOP_EXPORT const char *pycoop_version(void);
PYCOOP_EXPORT const char *pycoop_model_hash(void);
PYCOOP_EXPORT const char *pycoop_status_message(int status);

#ifdef __cplusplus
}
#endif

#endif /* PYCOOP_H */
