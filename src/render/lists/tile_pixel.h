/* tile_pixel.h — one pixel of the image-order path (part of tile_parts.h): the estimate at
 * a point from the window of the pixel's list within r (interp/estimate.h's weight and lane
 * sums), exact skipping's marks of the points near a bright sample, and the pixel's march
 * over its list (ray/composite.h's compositing). */
#ifndef RSV__LISTS_AVX512
#error "define RSV__LISTS_AVX512 (0 or 1) before including this file (tile.c, tile_avx512.c)"
#endif

/* ---- one pixel --------------------------------------------------------------------------- */

/* What one estimate needs of the pixel's list and the field. */
typedef struct window {
    const double *t, *h2;
    const float *v;
    size_t first, lo, end; /* the list, and its entries not yet passed by: [lo, end) */
    double r, r2, margin;
    int power_kind; /* rsv__idw_single_kind */
    double power;
} window;

/* The first entry to test for the point at t, in whole vectors of LANES from the list's
 * first entry, so that entry i always sums in lane (i - first) % LANES and the estimate does
 * not depend on which points came before. The entries before lo (or at or below t - r: lo
 * moves past them) are neighbours of no point from here on; those the first vector holds
 * below lo are tested and fail. The scan ends before the first vector whose first entry
 * lies at or beyond t + r + margin: no entry after it lies within r. */
static inline size_t window_start(window *wn, double t)
{
    size_t k = wn->lo;
    while (k < wn->end && wn->t[k] <= t - wn->r)
        k++;
    wn->lo = k;
    return wn->first + ((k - wn->first) & ~(size_t)(LANES - 1));
}

/* The estimate at ray parameter t, portable C. */
static double estimate_c(window *wn, double t, uint32_t *nb, uint64_t *tested)
{
    const size_t k0 = window_start(wn, t);
    const double stop = t + wn->r + wn->margin;
    rsv__idw_lanes a = {{0}, {0}, 0, 0, 0};
    size_t base = k0;
    for (; base < wn->end && wn->t[base] < stop; base += LANES) {
        /* the lanes within r gathered without a branch (about half are), then weighted */
        double d2s[LANES];
        int near[LANES], m = 0;
        const int lanes = wn->end - base < LANES ? (int)(wn->end - base) : LANES;
        for (int l = 0; l < lanes; l++) {
            const double dt = wn->t[base + (size_t)l] - t;
            d2s[l] = wn->h2[base + (size_t)l] + dt * dt;
            near[m] = l;
            m += d2s[l] < wn->r2;
        }
        a.count += (uint32_t)m;
        for (int n = 0; n < m; n++) {
            const int l = near[n];
            const float v = wn->v[base + (size_t)l];
            if (d2s[l] == 0) { /* rare */
                a.zeros++;
                a.sz += v;
                continue;
            }
            const double w = rsv__idw_weight_single(wn->power_kind, wn->power, d2s[l]);
            a.sw[l] += w;
            a.swv[l] += w * (double)v;
        }
    }
    *tested += (base < wn->end ? base : wn->end) - k0;
    *nb = a.count;
    return rsv__idw_lanes_value(&a);
}

#if RSV__LISTS_AVX512
/* estimate_c, LANES entries a vector (AVX-512F): the same operations lane by lane, so the
 * same sums bit for bit. Powers 1 and 2 only (the others use estimate_c). */
