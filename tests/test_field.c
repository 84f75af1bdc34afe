/* test_field.c — neighbour search and interpolation against brute force in double:
 * both indexes return exactly the brute-force neighbour set (random, simulated, flat and
 * single-point sets; queries inside and outside, on cell and octant borders, on samples);
 * IDW within 1e-5 and kriging within 1e-6 of double references; the distance-0 rule,
 * singular kriging, anisotropy checks, leaf mode, the median filter, thread independence. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rsv.h"

/* ---- small helpers --------------------------------------------------------------------- */

static unsigned long long lcg = 88172645463325252ull;
static double uniform(void)
{
    lcg ^= lcg << 13;
    lcg ^= lcg >> 7;
    lcg ^= lcg << 17;
    return (double)(lcg >> 11) * 0x1.0p-53;
}

typedef struct samples {
    size_t n;
    double *x, *y, *z, *v;
} samples;

static samples make_samples(size_t n)
{
    samples s = {n, malloc(n * sizeof(double)), malloc(n * sizeof(double)),
                 malloc(n * sizeof(double)), malloc(n * sizeof(double))};
    return s;
}

static void free_samples(samples *s)
{
    free(s->x);
    free(s->y);
    free(s->z);
    free(s->v);
}

static rsv_dataset *dataset_of(const samples *s)
{
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, s->n, s->x, s->y, s->z, s->v, NULL) == RSV_OK);
    return ds;
}

/* The stored sample i as absolute double coordinates, and its relative float coordinates. */
typedef struct stored {
    const float *x, *y, *z, *v;
    double origin[3];
    size_t n;
} stored;

static stored stored_of(const rsv_dataset *ds)
{
    stored st;
    rsv_dataset_columns(ds, &st.x, &st.y, &st.z, &st.v);
    rsv_dataset_origin(ds, st.origin);
    st.n = rsv_dataset_count(ds);
    return st;
}

/* Squared distance exactly as conventions §3's test is defined in RSV: double, from the float32
 * stored offsets and the query relative to the origin. */
static double dist2(const stored *st, size_t i, const double q[3])
{
    const double r[3] = {q[0] - st->origin[0], q[1] - st->origin[1], q[2] - st->origin[2]};
    const double dx = (double)st->x[i] - r[0], dy = (double)st->y[i] - r[1],
                 dz = (double)st->z[i] - r[2];
    return dx * dx + dy * dy + dz * dz;
}

static rsv_field *field_of(const rsv_dataset *ds, rsv_index_kind kind, double r)
{
    rsv_field_params p;
    rsv_field_params_init(&p);
    p.index = kind;
    p.radius = r;
    rsv_field *f = rsv_field_create();
    rsv_status s = rsv_field_build(f, ds, &p);
    CHECK_MSG(s == RSV_OK, "build: %s", rsv_field_error(f));
    return f;
}

/* ---- exact neighbour sets -------------------------------------------------------------- */

static size_t *got_buf, *want_buf;

static int same_set_at(const rsv_field *f, const stored *st, double r, const double q[3])
{
    size_t got = rsv_field_neighbours(f, q, got_buf, st->n);
    size_t want = 0;
    for (size_t i = 0; i < st->n; i++)
        if (dist2(st, i, q) < r * r)
            want_buf[want++] = i;
    if (got != want)
        return 0;
    for (size_t i = 0; i < got; i++)
        if (got_buf[i] != want_buf[i])
            return 0;
    return 1;
}

/* Queries: random inside and around the bounds, on samples, on cell borders of the grid
 * (multiples of r from the lower corner) and on the octree's first split planes. */
