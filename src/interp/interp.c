/* interp.c — neighbours and inverse distance weighting (conventions §3). */
#include <float.h>
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "interp.h"

#if RSV__HAVE_AVX512
#include <immintrin.h>
#endif

void rsv__scratch_free(rsv__scratch *s)
{
    /* (the block cache holds no memory) */
    free(s->d2);
    free(s->px);
    free(s->py);
    free(s->pz);
    free(s->v);
    free(s->order);
    free(s->matrix);
    free(s->keep);
    memset(s, 0, sizeof *s);
}

/* Cholesky of the symmetric 3x3 A; returns the index (1-3) of the first non-positive pivot,
 * 0 if A is positive definite. */
static int cholesky_fails(const double a[9], double *pivot)
{
    double l[3][3] = {{0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j <= i; j++) {
            double s = a[3 * i + j];
            for (int k = 0; k < j; k++)
                s -= l[i][k] * l[j][k];
            if (i == j) {
                if (!(s > 0)) {
                    *pivot = s;
                    return i + 1;
                }
                l[i][i] = sqrt(s);
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    return 0;
}

rsv_status rsv__interp_init(rsv__interp *in, rsv__error *err, const rsv__index *ix,
                            const rsv_field_params *p)
{
    memset(in, 0, sizeof *in);
    RSV__FAIL_IF(!(p->radius > 0) || !isfinite(p->radius), err, RSV_ERR_ARGUMENT,
                 "INTERPOLATION_RADIUS must be a positive number (got %g)", p->radius);
    RSV__FAIL_IF(p->method != RSV_INTERP_IDW && p->method != RSV_INTERP_KRIGING, err,
                 RSV_ERR_ARGUMENT, "unknown interpolation method %d", (int)p->method);
    RSV__FAIL_IF(!(p->power > 0) || !isfinite(p->power) || p->power > 64, err, RSV_ERR_ARGUMENT,
                 "the IDW power must be in (0, 64] (got %g)", p->power);
    RSV__FAIL_IF(p->kriging_max < 1 || p->kriging_max > RSV_KRIGING_MAX, err, RSV_ERR_ARGUMENT,
                 "the kriging neighbour cap must be 1 to %d (got %d)", RSV_KRIGING_MAX,
                 p->kriging_max);
    RSV__FAIL_IF(!(p->variogram_radius >= 0) || !isfinite(p->variogram_radius), err,
                 RSV_ERR_ARGUMENT, "VARIOGRAM_RADIUS must be >= 0 (got %g)", p->variogram_radius);
    RSV__FAIL_IF(p->leaf_mode && p->index != RSV_INDEX_OCTREE, err, RSV_ERR_ARGUMENT,
                 "NEIGHBOUR_MODE=0 (leaf neighbours) needs the octree (DATA_STRUCTURE=0, "
                 "--index octree)");
    const double *a = p->aniso;
    double scale = 0;
    for (int i = 0; i < 9; i++) {
        RSV__FAIL_IF(!isfinite(a[i]), err, RSV_ERR_ARGUMENT,
                     "ANISO_MATRIX entry a%d%d is not a finite number", i / 3 + 1, i % 3 + 1);
        scale = fmax(scale, fabs(a[i]));
    }
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            RSV__FAIL_IF(fabs(a[3 * i + j] - a[3 * j + i]) > 1e-12 * scale, err, RSV_ERR_ARGUMENT,
                         "ANISO_MATRIX is not symmetric: a%d%d = %g but a%d%d = %g", i + 1, j + 1,
                         a[3 * i + j], j + 1, i + 1, a[3 * j + i]);
    double pivot = 0;
    int bad = cholesky_fails(a, &pivot);
    RSV__FAIL_IF(bad, err, RSV_ERR_ARGUMENT,
                 "ANISO_MATRIX is not positive definite (Cholesky pivot %d is %g)", bad, pivot);
    in->ix = ix;
    in->method = p->method;
    in->r = p->radius;
    in->r2 = p->radius * p->radius;
    in->power = p->power;
    in->power_kind = p->power == 1 ? 1 : p->power == 2 ? 2 : 0;
    const double upper[6] = {a[0], a[1], a[2], a[4], a[5], a[8]};
    memcpy(in->a, upper, sizeof upper);
    in->anisotropic = !(a[0] == 1 && a[4] == 1 && a[8] == 1 && a[1] == 0 && a[2] == 0 && a[5] == 0);
    in->variogram_r = p->variogram_radius > 0 ? p->variogram_radius : p->radius;
    in->kriging_max = p->kriging_max;
    in->leaf_mode = p->leaf_mode;
    in->simd = rsv__simd_best();
    return RSV_OK;
}

int rsv__simd_best(void)
{
#if RSV__HAVE_AVX512
    static atomic_int best = -1; /* threads that race here compute the same value */
    int b = atomic_load_explicit(&best, memory_order_relaxed);
    if (b < 0) {
        b = getenv("RSV_NO_AVX512") || !__builtin_cpu_supports("avx512f") ? RSV__SIMD_NONE
                                                                          : RSV__SIMD_AVX512;
        atomic_store_explicit(&best, b, memory_order_relaxed);
    }
    return b;
#else
    return RSV__SIMD_NONE;
#endif
}

const char *rsv_cpu_simd(void)
{
    if (rsv__simd_best() == RSV__SIMD_AVX512)
        return "AVX-512F";
    return RSV__HAVE_AVX512 ? "SSE2" : "portable"; /* x86-64's baseline, or another CPU's */
}

/* ---- IDW, streaming over the candidates --------------------------------------------- */

typedef struct idw_acc {
    const rsv__interp *in;
    const double *q;
    rsv__idw_sums sums;
    int test_radius; /* 0 in leaf mode: every sample of the block counts */
    float keep2;     /* the float pre-filter's bound (see rsv__prefilter_bound) */
    size_t tested;   /* candidates handed over by the index */
} idw_acc;

/* One candidate: the exact test of conventions §3, then IDW's accumulator (estimate.h). */
static inline void idw_candidate(idw_acc *acc, const rsv__index *ix, size_t i)
{
    const double *q = acc->q;
    const double dx = (double)ix->x[i] - q[0], dy = (double)ix->y[i] - q[1],
                 dz = (double)ix->z[i] - q[2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (acc->test_radius && !(d2 < acc->in->r2))
        return;
    rsv__idw_add(acc->in, &acc->sums, d2, dx, dy, dz, ix->v[i]);
}

#define PREFILTER_CHUNK 64
#define PREFILTER_PASS                                                                             \
    (PREFILTER_CHUNK + 16) /* room for a whole vector's store past the survivors */

/* The float pre-filter of the candidates [base, base + n), n <= PREFILTER_CHUNK: writes to
 * pass the offsets (from base), in order, of those not certainly farther than r from qf —
 * keep2 (rsv__prefilter_bound) has a margin that covers float rounding — and returns their
 * count. The exact double test on them decides. */
static inline unsigned prefilter(const rsv__index *ix, size_t base, size_t n, const float qf[3],
                                 float keep2, unsigned pass[PREFILTER_PASS])
{
    float d2f[PREFILTER_CHUNK];
    const float *x = ix->x + base, *y = ix->y + base, *z = ix->z + base;
    for (size_t i = 0; i < n; i++) { /* the compiler vectorises this */
        const float dx = x[i] - qf[0], dy = y[i] - qf[1], dz = z[i] - qf[2];
        d2f[i] = dx * dx + dy * dy + dz * dz;
    }
    /* the survivors gathered without a branch (few pass: a branch per candidate mispredicts) */
    unsigned m = 0;
    for (size_t i = 0; i < n; i++) {
        pass[m] = (unsigned)i;
        m += d2f[i] < keep2;
    }
    return m;
}

#if RSV__HAVE_AVX512
/* prefilter, 16 candidates a vector (AVX-512F, chosen at run time): the same float
 * operations (no fused multiply-add: -ffp-contract=off), the last vector masked (no scalar
 * tail), the survivors' offsets compressed out of the compare mask. The same survivors. */
__attribute__((target("avx512f"))) static inline unsigned
prefilter_avx512(const rsv__index *ix, size_t base, size_t n, const float qf[3], float keep2,
                 unsigned pass[PREFILTER_PASS])
{
    const __m512 qx = _mm512_set1_ps(qf[0]), qy = _mm512_set1_ps(qf[1]), qz = _mm512_set1_ps(qf[2]),
                 bound = _mm512_set1_ps(keep2);
    const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
    unsigned m = 0;
    for (size_t off = 0; off < n; off += 16) {
        const size_t left = n - off;
        const __mmask16 live = left >= 16 ? (__mmask16)0xFFFF : (__mmask16)((1u << left) - 1);
        const size_t i = base + off;
        const __m512 dx = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, ix->x + i), qx);
        const __m512 dy = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, ix->y + i), qy);
        const __m512 dz = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, ix->z + i), qz);
        const __m512 d2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
                                        _mm512_mul_ps(dz, dz));
        const __mmask16 near = _mm512_mask_cmp_ps_mask(live, d2, bound, _CMP_LT_OQ);
        /* compressed in a register, then stored whole (a compress to memory is microcoded on
         * some cores); the lanes past the survivors are overwritten or ignored */
        _mm512_storeu_si512(
            pass + m,
            _mm512_maskz_compress_epi32(near, _mm512_add_epi32(lane, _mm512_set1_epi32((int)off))));
        m += (unsigned)__builtin_popcount(near);
    }
    return m;
}
#endif