__attribute__((target("avx512f"))) static double estimate_avx512(window *wn, double t, uint32_t *nb,
                                                                 uint64_t *tested)
{
    const size_t k0 = window_start(wn, t), end = wn->end;
    const double *restrict ts = wn->t, *restrict h2s = wn->h2;
    const float *restrict vs = wn->v;
    const int power_kind = wn->power_kind;
    const double stop = t + wn->r + wn->margin;
    const __m512d T = _mm512_set1_pd(t), R2 = _mm512_set1_pd(wn->r2), Z = _mm512_setzero_pd();
    const __m256 ONE = _mm256_set1_ps(1.0f), TINY = _mm256_set1_ps(FLT_MIN);
    __m512d sw = Z, swv = Z;
    rsv__idw_lanes a = {{0}, {0}, 0, 0, 0};
    size_t base = k0;
    /* whole vectors, aligned (build_tile completes the list's last one with t = +inf); no
     * branch on a vector with no lane within r (a mispredicted one costs more than its
     * weights) */
    const size_t end8 = (end + LANES - 1) & ~(size_t)(LANES - 1);
    for (; base < end8 && ts[base] < stop; base += LANES) {
        const __m512d dt = _mm512_sub_pd(_mm512_load_pd(ts + base), T);
        const __m512d d2 = _mm512_add_pd(_mm512_load_pd(h2s + base), _mm512_mul_pd(dt, dt));
        const __mmask8 in = _mm512_cmp_pd_mask(d2, R2, _CMP_LT_OQ);
        const __mmask8 zero = _mm512_mask_cmp_pd_mask(in, d2, Z, _CMP_EQ_OQ);
        a.count += (uint32_t)__builtin_popcount(in);
        if (__builtin_expect(zero != 0, 0)) /* a neighbour at distance 0: in order, as estimate_c */
            for (int l = 0; l < LANES; l++)
                if (zero >> l & 1) {
                    a.zeros++;
                    a.sz += vs[base + (size_t)l];
                }
        const __m256 f = _mm256_max_ps(_mm512_cvtpd_ps(d2), TINY);
        const __m256 w = power_kind == 1 ? _mm256_div_ps(ONE, _mm256_sqrt_ps(f))
                                         : _mm256_div_ps(ONE, f);
        const __m512d wd = _mm512_cvtps_pd(w);
        const __m512d v = _mm512_cvtps_pd(_mm256_load_ps(vs + base));
        const __mmask8 add = in & (__mmask8)~zero;
        sw = _mm512_mask_add_pd(sw, add, sw, wd);
        swv = _mm512_mask_add_pd(swv, add, swv, _mm512_mul_pd(wd, v));
    }
    _mm512_storeu_pd(a.sw, sw);
    _mm512_storeu_pd(a.swv, swv);
    *tested += (base < end ? base : end) - k0;
    *nb = a.count;
    return rsv__idw_lanes_value(&a);
}
#endif

/* The t-intervals within r of the entries [0, n) of a list (t0 the ray's start) brighter
 * than `clear`, in their order: [lo[m], hi[m]] = t_s -+ (sqrt(r^2 - h2) + a margin far
 * beyond the estimate's own test's rounding). Returns m, their number; lo and hi have room
 * for n rounded up to a vector. */
#define MARK_CHUNK 64
static inline size_t bright_intervals_c(const double *ts, const double *h2, const float *v,
                                        size_t n, double clear, double r, double t0, double *lo,
                                        double *hi)
{
    const double r2 = r * r, m = 1e-9 * r;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) { /* every one written, those above clear kept */
        const double hw = sqrt(r2 - h2[i]) + m + 1e-14 * (fabs(ts[i]) + fabs(t0));
        lo[k] = ts[i] - hw;
        hi[k] = ts[i] + hw;
        k += v[i] > clear;
    }
    return k;
}