static void check_sets(const char *label, const rsv_dataset *ds, double r)
{
    stored st = stored_of(ds);
    got_buf = malloc((st.n + 1) * sizeof *got_buf);
    want_buf = malloc((st.n + 1) * sizeof *want_buf);
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    for (int kind = 0; kind < 2; kind++) {
        rsv_field *f = field_of(ds, (rsv_index_kind)kind, r);
        int bad = 0, queries = 0;
        for (int t = 0; t < 400; t++, queries++) {
            double q[3];
            for (int a = 0; a < 3; a++) {
                double span = hi[a] - lo[a] + 4 * r;
                q[a] = lo[a] - 2 * r + span * uniform();
            }
            int mode = t % 4;
            if (mode == 1) { /* on a sample */
                size_t i = (size_t)(uniform() * (double)st.n);
                q[0] = st.origin[0] + st.x[i];
                q[1] = st.origin[1] + st.y[i];
                q[2] = st.origin[2] + st.z[i];
            } else if (mode == 2) { /* on grid cell borders: lo + k r on every axis */
                for (int a = 0; a < 3; a++) {
                    double rel_lo = (a == 0 ? st.x : a == 1 ? st.y : st.z)[0];
                    for (size_t i = 1; i < st.n; i++) {
                        double v = (a == 0 ? st.x : a == 1 ? st.y : st.z)[i];
                        rel_lo = v < rel_lo ? v : rel_lo;
                    }
                    q[a] = st.origin[a] + rel_lo + r * floor(uniform() * ((hi[a] - lo[a]) / r + 1));
                }
            } else if (mode == 3) { /* on the octree's root split planes (and their halves) */
                for (int a = 0; a < 3; a++) {
                    float flo = (float)(lo[a] - st.origin[a]), fhi = (float)(hi[a] - st.origin[a]);
                    float mid = 0.5f * (flo + fhi), quarter = 0.5f * (flo + mid);
                    q[a] = st.origin[a] + (t % 8 < 4 ? mid : quarter);
                }
            }
            if (!same_set_at(f, &st, r, q)) {
                if (bad < 5)
                    fprintf(stderr, "%s %s: neighbour set differs at (%.9g, %.9g, %.9g)\n", label,
                            kind ? "octree" : "grid", q[0], q[1], q[2]);
                bad++;
            }
        }
        CHECK_MSG(bad == 0, "%s %s: %d of %d queries differ", label, kind ? "octree" : "grid", bad,
                  queries);
        rsv_field_free(f);
    }
    free(got_buf);
    free(want_buf);
}

static void neighbour_sets(void)
{
    /* random, near |Q| = 4 */
    samples s = make_samples(3000);
    for (size_t i = 0; i < s.n; i++) {
        s.x[i] = 3.5 + 0.05 * uniform();
        s.y[i] = -1.0 + 0.05 * uniform();
        s.z[i] = 2.0 + 0.02 * uniform();
        s.v[i] = 1 + 1000 * uniform();
    }
    rsv_dataset *ds = dataset_of(&s);
    check_sets("random", ds, 0.004);
    check_sets("random, large r", ds, 0.03);
    rsv_dataset_free(ds);
    /* flat: every sample at the same z */
    for (size_t i = 0; i < s.n; i++)
        s.z[i] = 2.0;
    ds = dataset_of(&s);
    check_sets("flat", ds, 0.004);
    rsv_dataset_free(ds);
    /* a single point (a zero-size box) and two coincident points */
    s.n = 1;
    ds = dataset_of(&s);
    check_sets("single point", ds, 0.01);
    rsv_dataset_free(ds);
    s.n = 2;
    s.x[1] = s.x[0];
    s.y[1] = s.y[0];
    s.z[1] = s.z[0];
    ds = dataset_of(&s);
    check_sets("coincident points", ds, 0.01);
    rsv_dataset_free(ds);
    free_samples(&s);

    /* simulated: two frames of the film-small detector */
    rsv_sim_params p;
    rsv_sim_params_init(&p, "film-small");
    p.frames = 3;
    rsv_simulator *sim = rsv_simulator_create(&p, NULL, 0);
    size_t per = rsv_simulator_frame_samples(sim);
    samples f = make_samples(3 * per);
    float *in = malloc(per * sizeof *in);
    for (int fr = 0; fr < 3; fr++) {
        rsv_simulator_frame(sim, fr, f.x + fr * per, f.y + fr * per, f.z + fr * per, in);
        for (size_t i = 0; i < per; i++)
            f.v[fr * per + i] = in[i];
    }
    ds = dataset_of(&f);
    check_sets("film-small", ds, 2 * 3.6e-3);
    rsv_dataset_free(ds);
    free(in);
    free_samples(&f);
    rsv_simulator_free(sim);
}

/* ---- interpolation references ---------------------------------------------------------- */