/* The candidates of a block: the pre-filter, then the exact test and weight of conventions §3 on
 * the survivors (every candidate in leaf mode, which has no radius). */
#define IDW_VISIT(name, filter, attr)                                                              \
    attr static void name(void *ctx, size_t start, size_t count)                                   \
    {                                                                                              \
        /* a local copy, so the sums stay in registers (the intensity loads could alias them) */   \
        idw_acc local = *(idw_acc *)ctx, *acc = &local;                                            \
        const rsv__index *ix = acc->in->ix;                                                        \
        acc->tested += count;                                                                      \
        if (!acc->test_radius) {                                                                   \
            for (size_t i = start; i < start + count; i++)                                         \
                idw_candidate(acc, ix, i);                                                         \
        } else {                                                                                   \
            const float qf[3] = {(float)acc->q[0], (float)acc->q[1], (float)acc->q[2]};            \
            unsigned pass[PREFILTER_PASS];                                                         \
            for (size_t base = start; base < start + count; base += PREFILTER_CHUNK) {             \
                const size_t n = start + count - base < PREFILTER_CHUNK ? start + count - base     \
                                                                        : PREFILTER_CHUNK;         \
                const unsigned m = filter(ix, base, n, qf, acc->keep2, pass);                      \
                for (unsigned k = 0; k < m; k++)                                                   \
                    idw_candidate(acc, ix, base + pass[k]);                                        \
            }                                                                                      \
        }                                                                                          \
        *(idw_acc *)ctx = local;                                                                   \
    }

