/* fuzz.h — what every fuzz target shares: the libFuzzer entry point, a check that aborts
 * (so the fuzzer and the corpus replay both report it), scratch files, and the invariants a
 * successfully parsed rsv_settings must hold. */
#ifndef RSV_FUZZ_H
#define RSV_FUZZ_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "rsv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_CHECK(cond)                                                             \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: FUZZ_CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            abort();                                                                 \
        }                                                                            \
    } while (0)

/* Writes data to a per-process scratch file ending in `suffix` (in /dev/shm when it exists)
 * and returns its path (static storage). */
static inline const char *fuzz_scratch_file(const uint8_t *data, size_t size, const char *suffix)
{
    static char path[128];
    const char *dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    snprintf(path, sizeof path, "%s/rsv-fuzz-%ld%s", dir, (long)getpid(), suffix);
    FILE *f = fopen(path, "wb");
    FUZZ_CHECK(f != NULL);
    FUZZ_CHECK(fwrite(data, 1, size, f) == size || size == 0);
    FUZZ_CHECK(fclose(f) == 0);
    return path;
}

static inline int fuzz_in(double v, double lo, double hi) { return v >= lo && v <= hi; }

/* What the config and flag parsers promise about the settings they accept. */
static inline void fuzz_check_settings(const rsv_settings *s)
{
    const rsv_render_params *r = &s->render;
    const rsv_field_params *f = &s->field;
    FUZZ_CHECK(r->width >= 1 && r->width <= 16384 && r->height >= 1 && r->height <= 16384);
    FUZZ_CHECK(r->fov_deg > 0 && r->fov_deg < 180);
    FUZZ_CHECK(isfinite(r->step) && r->step >= 0);
    FUZZ_CHECK(r->opacity_threshold > 0 && r->opacity_threshold <= 1);
    FUZZ_CHECK(isfinite(r->step_factor) && r->step_factor >= 1);
    FUZZ_CHECK(isfinite(r->step_limit) && r->step_limit >= 1);
    for (int k = 0; k < 3; k++) {
        FUZZ_CHECK(fuzz_in(r->background[k], 0, 1));
        FUZZ_CHECK(isfinite(r->eye[k]) && isfinite(r->forward[k]));
        FUZZ_CHECK(isfinite(s->grid_base[k]));
    }
    FUZZ_CHECK(r->threads >= 0 && f->threads >= 0);
    FUZZ_CHECK(isfinite(f->radius) && f->radius >= 0);
    FUZZ_CHECK(isfinite(f->power) && f->power > 0);
    FUZZ_CHECK(isfinite(f->variogram_radius) && f->variogram_radius >= 0);
    FUZZ_CHECK(f->kriging_max >= 1);
    for (int k = 0; k < 9; k++)
        FUZZ_CHECK(isfinite(f->aniso[k]));
    FUZZ_CHECK(!isnan(s->load.threshold));
    FUZZ_CHECK(s->load.batch_size >= 1);
    FUZZ_CHECK(isfinite(s->median_radius) && s->median_radius >= 0);
    FUZZ_CHECK(isfinite(s->median_sigma) && s->median_sigma >= 0);
    FUZZ_CHECK(isfinite(s->grid_spacing) && s->grid_spacing >= 0);
    FUZZ_CHECK(s->color_bands >= 0);
}

#endif