static double aniso2(const double a[9], const double d[3])
{
    double s = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            s += d[i] * a[3 * i + j] * d[j];
    return s;
}

static void offset(const stored *st, size_t i, const double q[3], double d[3])
{
    d[0] = st->origin[0] + (double)st->x[i] - q[0];
    d[1] = st->origin[1] + (double)st->y[i] - q[1];
    d[2] = st->origin[2] + (double)st->z[i] - q[2];
}

static double idw_reference(const stored *st, const double q[3], double r, double u,
                            const double a[9], size_t *count)
{
    double sw = 0, swv = 0, zero_sum = 0;
    size_t zeros = 0;
    *count = 0;
    for (size_t i = 0; i < st->n; i++) {
        if (!(dist2(st, i, q) < r * r))
            continue;
        (*count)++;
        double d[3];
        offset(st, i, q, d);
        double h2 = aniso2(a, d);
        if (dist2(st, i, q) == 0) {
            zeros++;
            zero_sum += st->v[i];
            continue;
        }
        double w = pow(h2, -u / 2);
        sw += w;
        swv += w * st->v[i];
    }
    if (zeros)
        return zero_sum / (double)zeros;
    return *count ? swv / sw : 0;
}

/* Dense Gaussian elimination with partial pivoting; returns 0 if singular. */
static int solve(double *m, double *b, int n)
{
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++)
            if (fabs(m[r * n + c]) > fabs(m[p * n + c]))
                p = r;
        if (fabs(m[p * n + c]) < 1e-300)
            return 0;
        for (int k = 0; k < n; k++) {
            double t = m[c * n + k];
            m[c * n + k] = m[p * n + k];
            m[p * n + k] = t;
        }
        double t = b[c];
        b[c] = b[p];
        b[p] = t;
        for (int r = c + 1; r < n; r++) {
            double f = m[r * n + c] / m[c * n + c];
            for (int k = c; k < n; k++)
                m[r * n + k] -= f * m[c * n + k];
            b[r] -= f * b[c];
        }
    }
    for (int c = n - 1; c >= 0; c--) {
        for (int k = c + 1; k < n; k++)
            b[c] -= m[c * n + k] * b[k];
        b[c] /= m[c * n + c];
    }
    return 1;
}

static int cmp_by_d2(const void *a, const void *b)
{
    const double *x = a, *y = b;
    return x[0] < y[0] ? -1 : x[0] > y[0];
}

static double kriging_reference(const stored *st, const double q[3], double r, double R,
                                const double a[9], int kmax)
{
    double *cand = malloc(st->n * 2 * sizeof *cand);
    int m = 0;
    for (size_t i = 0; i < st->n; i++)
        if (dist2(st, i, q) < r * r) {
            cand[2 * m] = dist2(st, i, q);
            cand[2 * m + 1] = (double)i;
            m++;
        }
    qsort(cand, (size_t)m, 2 * sizeof *cand, cmp_by_d2);
    if (m > kmax)
        m = kmax;
    double result = 0;
    if (m == 1)
        result = st->v[(size_t)cand[1]];
    if (m >= 2) {
        int n = m + 1;
        double *A = calloc((size_t)(n * n), sizeof *A), *b = calloc((size_t)n, sizeof *b);
        for (int i = 0; i < m; i++) {
            size_t si = (size_t)cand[2 * i + 1];
            for (int j = 0; j < m; j++) {
                size_t sj = (size_t)cand[2 * j + 1];
                double d[3] = {(double)st->x[si] - st->x[sj], (double)st->y[si] - st->y[sj],
                               (double)st->z[si] - st->z[sj]};
                A[i * n + j] = 1 - exp(-sqrt(aniso2(a, d)) / R);
            }
            A[i * n + m] = A[m * n + i] = 1;
            double d[3];
            offset(st, si, q, d);
            b[i] = 1 - exp(-sqrt(aniso2(a, d)) / R);
        }
        b[m] = 1;
        CHECK(solve(A, b, n));
        for (int i = 0; i < m; i++)
            result += b[i] * st->v[(size_t)cand[2 * i + 1]];
        free(A);
        free(b);
    }
    free(cand);
    return result;
}

