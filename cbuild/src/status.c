/* Version and the status table of libpycoop, expanded from the header's list (PYCOOP_STATUSES). */
#include <stddef.h>

#include "pycoop.h"

#define ROW(name, code, message) {PYCOOP_##name, "PYCOOP_" #name, message},
static const pycoop_status_info STATUSES[] = {PYCOOP_STATUSES(ROW)};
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
