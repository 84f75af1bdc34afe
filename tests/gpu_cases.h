/* gpu_cases.h — the settings a GPU test compares with the CPU (interpolation, index, mode,
 * skipping), and the field of one over the test data set: test_gpu_scene and test_gpu_mock. */
#ifndef RSV_TEST_GPU_CASES_H
#define RSV_TEST_GPU_CASES_H

#include <string.h>

#include "check.h"
#include "rsv.h"

typedef struct scene_case {
    const char *name;
    rsv_interp_method method;
    rsv_index_kind index;
    int leaf_mode;
    double power;
    int aniso;
    rsv_render_mode mode;
    rsv_skip_method skip;
    int transparent;
    int kriging_max;
} scene_case;

/* IDW1 on the grid, DVR with exact skipping: the plain case. */
static inline scene_case idw_case(const char *name)
{
    const scene_case c = {name, RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 1, 0, RSV_MODE_DVR, RSV_SKIP_EXACT, 0, 16};
    return c;
}

static inline rsv_field *build_field(rsv_dataset *ds, const scene_case *c)
{
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.0072;
    fp.method = c->method;
    fp.index = c->index;
    fp.leaf_mode = c->leaf_mode;
    fp.power = c->power;
    fp.kriging_max = c->kriging_max;
    if (c->aniso) { /* stretched across the layers, with a shear */
        const double a[9] = {1, 0.2, 0, 0.2, 0.6, 0.1, 0, 0.1, 2.5};
        memcpy(fp.aniso, a, sizeof a);
    }
    rsv_field *f = rsv_field_create();
    CHECK_MSG(rsv_field_build(f, ds, &fp) == RSV_OK, "%s: %s", c->name, rsv_field_error(f));
    return f;
}

#endif