static void interpolation(void)
{
    samples s = make_samples(4000);
    for (size_t i = 0; i < s.n; i++) {
        s.x[i] = 2.0 + 0.04 * uniform();
        s.y[i] = 1.0 + 0.04 * uniform();
        s.z[i] = -3.0 + 0.04 * uniform();
        double dx = s.x[i] - 2.02, dy = s.y[i] - 1.02, dz = s.z[i] + 2.98;
        s.v[i] = 1e4 * exp(-(dx * dx + dy * dy + dz * dz) / 1e-4) + 5 * uniform();
    }
    rsv_dataset *ds = dataset_of(&s);
    stored st = stored_of(ds);
    const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const double spd[9] = {2.0, 0.5, -0.3, 0.5, 1.0, 0.2, -0.3, 0.2, 0.7}; /* non-diagonal SPD */
    enum { NQ = 150 };
    double q[3 * NQ], got[NQ];
    uint32_t counts[NQ];
    for (int t = 0; t < NQ; t++) {
        q[3 * t] = 2.0 + 0.044 * uniform() - 0.002;
        q[3 * t + 1] = 1.0 + 0.044 * uniform() - 0.002;
        q[3 * t + 2] = -3.0 + 0.044 * uniform() - 0.002;
    }
    const double r = 0.005;
    static const double powers[] = {1, 2, 3.5};
    for (int kind = 0; kind < 2; kind++)
        for (int pw = 0; pw < 3; pw++)
            for (int an = 0; an < 2; an++) {
                rsv_field_params p;
                rsv_field_params_init(&p);
                p.index = (rsv_index_kind)kind;
                p.radius = r;
                p.power = powers[pw];
                memcpy(p.aniso, an ? spd : identity, sizeof p.aniso);
                rsv_field *f = rsv_field_create();
                CHECK(rsv_field_build(f, ds, &p) == RSV_OK);
                CHECK(rsv_field_probe(f, NQ, q, got, counts) == RSV_OK);
                double worst = 0;
                int count_bad = 0;
                for (int t = 0; t < NQ; t++) {
                    size_t cnt;
                    double want = idw_reference(&st, q + 3 * t, r, powers[pw], p.aniso, &cnt);
                    worst = fmax(worst, fabs(got[t] - want) / fmax(fabs(want), 1e-30));
                    count_bad += counts[t] != cnt;
                }
                CHECK_MSG(worst < 1e-5, "IDW u=%g aniso=%d index=%d: relative error %g", powers[pw],
                          an, kind, worst);
                CHECK(count_bad == 0);
                rsv_field_free(f);
            }
    /* kriging: a well-conditioned case (few neighbours), and the K cap */
    for (int an = 0; an < 2; an++)
        for (int cap = 0; cap < 2; cap++) {
            rsv_field_params p;
            rsv_field_params_init(&p);
            p.method = RSV_INTERP_KRIGING;
            p.radius = cap ? 0.008 : 0.004;
            p.variogram_radius = 0.01;
            p.kriging_max = cap ? 12 : 64;
            memcpy(p.aniso, an ? spd : identity, sizeof p.aniso);
            rsv_field *f = rsv_field_create();
            CHECK(rsv_field_build(f, ds, &p) == RSV_OK);
            CHECK(rsv_field_probe(f, NQ, q, got, counts) == RSV_OK);
            double worst = 0;
            for (int t = 0; t < NQ; t++) {
                double want = kriging_reference(&st, q + 3 * t, p.radius, 0.01, p.aniso,
                                                p.kriging_max);
                worst = fmax(worst, fabs(got[t] - want) / fmax(fabs(want), 1e-3));
                CHECK(counts[t] <= (uint32_t)p.kriging_max);
            }
            CHECK_MSG(worst < 1e-6, "kriging aniso=%d cap=%d: relative error %g", an, cap, worst);
            rsv_field_stats fs;
            rsv_field_stats_get(f, &fs);
            CHECK(fs.fallbacks == 0 && fs.estimates == NQ);
            rsv_field_free(f);
        }
    /* 1 and 2 threads give identical values */
    rsv_field_params p;
    rsv_field_params_init(&p);
    p.radius = r;
    p.method = RSV_INTERP_KRIGING;
    double one[NQ], two[NQ];
    for (int th = 1; th <= 2; th++) {
        p.threads = th;
        rsv_field *f = rsv_field_create();
        CHECK(rsv_field_build(f, ds, &p) == RSV_OK);
        CHECK(rsv_field_probe(f, NQ, q, th == 1 ? one : two, NULL) == RSV_OK);
        rsv_field_free(f);
    }
    CHECK(memcmp(one, two, sizeof one) == 0);
    rsv_dataset_free(ds);
    free_samples(&s);
}

