/* Version and status strings of libpycoop. */
#include "pycoop.h"

const char *pycoop_version(void) { return PYCOOP_VERSION; }

const char *pycoop_status_message(int status)
{
    switch (status) {
    case PYCOOP_OK: return "ok";
    case PYCOOP_ERR_ARGUMENT: return "bad argument (null pointer or size out of range)";
    case PYCOOP_ERR_NONFINITE: return "non-finite input or state";
    case PYCOOP_ERR_SINGULAR: return "singular configuration (Jacobian or closure)";
    case PYCOOP_ERR_BOUND: return "divergence bound exceeded";
    case PYCOOP_ERR_KERNEL: return "generated kernel failed";
    case PYCOOP_ERR_DIMENSION: return "array length differs from the dimension expected";
    default: return "unknown status";
    }
}
