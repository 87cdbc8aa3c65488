/* The ABI described by the library itself: every public struct field by field and the header's
 * constants, expanded from the header's lists (PYCOOP_<STRUCT>_FIELDS, PYCOOP_CONSTANTS), so
 * that bindings build their mirrors from what this library was compiled with. */
#include <stddef.h>

#include "pycoop.h"

/* STRUCT names the struct whose field list is being expanded */
#define ROW(f, t, n1, n2) {STRING(STRUCT), #f, (long)offsetof(STRUCT, f), (long)sizeof(((STRUCT *)0)->f), #t, {n1, n2}},
#define STRING(x) STRING_(x)
#define STRING_(x) #x
#define HEAD {STRING(STRUCT), "", 0, (long)sizeof(STRUCT), "", {0, 0}},
#define S(t, f) ROW(f, t, 0, 0)
#define A(t, f, n) ROW(f, t, n, 0)
#define M(t, f, n1, n2) ROW(f, t, n1, n2)

/* each struct after the structs it contains */
static const pycoop_field_layout LAYOUT[] = {
#define STRUCT pycoop_kernel
    HEAD PYCOOP_KERNEL_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_model
    HEAD PYCOOP_MODEL_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_status_info
    HEAD PYCOOP_STATUS_INFO_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_field_layout
    HEAD PYCOOP_FIELD_LAYOUT_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_constant
    HEAD PYCOOP_CONSTANT_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_reference
    HEAD PYCOOP_REFERENCE_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_disturbance
    HEAD PYCOOP_DISTURBANCE_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_controller_params
    HEAD PYCOOP_CONTROLLER_PARAMS_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_controller
    HEAD PYCOOP_CONTROLLER_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_plant_params
    HEAD PYCOOP_PLANT_PARAMS_FIELDS(S, A, M)
#undef STRUCT
#define STRUCT pycoop_trace
    HEAD PYCOOP_TRACE_FIELDS(S, A, M)
#undef STRUCT
};

#define INTEGER(name) {#name, (double)PYCOOP_##name, 1},
#define REAL(name) {#name, PYCOOP_##name, 0},
static const pycoop_constant CONSTANTS[] = {PYCOOP_CONSTANTS(INTEGER, REAL)};

const pycoop_field_layout *pycoop_layout(int *count)
{
    if (count) *count = (int)(sizeof LAYOUT / sizeof LAYOUT[0]);
    return LAYOUT;
}

const pycoop_constant *pycoop_constants(int *count)
{
    if (count) *count = (int)(sizeof CONSTANTS / sizeof CONSTANTS[0]);
    return CONSTANTS;
}
