/* models.c — expected scattered intensity at a sample-frame Q for each simulated sample.
 * Kinematic theory; the formulas are written out in docs/simulation.md. */
#include <complex.h>
#include <math.h>

#include "rsv.h"
#include "sim.h"

#define TWO_PI 6.283185307179586
#define SUBSTRATE_ABSORPTION 0.02 /* amplitude damping per substrate layer */
#define SATELLITE_STRENGTH 0.05   /* first-order domain satellites, relative to the film */
#define TDS_STRENGTH 1e-4         /* thermal diffuse scattering, relative to the Bragg peak */
#define TDS_WIDTH 0.03            /* 1/angstrom */

/* In-plane amplitude profile whose square is a Gaussian of rms width sigma. */
static double lateral_amplitude(double q2, double sigma) { return exp(-q2 / (4 * sigma * sigma)); }

/* Semi-infinite substrate of layers a below z = 0 (a crystal truncation rod). */
static double complex substrate_amplitude(double qz, double a)
{
    double complex z = cexp(-(I * qz * a + SUBSTRATE_ABSORPTION));
    return z / (1 - z);
}

/* N film layers of spacing c above z = 0 (a Laue function: peak N, fringes). */
static double complex film_amplitude(double qz, double c, double cells)
{
    double complex step = cexp(I * qz * c);
    if (cabs(1 - step) < 1e-9)
        return cells;
    return (1 - cpow(step, cells)) / (1 - step);
}

static double thin_film(const rsv_sim_params *p, const double q[3])
{
    const double qpar2 = q[0] * q[0] + q[1] * q[1];
    const double sigma_film = p->peak_width, sigma_sub = 0.5 * p->peak_width;
    double complex a_sub = substrate_amplitude(q[2], p->substrate_a_A);
    double complex a_film = film_amplitude(q[2], p->film_c_A, p->film_cells);
    double rod = cabs(a_sub * lateral_amplitude(qpar2, sigma_sub) +
                      a_film * lateral_amplitude(qpar2, sigma_film));
    double value = rod * rod;

    /* Stripe domains along x and along y: satellites at +-q_d and weaker ones at +-2 q_d. */
    const double film2 = cabs(a_film) * cabs(a_film), qd = TWO_PI / p->domain_period_A;
    for (int order = 1; order <= 2; order++) {
        double strength = SATELLITE_STRENGTH / (order == 1 ? 1 : 8);
        for (int s = 0; s < 4; s++) {
            double cx = (s == 0 ? 1 : s == 1 ? -1 : 0) * order * qd;
            double cy = (s == 2 ? 1 : s == 3 ? -1 : 0) * order * qd;
            double d2 = (q[0] - cx) * (q[0] - cx) + (q[1] - cy) * (q[1] - cy);
            double g = lateral_amplitude(d2, 1.5 * sigma_film);
            value += strength * film2 * g * g;
        }
    }
    /* Thermal diffuse scattering around the nearest substrate Bragg point (0 0 L). */
    const double g_step = TWO_PI / p->substrate_a_A;
    double gz = g_step * round(q[2] / g_step);
    double d2 = qpar2 + (q[2] - gz) * (q[2] - gz);
    double peak = 1 / ((1 - exp(-SUBSTRATE_ABSORPTION)) * (1 - exp(-SUBSTRATE_ABSORPTION)));
    value += TDS_STRENGTH * peak / (1 + d2 / (TDS_WIDTH * TDS_WIDTH));
    return value;
}

/* The crystal's orientation: rotations of 12, 23 and 7 degrees about x, y and z. */
void rsv__sim_crystal_orientation(double u[3][3])
{
    const double ax = 12 * M_PI / 180, ay = 23 * M_PI / 180, az = 7 * M_PI / 180;
    const double rx[3][3] = {{1, 0, 0}, {0, cos(ax), -sin(ax)}, {0, sin(ax), cos(ax)}};
    const double ry[3][3] = {{cos(ay), 0, sin(ay)}, {0, 1, 0}, {-sin(ay), 0, cos(ay)}};
    const double rz[3][3] = {{cos(az), -sin(az), 0}, {sin(az), cos(az), 0}, {0, 0, 1}};
    double t[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            t[i][j] = 0;
            for (int k = 0; k < 3; k++)
                t[i][j] += ry[i][k] * rx[k][j];
        }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            u[i][j] = 0;
            for (int k = 0; k < 3; k++)
                u[i][j] += rz[i][k] * t[k][j];
        }
}