IDW_VISIT(idw_visit, prefilter, )
#if RSV__HAVE_AVX512
IDW_VISIT(idw_visit_avx512, prefilter_avx512, __attribute__((target("avx512f"))))
#endif

static double idw_stream(const rsv__interp *in, rsv__scratch *s, const double q[3],
                         uint32_t *neighbours)
{
    idw_acc acc = {.in = in, .q = q, .test_radius = !in->leaf_mode};
    if (in->leaf_mode) {
        size_t start, count;
        if (rsv__index_leaf(in->ix, q, &start, &count))
            idw_visit(&acc, start, count);
    } else {
        acc.keep2 = rsv__prefilter_bound(in->r, in->ix->coord_max, q);
        rsv__index_candidates_cached(in->ix, q, in->r, s ? &s->blocks : NULL,
#if RSV__HAVE_AVX512
                                     in->simd == RSV__SIMD_AVX512 ? idw_visit_avx512 :
#endif
                                                                  idw_visit,
                                     &acc);
    }
    if (s) {
        s->tested += acc.tested;
        s->within += acc.sums.count;
    }
    *neighbours = acc.sums.count;
    return rsv__idw_value(&acc.sums);
}

/* ---- gathering (kriging, median) ---------------------------------------------------- */

typedef struct gather_acc {
    const rsv__interp *in;
    rsv__scratch *s;
    const double *q;
    size_t count, tested;
    int failed, test_radius;
    float keep2; /* the pre-filter's bound, as in idw_acc */
} gather_acc;

static int grow(rsv__scratch *s, size_t need)
{
    if (need <= s->capacity)
        return 0;
    size_t cap = s->capacity ? s->capacity : 256;
    while (cap < need)
        cap *= 2;
    double **arrays[5] = {&s->d2, &s->px, &s->py, &s->pz, &s->v};
    for (int a = 0; a < 5; a++) {
        double *p = realloc(*arrays[a], cap * sizeof(double));
        if (!p)
            return -1;
        *arrays[a] = p;
    }
    uint32_t *o = realloc(s->order, cap * sizeof *o);
    if (!o)
        return -1;
    s->order = o;
    s->capacity = cap;
    return 0;
}