static void special_cases(void)
{
    /* distance 0: the mean of the samples at the query point; kriging with duplicates is
     * singular and falls back to IDW (counted). */
    samples s = make_samples(5);
    const double px[5] = {1.0, 1.0, 1.0, 1.001, 0.999}, vals[5] = {10, 20, 60, 5, 7};
    for (int i = 0; i < 5; i++) {
        s.x[i] = px[i];
        s.y[i] = 2.0;
        s.z[i] = 3.0;
        s.v[i] = vals[i];
    }
    rsv_dataset *ds = dataset_of(&s);
    for (int method = 0; method < 2; method++) {
        rsv_field_params p;
        rsv_field_params_init(&p);
        p.radius = 0.01;
        p.method = (rsv_interp_method)method;
        rsv_field *f = rsv_field_create();
        CHECK(rsv_field_build(f, ds, &p) == RSV_OK);
        double q[6] = {1.0, 2.0, 3.0, 1.0005, 2.0, 3.0}, v[2];
        uint32_t c[2];
        CHECK(rsv_field_probe(f, 2, q, v, c) == RSV_OK);
        CHECK_NEAR(v[0], 30.0, 1e-12); /* (10 + 20 + 60) / 3 */
        CHECK(c[0] == 5);
        stored st = stored_of(ds);
        size_t cnt;
        double want = idw_reference(&st, q + 3, 0.01, 1, (double[9]){1, 0, 0, 0, 1, 0, 0, 0, 1},
                                    &cnt);
        CHECK_MSG(fabs(v[1] - want) < 1e-9 * want, "method %d: %g vs IDW %g", method, v[1], want);
        rsv_field_stats fs;
        rsv_field_stats_get(f, &fs);
        CHECK(method == 0 ? fs.fallbacks == 0 : fs.fallbacks == 2);
        /* no neighbour: 0 */
        double far[3] = {5, 5, 5}, vf;
        CHECK(rsv_field_probe(f, 1, far, &vf, c) == RSV_OK && vf == 0 && c[0] == 0);
        rsv_field_free(f);
    }
    /* invalid parameters */
    rsv_field_params p;
    rsv_field_params_init(&p);
    rsv_field *f = rsv_field_create();
    CHECK(rsv_field_build(f, ds, &p) == RSV_ERR_ARGUMENT); /* radius 0 */
    CHECK(strstr(rsv_field_error(f), "INTERPOLATION_RADIUS") != NULL);
    p.radius = NAN;
    CHECK(rsv_field_build(f, ds, &p) == RSV_ERR_ARGUMENT);
    p.radius = 0.01;
    p.aniso[1] = 0.5; /* not symmetric */
    CHECK(rsv_field_build(f, ds, &p) == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_field_error(f), "not symmetric") != NULL);
    const double indefinite[9] = {1, 2, 0, 2, 1, 0, 0, 0, 1};
    memcpy(p.aniso, indefinite, sizeof p.aniso);
    CHECK(rsv_field_build(f, ds, &p) == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_field_error(f), "not positive definite") != NULL);
    rsv_field_params_init(&p);
    p.radius = 0.01;
    p.leaf_mode = 1; /* needs the octree */
    CHECK(rsv_field_build(f, ds, &p) == RSV_ERR_ARGUMENT);
    p.power = -1;
    p.leaf_mode = 0;
    CHECK(rsv_field_build(f, ds, &p) == RSV_ERR_ARGUMENT);
    double q[3] = {0, 0, 0}, v;
    CHECK(rsv_field_probe(f, 1, q, &v, NULL) == RSV_ERR_ARGUMENT); /* not built */
    rsv_field_free(f);
    rsv_dataset *empty = rsv_dataset_create(NULL);
    rsv_field_params_init(&p);
    p.radius = 1;
    f = rsv_field_create();
    CHECK(rsv_field_build(f, empty, &p) == RSV_ERR_EMPTY);
    rsv_field_free(f);
    rsv_dataset_free(empty);
    rsv_dataset_free(ds);
    free_samples(&s);
}