/* A perovskite-like simple cubic crystal: strong peaks for even h+k+l, weak for odd,
 * Debye-Waller damping, Gaussian peaks with thermal diffuse halos. */
static double crystal(const rsv_sim_params *p, const double u[3][3], const double q[3])
{
    const double g_step = TWO_PI / p->lattice_a_A;
    double hkl[3], g[3];
    for (int i = 0; i < 3; i++) /* hkl = round(U^T q / g_step) */
        hkl[i] = round((u[0][i] * q[0] + u[1][i] * q[1] + u[2][i] * q[2]) / g_step);
    for (int i = 0; i < 3; i++)
        g[i] = g_step * (u[i][0] * hkl[0] + u[i][1] * hkl[1] + u[i][2] * hkl[2]);
    const double d2 = (q[0] - g[0]) * (q[0] - g[0]) + (q[1] - g[1]) * (q[1] - g[1]) +
                      (q[2] - g[2]) * (q[2] - g[2]);
    const double parity = fmod(fabs(hkl[0] + hkl[1] + hkl[2]), 2.0) == 0 ? 1.0 : -1.0;
    const double f = (1 + 0.6 * parity) / 1.6;
    const double g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    const double debye_waller = exp(-2.0 * g2 / (16 * M_PI * M_PI));
    const double sigma = p->peak_width;
    return f * f * debye_waller *
           (exp(-d2 / (2 * sigma * sigma)) + TDS_STRENGTH / (1 + d2 / (TDS_WIDTH * TDS_WIDTH)));
}

/* Face-centred cubic powder: rings at |Q| = 2 pi sqrt(h2+k2+l2) / a for unmixed hkl, with
 * multiplicity, 1/|G|^2 (the ring spreads over its sphere) and Debye-Waller damping. */
static const struct {
    int h, k, l, multiplicity;
} fcc_rings[] = {{1, 1, 1, 8},  {2, 0, 0, 6}, {2, 2, 0, 12},
                 {3, 1, 1, 24}, {2, 2, 2, 8}, {4, 0, 0, 6}};

static double powder(const rsv_sim_params *p, const double q[3])
{
    const double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    const double sigma = p->peak_width;
    double value = 0;
    for (size_t i = 0; i < sizeof fcc_rings / sizeof *fcc_rings; i++) {
        double n2 = fcc_rings[i].h * fcc_rings[i].h + fcc_rings[i].k * fcc_rings[i].k +
                    fcc_rings[i].l * fcc_rings[i].l;
        double g = TWO_PI * sqrt(n2) / p->lattice_a_A;
        double d = qn - g;
        value += fcc_rings[i].multiplicity * exp(-2.0 * g * g / (16 * M_PI * M_PI)) / (g * g) *
                 exp(-d * d / (2 * sigma * sigma));
    }
    return value;
}

double rsv__sim_model(const rsv_sim_params *p, const double orientation[3][3], const double q[3])
{
    switch (p->model) {
    case RSV_MODEL_THIN_FILM: return thin_film(p, q);
    case RSV_MODEL_CRYSTAL: return crystal(p, orientation, q);
    case RSV_MODEL_POWDER: return powder(p, q);
    }
    return 0;
}

void rsv__sim_model_reference(const rsv_sim_params *p, double q[3])
{
    q[0] = q[1] = q[2] = 0;
    if (p->model == RSV_MODEL_THIN_FILM) {
        q[2] = 2 * TWO_PI / p->substrate_a_A; /* substrate (002) */
    } else if (p->model == RSV_MODEL_CRYSTAL) {
        double u[3][3]; /* the (110) peak */
        rsv__sim_crystal_orientation(u);
        const double g_step = TWO_PI / p->lattice_a_A;
        for (int i = 0; i < 3; i++)
            q[i] = g_step * (u[i][0] + u[i][1]);
    } else {
        q[2] = TWO_PI * sqrt(3.0) / p->lattice_a_A; /* the (111) ring */
    }
}
