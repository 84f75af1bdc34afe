/* presets.c — the simulator's named experiments. Geometry and physics: docs/simulation.md. */
#include <string.h>

#include "rsv.h"

static void base_params(rsv_sim_params *p)
{
    memset(p, 0, sizeof *p);
    p->wavelength_A = 1.0; /* 12.4 keV */
    p->noise = 1;
    p->seed = 1;
    p->float64 = 1;
    p->substrate_a_A = 3.905; /* SrTiO3 */
    p->film_c_A = 4.15;       /* PbTiO3, c axis normal to the film */
    p->film_cells = 27;       /* the original "27uc" sample */
    p->domain_period_A = 150;
    p->lattice_a_A = 4.0;
    p->background = 0.3;
}

/* A Pilatus 100K on a 600 mm arm, rocking through the (002) reflections of a PbTiO3 film on
 * SrTiO3: 487 x 195 px x 60 frames = 5,698,500 samples, like the original 27uc scan. */
static void film(rsv_sim_params *p)
{
    base_params(p);
    p->model = RSV_MODEL_THIN_FILM;
    p->detector_cols = 487;
    p->detector_rows = 195;
    p->pixel_mm = 0.172;
    p->distance_mm = 600;
    p->centre_col = (487 - 1) / 2.0;
    p->centre_row = (195 - 1) / 2.0;
    p->two_theta_deg = 28.8;
    p->frames = 60;
    p->omega_start_deg = 12.9;
    p->omega_step_deg = 0.05;
    p->peak_width = 0.003;
    p->peak_counts = 5e5;
    p->hot_pixels = 4;
}

/* The same experiment with 2x2-binned pixels and 16 frames: ~383 k samples. */
static void film_small(rsv_sim_params *p)
{
    film(p);
    p->detector_cols = 244;
    p->detector_rows = 98;
    p->pixel_mm = 0.344;
    p->centre_col = (244 - 1) / 2.0;
    p->centre_row = (98 - 1) / 2.0;
    p->frames = 16;
    p->omega_step_deg = 0.1875;
    p->hot_pixels = 2;
}

/* A Pilatus 2M (3 x 8 modules, gaps) 250 mm from a small crystal, 53 frames of 0.1 deg:
 * 2,279,160 px x 53 = 120.8 M samples over a ~4 1/A box, nearly all of them background. */
static void sparse(rsv_sim_params *p)
{
    base_params(p);
    p->model = RSV_MODEL_CRYSTAL;
    p->detector_cols = 1475;
    p->detector_rows = 1679;
    p->module_gaps = 1;
    p->pixel_mm = 0.172;
    p->distance_mm = 250;
    p->centre_col = (1475 - 1) / 2.0;
    p->centre_row = (1679 - 1) / 2.0;
    p->two_theta_deg = 40;
    p->frames = 53;
    p->omega_start_deg = 17.35;
    p->omega_step_deg = 0.1;
    p->peak_width = 0.008;
    p->peak_counts = 2e5;
    p->background = 0.2;
    p->hot_pixels = 12;
}

/* Gold powder on a Pilatus 300K (3 modules, gaps), 20 frames of 1 deg: the (111), (200) and
 * (220) Debye-Scherrer rings become spherical shells; 5.7 M samples. */
static void powder(rsv_sim_params *p)
{
    base_params(p);
    p->model = RSV_MODEL_POWDER;
    p->detector_cols = 487;
    p->detector_rows = 619;
    p->module_gaps = 1;
    p->pixel_mm = 0.172;
    p->distance_mm = 250;
    p->centre_col = (487 - 1) / 2.0;
    p->centre_row = (619 - 1) / 2.0;
    p->two_theta_deg = 33;
    p->frames = 20;
    p->omega_start_deg = 6;
    p->omega_step_deg = 1;
    p->lattice_a_A = 4.078; /* Au */
    p->peak_width = 0.01;
    p->peak_counts = 2e4;
    p->background = 1.0;
    p->hot_pixels = 4;
}

/* A small-molecule crystal (a = 3 A, ~460 reflections within 10 1/A) turned through 360 deg
 * in 1-deg frames on a Pilatus 2M 200 mm away at 0.6 A: a sparse lattice of spots in a
 * +-10 1/A box over a flat background of 0.004 counts a pixel, written as the pixels with
 * counts >= 1 only (~3.4 M isolated 1-2 count noise pixels, as a photon-counting detector's
 * sparse file holds them). */
static void crystal(rsv_sim_params *p)
{
    sparse(p); /* the same crystal model and Pilatus 2M, elsewhere and turned all the way */
    p->distance_mm = 200;
    p->wavelength_A = 0.6;
    p->frames = 360;
    p->omega_start_deg = 0;
    p->omega_step_deg = 1;
    p->lattice_a_A = 3.0;
    p->peak_width = 0.03;
    p->peak_counts = 5000;
    p->background = 0.004;
    p->hot_pixels = 0;
    p->float64 = 0;
    p->compress = 1;
    p->min_counts = 1;
}

static const struct {
    const char *name;
    void (*fill)(rsv_sim_params *);
} presets[] = {{"film", film},
               {"film-small", film_small},
               {"sparse", sparse},
               {"powder", powder},
               {"crystal", crystal}};

rsv_status rsv_sim_params_init(rsv_sim_params *params, const char *preset)
{
    for (size_t i = 0; preset && i < sizeof presets / sizeof *presets; i++)
        if (strcmp(preset, presets[i].name) == 0) {
            presets[i].fill(params);
            return RSV_OK;
        }
    return RSV_ERR_ARGUMENT;
}

const char *rsv_sim_preset_names(void) { return "film, film-small, sparse, powder, crystal"; }