/* Leaf mode: the neighbours of a point are one octree leaf: it holds the sample the query
 * sits on, leaves of different queries are equal or disjoint, and they cover the data. */
static void leaf_mode(void)
{
    samples s = make_samples(2000);
    for (size_t i = 0; i < s.n; i++) {
        s.x[i] = uniform();
        s.y[i] = uniform();
        s.z[i] = uniform();
        s.v[i] = 1 + i % 17;
    }
    rsv_dataset *ds = dataset_of(&s);
    stored st = stored_of(ds);
    rsv_field_params p;
    rsv_field_params_init(&p);
    p.index = RSV_INDEX_OCTREE;
    p.leaf_mode = 1;
    p.radius = 0.05;
    rsv_field *f = rsv_field_create();
    CHECK(rsv_field_build(f, ds, &p) == RSV_OK);
    int *leaf_of = malloc(st.n * sizeof *leaf_of);
    for (size_t i = 0; i < st.n; i++)
        leaf_of[i] = -1;
    size_t buf[4096];
    int bad_self = 0, bad_partition = 0;
    for (size_t i = 0; i < st.n; i++) {
        double q[3] = {st.origin[0] + st.x[i], st.origin[1] + st.y[i], st.origin[2] + st.z[i]};
        size_t n = rsv_field_neighbours(f, q, buf, 4096);
        int self = 0;
        for (size_t k = 0; k < n; k++) {
            self |= buf[k] == i;
            if (leaf_of[buf[k]] == -1)
                leaf_of[buf[k]] = (int)buf[0];
            else
                bad_partition += leaf_of[buf[k]] != (int)buf[0];
        }
        bad_self += !self;
    }
    CHECK(bad_self == 0 && bad_partition == 0);
    rsv_field_stats fs;
    rsv_field_stats_get(f, &fs);
    /* h = floor(log2(R / r)) + 2 with R = the smallest side (~1): floor(log2(20)) + 2 = 6 */
    CHECK_MSG(fs.max_depth == 6, "max depth %d", fs.max_depth);
    CHECK(fs.depth <= fs.max_depth && fs.cells > 1);
    double outside[3] = {5, 5, 5}, v;
    uint32_t c;
    CHECK(rsv_field_probe(f, 1, outside, &v, &c) == RSV_OK && v == 0 && c == 0);
    free(leaf_of);
    rsv_field_free(f);
    rsv_dataset_free(ds);
    free_samples(&s);
}

/* Median: a planted hot pixel in a smooth field goes, the true peak stays; the result is
 * the same with 1 and 2 threads. */
static void median_filter(void)
{
    const int side = 40;
    samples s = make_samples((size_t)side * side * 4);
    size_t k = 0, peak = 0;
    for (int l = 0; l < 4; l++)
        for (int i = 0; i < side; i++)
            for (int j = 0; j < side; j++, k++) {
                s.x[k] = 1.0 + i * 1e-3;
                s.y[k] = 2.0 + j * 1e-3;
                s.z[k] = 3.0 + l * 2e-3;
                double dx = (i - 20) * 1e-3, dy = (j - 20) * 1e-3, dz = (l - 2) * 2e-3;
                s.v[k] = 10 + 2000 * exp(-(dx * dx + dy * dy + dz * dz) / (2 * 10e-3 * 10e-3));
                if (i == 20 && j == 20 && l == 2)
                    peak = k;
                if (i == 5 && j == 33 && l == 1)
                    s.v[k] = 1048575; /* the hot pixel */
            }
    size_t kept[2];
    for (int th = 1; th <= 2; th++) {
        rsv_dataset *ds = dataset_of(&s);
        CHECK(rsv_dataset_median_filter(ds, 2.5e-3, 15, th) == RSV_OK);
        rsv_load_report rep;
        rsv_dataset_report(ds, &rep);
        kept[th - 1] = rsv_dataset_count(ds);
        CHECK_MSG(rep.dropped_median == 1, "median removed %llu",
                  (unsigned long long)rep.dropped_median);
        CHECK(rep.kept == rsv_dataset_count(ds));
        double imax;
        rsv_dataset_intensity_range(ds, NULL, &imax);
        CHECK_NEAR(imax, s.v[peak], 1e-2); /* the true peak is kept; the hot pixel is gone */
        CHECK(imax < 1048575);
        rsv_dataset_free(ds);
    }
    CHECK(kept[0] == kept[1]);
    rsv_dataset *ds = dataset_of(&s);
    CHECK(rsv_dataset_median_filter(ds, -1, 15, 0) == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_dataset_error(ds), "MEDIAN_RADIUS") != NULL);
    rsv_dataset_free(ds);
    free_samples(&s);
}

