/* simulator.c — detector geometry, the omega scan and counting statistics. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "random.h"
#include "rsv.h"
#include "sim.h"

#define DEG (M_PI / 180.0)

int rsv__sim_in_gap(int col, int row)
{
    return col % (RSV__PILATUS_MODULE_COLS + RSV__PILATUS_GAP_COLS) >= RSV__PILATUS_MODULE_COLS ||
           row % (RSV__PILATUS_MODULE_ROWS + RSV__PILATUS_GAP_ROWS) >= RSV__PILATUS_MODULE_ROWS;
}

void rsv__sim_pixel_direction(const rsv_sim_params *p, int col, int row, double d[3])
{
    const double tth = p->two_theta_deg * DEG;
    const double arm[3] = {cos(tth), 0, sin(tth)};    /* sample -> detector centre */
    const double e_col[3] = {-sin(tth), 0, cos(tth)}; /* increasing two-theta */
    const double e_row[3] = {0, 1, 0};
    const double u = (col - p->centre_col) * p->pixel_mm, v = (row - p->centre_row) * p->pixel_mm;
    double n = 0;
    for (int a = 0; a < 3; a++) {
        d[a] = p->distance_mm * arm[a] + u * e_col[a] + v * e_row[a];
        n += d[a] * d[a];
    }
    n = sqrt(n);
    for (int a = 0; a < 3; a++)
        d[a] /= n;
}

void rsv__sim_to_sample(double omega, const double lab[3], double out[3])
{
    const double c = cos(omega), s = sin(omega);
    out[0] = c * lab[0] + s * lab[2];
    out[1] = lab[1];
    out[2] = -s * lab[0] + c * lab[2];
}

/* Checks the parameters; writes the first problem into buf. */
static int params_valid(const rsv_sim_params *p, char *buf, size_t size)
{
#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            snprintf(buf, size, __VA_ARGS__);                                                      \
            return 0;                                                                              \
        }                                                                                          \
    } while (0)
    CHECK(p->model >= RSV_MODEL_THIN_FILM && p->model <= RSV_MODEL_POWDER, "unknown model %d",
          (int)p->model);
    CHECK(p->detector_cols >= 1 && p->detector_cols <= 20000 && p->detector_rows >= 1 &&
              p->detector_rows <= 20000,
          "detector size %dx%d: each side must be 1 to 20000 pixels", p->detector_cols,
          p->detector_rows);
    CHECK(p->frames >= 1 && p->frames <= 100000, "frames %d: must be 1 to 100000", p->frames);
    CHECK((double)p->detector_cols * p->detector_rows * p->frames <= 4e9,
          "%dx%d pixels x %d frames is over 4e9 samples", p->detector_cols, p->detector_rows,
          p->frames);
    CHECK(isfinite(p->pixel_mm) && p->pixel_mm > 0, "pixel size must be positive");
    CHECK(isfinite(p->distance_mm) && p->distance_mm > 0, "detector distance must be positive");
    CHECK(isfinite(p->wavelength_A) && p->wavelength_A > 0, "wavelength must be positive");
    CHECK(isfinite(p->centre_col) && isfinite(p->centre_row), "centre pixel must be finite");
    CHECK(isfinite(p->two_theta_deg) && isfinite(p->omega_start_deg) && isfinite(p->omega_step_deg),
          "angles must be finite");
    CHECK(isfinite(p->peak_width) && p->peak_width > 0, "peak width must be positive");
    CHECK(isfinite(p->peak_counts) && p->peak_counts >= 0, "peak counts must be >= 0");
    CHECK(isfinite(p->background) && p->background >= 0, "background must be >= 0");
    CHECK(p->hot_pixels >= 0 && p->hot_pixels <= 1000, "hot pixels must be 0 to 1000");
    CHECK(isfinite(p->min_counts) && p->min_counts >= 0,
          "the smallest counts written must be >= 0");
    if (p->model == RSV_MODEL_THIN_FILM) {
        CHECK(p->substrate_a_A > 0 && p->film_c_A > 0, "lattice spacings must be positive");
        CHECK(p->film_cells >= 1 && p->film_cells <= 1e5, "film thickness: 1 to 1e5 cells");
        CHECK(p->domain_period_A > 0, "domain period must be positive");
    } else {
        CHECK(p->lattice_a_A > 0, "lattice constant must be positive");
    }
    return 1;
#undef CHECK
}

static int compare_size(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return x < y ? -1 : x > y;
}

