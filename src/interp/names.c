/* names.c — the names of the interpolations (rsv_interp_format, rsv_interp_parse): the one
 * vocabulary of --interp, the view JSON and the viewer's API. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rsv.h"

#define POWER_MIN 1e-6
#define POWER_MAX 64.0

int rsv_interp_format(const rsv_field_params *p, char *name, size_t size)
{
    if (p->method == RSV_INTERP_KRIGING)
        return snprintf(name, size, "kriging");
    if (p->power == 1 || p->power == 2)
        return snprintf(name, size, "idw%g", p->power);
    return snprintf(name, size, "idw:%.17g", p->power);
}

rsv_status rsv_interp_parse(rsv_field_params *p, const char *name, char *error, size_t size)
{
    if (strcmp(name, "idw1") == 0 || strcmp(name, "idw") == 0 || strcmp(name, "idw2") == 0) {
        p->method = RSV_INTERP_IDW;
        p->power = name[3] == '2' ? 2 : 1;
        return RSV_OK;
    }
    if (strcmp(name, "kriging") == 0) {
        p->method = RSV_INTERP_KRIGING;
        return RSV_OK;
    }
    if (strncmp(name, "idw:", 4) == 0) {
        char *end;
        const double u = strtod(name + 4, &end);
        if (end != name + 4 && *end == '\0' && u >= POWER_MIN && u <= POWER_MAX) {
            p->method = RSV_INTERP_IDW;
            p->power = u;
            return RSV_OK;
        }
        if (error && size)
            snprintf(error, size, "'%.64s': idw:U needs a power U from %g to %g", name, POWER_MIN,
                     POWER_MAX);
        return RSV_ERR_ARGUMENT;
    }
    if (error && size)
        snprintf(error, size, "'%.64s' is not idw1, idw2, idw:U or kriging", name);
    return RSV_ERR_ARGUMENT;
}
