/* sim.h — the simulator's state (internal). Geometry: docs/simulation.md. */
#ifndef RSV_SIM_SIM_H
#define RSV_SIM_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "../core/error.h"

#define RSV__PILATUS_MODULE_COLS 487
#define RSV__PILATUS_MODULE_ROWS 195
#define RSV__PILATUS_GAP_COLS 7
#define RSV__PILATUS_GAP_ROWS 17
#define RSV__PILATUS_MAX_COUNT 1048575.0 /* 20-bit counters saturate */

struct rsv_simulator {
    rsv__error err;
    rsv_sim_params p;
    double k;           /* 2 pi / wavelength */
    size_t pixels;      /* active pixels (samples per frame) */
    int32_t *col, *row; /* detector pixel of each active pixel */
    double *q_lab;      /* Q of each active pixel in the lab frame, xyz interleaved */
    size_t *hot;        /* active-pixel indices of the hot pixels, sorted */
    int hot_count;
    double scale; /* model units -> counts */
    double orientation[3][3];
};

/* 1 if detector pixel (col,row) lies in a gap between Pilatus modules. */
int rsv__sim_in_gap(int col, int row);

/* Lab-frame unit vector from the sample to the centre of detector pixel (col,row). */
void rsv__sim_pixel_direction(const rsv_sim_params *p, int col, int row, double d[3]);

/* Rotates a lab-frame vector into the sample frame at sample angle omega (radians):
 * a rotation by omega about the lab y axis. */
void rsv__sim_to_sample(double omega, const double lab[3], double out[3]);

/* The crystal model's orientation matrix (lattice -> sample frame). */
void rsv__sim_crystal_orientation(double u[3][3]);

/* The model's expected intensity at sample-frame Q, before scaling, background and noise.
 * `orientation` is rsv__sim_crystal_orientation()'s matrix. */
double rsv__sim_model(const rsv_sim_params *p, const double orientation[3][3], const double q[3]);

/* The reference point the model is scaled at (its strongest feature). */
void rsv__sim_model_reference(const rsv_sim_params *p, double q[3]);

#endif