#if RSV__LISTS_AVX512
/* bright_intervals_c, 8 entries a vector: the same operations. */
__attribute__((target("avx512f"))) static size_t
bright_intervals_avx512(const double *ts, const double *h2, const float *v, size_t n, double clear,
                        double r, double t0, double *lo, double *hi)
{
    const __m512d R2 = _mm512_set1_pd(r * r), M = _mm512_set1_pd(1e-9 * r),
                  E = _mm512_set1_pd(1e-14), T0 = _mm512_set1_pd(fabs(t0)),
                  C = _mm512_set1_pd(clear);
    size_t k = 0;
    for (size_t i = 0; i < n; i += 8) {
        const __mmask8 live = n - i >= 8 ? (__mmask8)0xFF : (__mmask8)((1u << (n - i)) - 1);
        const __m512d val = _mm512_cvtps_pd(
            _mm512_castps512_ps256(_mm512_maskz_loadu_ps((__mmask16)live, v + i)));
        const __mmask8 keep = _mm512_mask_cmp_pd_mask(live, val, C, _CMP_GT_OQ);
        if (!keep)
            continue;
        const __m512d t = _mm512_maskz_loadu_pd(keep, ts + i);
        const __m512d hw = _mm512_add_pd(
            _mm512_add_pd(_mm512_sqrt_pd(_mm512_sub_pd(R2, _mm512_maskz_loadu_pd(keep, h2 + i))),
                          M),
            _mm512_mul_pd(E, _mm512_add_pd(_mm512_abs_pd(t), T0)));
        _mm512_storeu_pd(lo + k, _mm512_maskz_compress_pd(keep, _mm512_sub_pd(t, hw)));
        _mm512_storeu_pd(hi + k, _mm512_maskz_compress_pd(keep, _mm512_add_pd(t, hw)));
        k += (size_t)__builtin_popcount(keep);
    }
    return k;
}
#endif

/* Counts the lattice points of [a, b] (a t-interval) in diff[]: + 1 at the first, - 1 after
 * the last, and widens [*lo, *hi] to them. */
static inline void count_run(double a, double b, const rsv__ray *ray, int npts, int32_t *diff,
                             int *lo, int *hi)
{
    double x0 = (a - ray->t0) * ray->inv_step, x1 = (b - ray->t0) * ray->inv_step;
    x0 = x0 < 0 ? 0 : x0;
    x1 = x1 > npts - 1 ? npts - 1 : x1;
    x1 = x1 < -1 ? -1 : x1; /* (a sample behind the ray's start) */
    x0 = x0 > npts ? npts : x0;
    const int ka = iceil(x0), kb = ifloor(x1);
    if (ka > kb)
        return;
    diff[ka]++;
    diff[kb + 1]--;
    *lo = ka < *lo ? ka : *lo;
    *hi = kb > *hi ? kb : *hi;
}

/* Counts in diff[] where the runs of lattice points within r of a sample brighter than
 * `clear` begin (+1) and end (-1 after the last): the only points whose estimate can be above
 * it, as an IDW estimate is a weighted mean. A point k is within r of the sample (t_s, h2) if
 * |t_s - t_k| < sqrt(r^2 - h2); the interval is widened by a margin far beyond that and the
 * estimate's own test's rounding, so it holds every point the estimate finds the sample
 * near (and, but for a rounding's chance, no more). Overlapping intervals are merged (the
 * entries come nearly in order along the ray) and each union's points counted once: the
 * points of a union are those of its intervals. [*lo, *hi] gets the points counted (empty:
 * lo > hi). */
TILE_PART void mark_needed(const lists_tile *tb, int p, const rsv__ray *ray, int npts, double r,
                           double clear, int32_t *diff, int *lo, int *hi)
{
    double a = 1, b = 0;                             /* the union being merged (none while a > b) */
    double ilo[MARK_CHUNK + 8], ihi[MARK_CHUNK + 8]; /* (a vector's slack) */
    *lo = npts;
    *hi = -1;
    for (uint32_t q = tb->start[p]; q < tb->fill[p]; q += MARK_CHUNK) {
        const size_t n = tb->fill[p] - q < MARK_CHUNK ? tb->fill[p] - q : MARK_CHUNK;
        const size_t m =
#if RSV__LISTS_AVX512
            bright_intervals_avx512(tb->t + q, tb->h2 + q, tb->v + q, n, clear, r, ray->t0, ilo,
                                    ihi);
#else
            bright_intervals_c(tb->t + q, tb->h2 + q, tb->v + q, n, clear, r, ray->t0, ilo, ihi);
#endif
        for (size_t i = 0; i < m; i++) {
            if (ilo[i] <= b && ihi[i] >= a) { /* overlaps: the usual case */
                a = ilo[i] < a ? ilo[i] : a;
                b = ihi[i] > b ? ihi[i] : b;
                continue;
            }
            if (a <= b)
                count_run(a, b, ray, npts, diff, lo, hi);
            a = ilo[i];
            b = ihi[i];
        }
    }
    if (a <= b)
        count_run(a, b, ray, npts, diff, lo, hi);
}