/* rsv_slice_params_check: the plane's checks without a field, each with its reason. */
static void slice_checks(void)
{
    rsv_slice_params p;
    rsv_slice_params_init(&p);
    p.u[0] = 1;
    p.v[1] = 2;
    char why[128] = "untouched";
    CHECK(rsv_slice_params_check(&p, why, sizeof why) == RSV_OK && why[0] == 0);
    CHECK(rsv_slice_params_check(&p, NULL, 0) == RSV_OK);
    rsv_slice_params q = p;
    q.v[0] = 3; /* v along u */
    q.v[1] = 0;
    CHECK(rsv_slice_params_check(&q, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "parallel"));
    q = p;
    q.u[0] = 0; /* u = 0 */
    CHECK(rsv_slice_params_check(&q, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "non-zero"));
    q = p;
    q.origin[2] = NAN;
    CHECK(rsv_slice_params_check(&q, why, sizeof why) == RSV_ERR_ARGUMENT && strstr(why, "finite"));
    q = p;
    q.width = 0;
    CHECK(rsv_slice_params_check(&q, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "slice size 0x"));
    q = p;
    q.colormap = "jet";
    CHECK(rsv_slice_params_check(&q, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "unknown colormap 'jet'"));
    CHECK(rsv_slice_params_check(&q, NULL, 0) == RSV_ERR_ARGUMENT);
}

/* rsv_field_params_check: rsv_field_build's checks without data, each with its reason; the
 * build itself refuses the same. */
static void field_checks(void)
{
    rsv_field_params p;
    rsv_field_params_init(&p);
    p.radius = 0.01;
    char why[256] = "untouched";
    CHECK(rsv_field_params_check(&p, why, sizeof why) == RSV_OK && why[0] == 0);
    CHECK(rsv_field_params_check(&p, NULL, 0) == RSV_OK);
    static const struct {
        const char *what;
        int field;
        double value;
    } bad[] = {{"INTERPOLATION_RADIUS must be a positive number", 0, -1},
               {"the IDW power must be in (0, 64]", 1, 0},
               {"not positive definite (Cholesky pivot 2", 2, 2},
               {"not symmetric", 3, 0.5},
               {"the kriging neighbour cap must be", 4, 0}};
    for (size_t k = 0; k < sizeof bad / sizeof *bad; k++) {
        rsv_field_params q = p;
        switch (bad[k].field) {
        case 0: q.radius = bad[k].value; break;
        case 1: q.power = bad[k].value; break;
        case 2: q.aniso[1] = q.aniso[3] = bad[k].value; break; /* a12 = a21 = 2 */
        case 3: q.aniso[1] = bad[k].value; break;              /* a12 != a21 */
        default: q.kriging_max = (int)bad[k].value; break;
        }
        CHECK_MSG(rsv_field_params_check(&q, why, sizeof why) == RSV_ERR_ARGUMENT &&
                      strstr(why, bad[k].what),
                  "case %zu: '%s'", k, why);
    }
    rsv_field_params q = p;
    q.leaf_mode = 1; /* with the grid */
    CHECK(rsv_field_params_check(&q, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "needs the octree"));
}

int main(void)
{
    field_checks();
    neighbour_sets();
    interpolation();
    special_cases();
    slice_checks();
    leaf_mode();
    median_filter();
    return check_report("test_field");
}