rsv_simulator *rsv_simulator_create(const rsv_sim_params *params, char *error, size_t error_size)
{
    char why[256];
    if (!params_valid(params, why, sizeof why)) {
        if (error && error_size)
            snprintf(error, error_size, "simulation parameters: %s", why);
        return NULL;
    }
    rsv_simulator *sim = calloc(1, sizeof *sim);
    if (!sim)
        goto nomem;
    sim->p = *params;
    sim->k = 2 * M_PI / params->wavelength_A;
    rsv__sim_crystal_orientation(sim->orientation);

    const size_t all = (size_t)params->detector_cols * (size_t)params->detector_rows;
    sim->col = malloc(all * sizeof *sim->col);
    sim->row = malloc(all * sizeof *sim->row);
    sim->q_lab = malloc(3 * all * sizeof *sim->q_lab);
    if (!sim->col || !sim->row || !sim->q_lab)
        goto nomem;
    size_t n = 0;
    for (int r = 0; r < params->detector_rows; r++)
        for (int c = 0; c < params->detector_cols; c++) {
            if (params->module_gaps && rsv__sim_in_gap(c, r))
                continue;
            double d[3];
            rsv__sim_pixel_direction(params, c, r, d);
            sim->col[n] = c;
            sim->row[n] = r;
            sim->q_lab[3 * n + 0] = sim->k * (d[0] - 1); /* Q = k (d - r_i), r_i = +x */
            sim->q_lab[3 * n + 1] = sim->k * d[1];
            sim->q_lab[3 * n + 2] = sim->k * d[2];
            n++;
        }
    sim->pixels = n;

    /* Hot pixels: distinct active pixels drawn from the seed's own stream. */
    sim->hot_count = params->hot_pixels < (int)n ? params->hot_pixels : (int)n;
    sim->hot = calloc(sim->hot_count ? (size_t)sim->hot_count : 1, sizeof *sim->hot);
    if (!sim->hot)
        goto nomem;
    rsv__rng rng = rsv__rng_for(params->seed, UINT64_MAX, 0);
    for (int h = 0; h < sim->hot_count;) {
        size_t pick = (size_t)(rsv__uniform(&rng) * (double)n);
        int dup = 0;
        for (int j = 0; j < h; j++)
            dup |= sim->hot[j] == pick;
        if (!dup)
            sim->hot[h++] = pick;
    }
    qsort(sim->hot, (size_t)sim->hot_count, sizeof *sim->hot, compare_size);

    double ref[3];
    rsv__sim_model_reference(params, ref);
    double at_ref = rsv__sim_model(params, (const double(*)[3])sim->orientation, ref);
    sim->scale = at_ref > 0 ? params->peak_counts / at_ref : 0;
    return sim;
nomem:
    if (error && error_size)
        snprintf(error, error_size, "out of memory for a %dx%d detector", params->detector_cols,
                 params->detector_rows);
    rsv_simulator_free(sim);
    return NULL;
}

void rsv_simulator_free(rsv_simulator *sim)
{
    if (!sim)
        return;
    free(sim->col);
    free(sim->row);
    free(sim->q_lab);
    free(sim->hot);
    free(sim);
}

const char *rsv_simulator_error(const rsv_simulator *sim)
{
    return sim ? sim->err.message : "no simulator";
}

size_t rsv_simulator_frame_samples(const rsv_simulator *sim) { return sim->pixels; }

rsv_status rsv_simulator_frame(const rsv_simulator *sim, int frame, double *qx, double *qy,
                               double *qz, float *intensity)
{
    if (frame < 0 || frame >= sim->p.frames || !qx || !qy || !qz || !intensity)
        return RSV_ERR_ARGUMENT;
    const double omega = (sim->p.omega_start_deg + frame * sim->p.omega_step_deg) * DEG;
    const rsv_sim_params *p = &sim->p;
    const long n = (long)sim->pixels;
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; i++) {
        double q[3];
        rsv__sim_to_sample(omega, &sim->q_lab[3 * i], q);
        qx[i] = q[0];
        qy[i] = q[1];
        qz[i] = q[2];
        double mean = sim->scale * rsv__sim_model(p, (const double(*)[3])sim->orientation, q) +
                      p->background;
        double counts = mean;
        if (p->noise) {
            rsv__rng rng = rsv__rng_for(p->seed, (uint64_t)frame, (uint64_t)i);
            counts = rsv__poisson(&rng, mean);
        }
        if (counts > RSV__PILATUS_MAX_COUNT)
            counts = RSV__PILATUS_MAX_COUNT;
        intensity[i] = (float)counts;
    }
    for (int h = 0; h < sim->hot_count; h++)
        intensity[sim->hot[h]] = (float)RSV__PILATUS_MAX_COUNT;
    return RSV_OK;
}
