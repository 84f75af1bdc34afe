/* film_data.h — the small simulated data set of the C tests (the film-small preset's first
 * frames, appended above a threshold, each frame `copies` times: duplicate positions), and
 * the largest difference and the PSNR of two images. */
#ifndef RSV_TEST_FILM_DATA_H
#define RSV_TEST_FILM_DATA_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "rsv.h"

static rsv_dataset *film_data(int frames, double threshold, int copies)
{
    rsv_sim_params p;
    rsv_sim_params_init(&p, "film-small");
    p.frames = frames;
    rsv_simulator *sim = rsv_simulator_create(&p, NULL, 0);
    size_t per = rsv_simulator_frame_samples(sim);
    double *q = malloc(3 * per * sizeof *q), *in = malloc(per * sizeof *in);
    float *fi = malloc(per * sizeof *fi);
    rsv_load_options lo;
    rsv_load_options_init(&lo);
    lo.threshold = threshold;
    rsv_dataset *ds = rsv_dataset_create(&lo);
    for (int f = 0; f < p.frames; f++) {
        rsv_simulator_frame(sim, f, q, q + per, q + 2 * per, fi);
        for (size_t i = 0; i < per; i++)
            in[i] = fi[i];
        for (int c = 0; c < copies; c++)
            rsv_dataset_append(ds, per, q, q + per, q + 2 * per, in, NULL);
    }
    free(q);
    free(in);
    free(fi);
    rsv_simulator_free(sim);
    return ds;
}

/* The largest difference of two byte arrays (images: any channel). */
static inline int max_diff(const uint8_t *a, const uint8_t *b, size_t n)
{
    int worst = 0;
    for (size_t i = 0; i < n; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        worst = d > worst ? d : worst;
    }
    return worst;
}

/* The peak signal-to-noise ratio of two byte arrays, in dB (INFINITY when equal). */
static inline double psnr(const uint8_t *a, const uint8_t *b, size_t n)
{
    double se = 0;
    for (size_t i = 0; i < n; i++)
        se += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
    return se == 0 ? INFINITY : 10 * log10(255.0 * 255.0 / (se / (double)n));
}

#endif