#define BATCH 8 /* march_pixel's estimates before their compositing */

/* Marches the ray of the tile's pixel p (which meets the bounds) over its list: out as
 * rsv__march's. Returns -1 out of memory. */
TILE_PART int march_pixel(const rsv_renderer *r, lists_tile *tb, int p, int all, double clear,
                          double margin, int simd, const rsv__tf_lut *lut, double out[4],
                          rsv__ray_counts *st)
{
    const rsv__interp *in = &r->field->in;
    const rsv__compositing *comp = &r->comp;
    rsv__ray ray; /* what mark_needed and the points need of it */
    rsv__ray_acc acc;
    ray.t0 = tb->t0[p];
    ray.step = r->step;
    ray.inv_step = 1.0 / r->step;
    rsv__ray_acc_init(&acc);
    const int npts = tb->npts[p];
    window wn = {tb->t,       tb->h2, tb->v,  tb->start[p], tb->start[p],
                 tb->fill[p], in->r,  in->r2, margin,       rsv__idw_single_kind(in),
                 in->power};
    int lo = 0, hi = npts - 1;
    if (!all) {
        if (tb->diff_cap < (size_t)npts + 2) { /* new counts start at zero */
            const size_t had = tb->diff_cap;
            if (grow(&tb->diff, &tb->diff_cap, (size_t)npts + 2, sizeof *tb->diff))
                return -1;
            memset(tb->diff + had, 0, (tb->diff_cap - had) * sizeof *tb->diff);
        }
        mark_needed(tb, p, &ray, npts, in->r, clear, tb->diff, &lo, &hi);
    }
    int k = 0; /* the first point not yet passed */
    int ended = 0, depth = 0;
    /* the points to estimate, BATCH at a time, then composited in order: the estimates of a
     * batch overlap in the processor (each one's sums, division and colour no longer wait for
     * the one before); those after a ray's end are dropped uncounted */
    for (int a = lo; a <= hi && !ended;) {
        int at[BATCH], m = 0;
        double val[BATCH];
        uint32_t nb[BATCH];
        uint64_t tested[BATCH];
        for (; a <= hi && m < BATCH; a++) {
            if (!all && (depth += tb->diff[a]) <= 0)
                continue;
            tested[m] = 0;
            val[m] =
#if RSV__LISTS_AVX512
                simd ? estimate_avx512(&wn, ray.t0 + a * ray.step, &nb[m], &tested[m]) :
#endif
                     estimate_c(&wn, ray.t0 + a * ray.step, &nb[m], &tested[m]);
            at[m++] = a;
        }
        for (int q = 0; q < m && !ended; q++) {
            if (at[q] > k)
                rsv__ray_pass(&acc, &st->skipped, (uint64_t)(at[q] - k));
            st->estimates++;
            st->neighbours += nb[q];
            st->candidates += tested[q];
            k = at[q] + 1;
            if ((lut ? rsv__ray_add_value_lut(comp, lut, &acc, val[q])
                     : rsv__ray_add_value(comp, &acc, val[q], nb[q])) == 0) {
                st->terminated++;
                ended = 1;
            }
        }
    }
    (void)simd;
    if (!all && lo <= hi) /* the counts end at hi + 1: zero again for the next pixel */
        memset(tb->diff + lo, 0, (size_t)(hi - lo + 2) * sizeof *tb->diff);
    if (!ended && npts > k)
        rsv__ray_pass(&acc, &st->skipped, (uint64_t)(npts - k));
    rsv__ray_result(comp, &acc, out);
    return 0;
}