static inline void gather_one(gather_acc *g, const rsv__index *ix, size_t i, double d2)
{
    rsv__scratch *s = g->s;
    s->d2[g->count] = d2;
    s->px[g->count] = ix->x[i];
    s->py[g->count] = ix->y[i];
    s->pz[g->count] = ix->z[i];
    s->v[g->count] = ix->v[i];
    s->order[g->count] = (uint32_t)i;
    g->count++;
}

static void gather_visit(void *ctx, size_t start, size_t count)
{
    gather_acc *g = ctx;
    const rsv__index *ix = g->in->ix;
    g->tested += count;
    if (g->failed || grow(g->s, g->count + count) != 0) {
        g->failed = 1;
        return;
    }
    if (!g->test_radius) {
        for (size_t i = start; i < start + count; i++)
            gather_one(g, ix, i, rsv__dist2(ix->x[i], ix->y[i], ix->z[i], g->q));
        return;
    }
    /* the pre-filter of idw_visit, then the exact test on its survivors (in order) */
    const float qf[3] = {(float)g->q[0], (float)g->q[1], (float)g->q[2]};
    unsigned pass[PREFILTER_PASS];
    for (size_t base = start; base < start + count; base += PREFILTER_CHUNK) {
        const size_t n = start + count - base < PREFILTER_CHUNK ? start + count - base
                                                                : PREFILTER_CHUNK;
        const unsigned m =
#if RSV__HAVE_AVX512
            g->in->simd == RSV__SIMD_AVX512 ? prefilter_avx512(ix, base, n, qf, g->keep2, pass) :
#endif
                                            prefilter(ix, base, n, qf, g->keep2, pass);
        for (unsigned k = 0; k < m; k++) {
            const size_t i = base + pass[k];
            const double d2 = rsv__dist2(ix->x[i], ix->y[i], ix->z[i], g->q);
            if (d2 < g->in->r2)
                gather_one(g, ix, i, d2);
        }
    }
}

size_t rsv__gather(const rsv__interp *in, rsv__scratch *s, const double q[3])
{
    gather_acc g = {.in = in,
                    .s = s,
                    .q = q,
                    .test_radius = !in->leaf_mode,
                    .keep2 = rsv__prefilter_bound(in->r, in->ix->coord_max, q)};
    if (in->leaf_mode) {
        size_t start, count;
        if (rsv__index_leaf(in->ix, q, &start, &count))
            gather_visit(&g, start, count);
    } else {
        rsv__index_candidates(in->ix, q, in->r, gather_visit, &g);
    }
    s->tested += g.tested;
    s->within += g.count;
    return g.failed ? SIZE_MAX : g.count;
}

/* IDW over gathered neighbours (the kriging fallback). */
static double idw_gathered(const rsv__interp *in, const rsv__scratch *s, size_t count,
                           const double q[3])
{
    rsv__idw_sums sums = {0};
    for (size_t i = 0; i < count; i++)
        rsv__idw_add(in, &sums, s->d2[i], s->px[i] - q[0], s->py[i] - q[1], s->pz[i] - q[2],
                     s->v[i]);
    return rsv__idw_value(&sums);
}

double rsv__estimate(const rsv__interp *in, rsv__scratch *s, const double q[3],
                     uint32_t *neighbours, int *fallback)
{
    *fallback = 0;
    if (in->method == RSV_INTERP_IDW)
        return idw_stream(in, s, q, neighbours);
    size_t count = rsv__gather(in, s, q);
    if (count == SIZE_MAX) { /* out of memory for this point's neighbours: use IDW */
        *fallback = 1;
        return idw_stream(in, s, q, neighbours);
    }
    const size_t used = count < (size_t)in->kriging_max ? count : (size_t)in->kriging_max;
    *neighbours = (uint32_t)used;
    if (count == 0)
        return 0.0;
    if (count == 1)
        return s->v[0];
    double value;
    if (rsv__kriging(in, s, count, q, &value))
        return value;
    *fallback = 1;
    return idw_gathered(in, s, used, q);
}
