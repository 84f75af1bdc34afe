/* handlers_lattice.c — the reciprocal lattice the viewer speaks in: its JSON (UB, and the
 * maps between h, k, l and Q, from the library's one conversion) and POST /api/lattice,
 * which turns a UB or a cell (with an orientation) into it. */
#include <stdio.h>

#include "handlers.h"

cJSON *rsv__lattice_json(const rsv_server *s, const double ub[9])
{
    double m[9], minv[9];
    for (int j = 0; j < 3; j++) { /* column j: the image of the unit vector j */
        const double e[3] = {j == 0, j == 1, j == 2};
        double q[3], h[3];
        rsv_hkl_to_q(ub, e, q);
        rsv_q_to_hkl(ub, e, h);
        for (int i = 0; i < 3; i++) {
            m[3 * i + j] = q[i];
            minv[3 * i + j] = h[i];
        }
    }
    cJSON *o = cJSON_CreateObject();
    cJSON_AddItemToObject(o, "ub", cJSON_CreateDoubleArray(ub, 9));
    cJSON_AddItemToObject(o, "m", cJSON_CreateDoubleArray(m, 9));
    cJSON_AddItemToObject(o, "minv", cJSON_CreateDoubleArray(minv, 9));
    double lo[3], hi[3];
    rsv_dataset_hkl_bounds(s->dataset, ub, lo, hi);
    cJSON_AddItemToObject(o, "lo", cJSON_CreateDoubleArray(lo, 3));
    cJSON_AddItemToObject(o, "hi", cJSON_CreateDoubleArray(hi, 3));
    return o;
}

/* POST /api/lattice: {"ub": [9]} or {"cell": [a, b, c, alpha, beta, gamma], "orientation":
 * [9] (optional)} -> the lattice's JSON; 400 naming what is wrong. */
void rsv__handle_lattice(rsv_server *s, const rsv__request *q, rsv_http_response *r)
{
    cJSON *j = rsv__parse_body(q, r);
    if (!j)
        return;
    char msg[400] = "", why[200];
    double ub[9], cell[6], u[9];
    int have_ub = 0;
    const int has_cell = cJSON_GetObjectItemCaseSensitive(j, "cell") != NULL;
    const int has_u = cJSON_GetObjectItemCaseSensitive(j, "orientation") != NULL;
    int bad = rsv__get_lattice(j, &have_ub, ub, msg, sizeof msg);
    if (!bad && have_ub == has_cell) {
        snprintf(msg, sizeof msg,
                 "give one of 'ub' (9 numbers) or 'cell' (a, b, c, alpha, beta, "
                 "gamma)");
        bad = 1;
    }
    if (!bad && have_ub && has_u) {
        snprintf(msg, sizeof msg, "'orientation' goes with 'cell' (a 'ub' holds its own)");
        bad = 1;
    }
    if (!bad && has_cell)
        bad = rsv__get_vec(j, "cell", 6, 1, cell, msg, sizeof msg) ||
              rsv__get_vec(j, "orientation", 9, 0, u, msg, sizeof msg);
    if (!bad && has_cell && rsv_ub_from_cell(cell, has_u ? u : NULL, ub, why, sizeof why)) {
        snprintf(msg, sizeof msg, "%s", why);
        bad = 1;
    }
    cJSON_Delete(j);
    if (bad)
        rsv__respond_error(r, 400, "%s", msg);
    else
        rsv__respond_json(r, 200, rsv__lattice_json(s, ub));
}
