/* tile_parts.h — one tile's work in the image-order path: its rays, its lists (the samples
 * of each pixel, ordered by t), and each pixel's march over its list (exact skipping's
 * marks, the estimates, the compositing: ray/ and interp/estimate.h). TILE_PART functions
 * inlined into the tile function of the file that includes this one: tile.c (portable) and
 * tile_avx512.c (AVX-512F, with RSV__LISTS_AVX512 1: its vector kernels too). */
#ifndef RSV__LISTS_AVX512
#error "define RSV__LISTS_AVX512 (0 or 1) before including tile_parts.h"
#endif

/* ---- one tile ---------------------------------------------------------------------------- */

/* floor and ceil of |x| < 2^31 by truncation (no SSE4.1 in the baseline, and no call) */
static inline int ifloor(double x)
{
    const int i = (int)x;
    return i - (x < i);
}
static inline int iceil(double x)
{
    const int i = (int)x;
    return i + (x > i);
}

/* The second pass of build_tile: each span's pixels get the sample in their lists when its
 * ray passes within r of it (h2 < r^2; t <= 0 would put it farther than |w| >= 4 r from the
 * ray's points), counted in nbright too when v > clear. */
TILE_PART void fill_pass(const lists_samples *s, lists_tile *tb, size_t spans, const double e[3],
                         double r2, double clear)
{
    const lists_sample *restrict sm = s->sm;
    double *restrict ot = tb->t, *restrict oh2 = tb->h2;
    float *restrict ov = tb->v;
    uint32_t *restrict fill = tb->fill, *restrict nbright = tb->nbright;
    for (size_t q = 0; q < spans; q++) {
        const disc_span sp = tb->span[q];
        const lists_sample *c = &sm[SPAN_K(sp)];
        const double w0 = c->x - e[0], w1 = c->y - e[1], w2 = c->z - e[2];
        const float v = c->v;
        const int row = SPAN_J(sp) * LT, b = SPAN_B(sp);
        const uint32_t bright = v > clear;
        for (int i = SPAN_A(sp); i <= b; i++) {
            const int p = row + i;
            const double d0 = tb->dx[p], d1 = tb->dy[p], d2 = tb->dz[p];
            const double t = w0 * d0 + w1 * d1 + w2 * d2;
            const double ex = w0 - t * d0, ey = w1 - t * d1, ez = w2 - t * d2;
            const double h2 = ex * ex + ey * ey + ez * ez;
            if (!(h2 < r2) || !(t > 0))
                continue;
            const uint32_t at = fill[p]++;
            ot[at] = t;
            oh2[at] = h2;
            ov[at] = v;
            nbright[p] += bright;
        }
    }
}


/* The ray of level pixel (i, j) (image pixel (i stride, j stride)) into the tile's slot p:
 * its direction, entry and lattice points, as rsv__ray_begin and rsv__ray_end give them. */
static void ray_c(const rsv_renderer *r, int stride, int i, int j, lists_tile *tb, int p)
{
    double d[3];
    rsv__ray ray;
    rsv__ray_dir(&r->cam, i * stride, j * stride, d);
    tb->dx[p] = d[0];
    tb->dy[p] = d[1];
    tb->dz[p] = d[2];
    if (!rsv__ray_begin_dir(d, r->cam.eye, r->lo, r->hi, r->step, &ray)) {
        tb->npts[p] = -1;
        return;
    }
    tb->t0[p] = ray.t0;
    tb->npts[p] = (int32_t)rsv__ray_end(&ray, 0, INFINITY);
}

#if RSV__LISTS_AVX512
/* ray_c for the 8 pixels (i .. i + 7, j), AVX-512F: the same operations lane by lane (the
 * ternaries of rsv__normalize and rsv__slab_inv as masked blends), so the same values; a
 * lane with a direction not finite or an axis it runs along (d = 0), or whose point count
 * needs more than 4 steps back, is done by ray_c. */
__attribute__((target("avx512f"))) static void rays_avx512(const rsv_renderer *r, int stride, int i,
                                                           int j, lists_tile *tb, int p)
{
    const rsv__camera *c = &r->cam;
    const __m512d ONE = _mm512_set1_pd(1.0), TWO = _mm512_set1_pd(2.0), ZERO = _mm512_setzero_pd();
    double cols[8];
    for (int l = 0; l < 8; l++)
        cols[l] = (i + l) * stride;
    const __m512d I = _mm512_loadu_pd(cols);
    /* x = (2 (i + 0.5) / W - 1) a, y = 1 - 2 (j + 0.5) / H */
    const __m512d twice = _mm512_mul_pd(TWO, _mm512_add_pd(I, _mm512_set1_pd(0.5)));
    const __m512d x = _mm512_mul_pd(_mm512_sub_pd(_mm512_div_pd(twice, _mm512_set1_pd(c->width)),
                                                  ONE),
                                    _mm512_set1_pd(c->aspect));
    const double y = 1.0 - 2.0 * (j * stride + 0.5) / c->height;
    const __m512d Y = _mm512_set1_pd(y), TH = _mm512_set1_pd(c->tan_half);
    __m512d d[3];
    for (int a = 0; a < 3; a++)
        d[a] = _mm512_add_pd(
            _mm512_set1_pd(c->f[a]),
            _mm512_mul_pd(TH, _mm512_add_pd(_mm512_mul_pd(x, _mm512_set1_pd(c->r[a])),
                                            _mm512_mul_pd(Y, _mm512_set1_pd(c->u[a])))));
    /* rsv__normalize: by the largest component, then by the length */
    const __m512d a0 = _mm512_abs_pd(d[0]), a1 = _mm512_abs_pd(d[1]), a2 = _mm512_abs_pd(d[2]);
    __mmask8 odd = (__mmask8) ~(_mm512_cmp_pd_mask(a0, _mm512_set1_pd(INFINITY), _CMP_LT_OQ) &
                                _mm512_cmp_pd_mask(a1, _mm512_set1_pd(INFINITY), _CMP_LT_OQ) &
                                _mm512_cmp_pd_mask(a2, _mm512_set1_pd(INFINITY), _CMP_LT_OQ));
    __m512d m = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a0, a1, _CMP_GT_OQ), a1, a0);
    m = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a2, m, _CMP_GT_OQ), m, a2);
    odd |= (__mmask8)~_mm512_cmp_pd_mask(m, ZERO, _CMP_GT_OQ);
    for (int a = 0; a < 3; a++)
        d[a] = _mm512_div_pd(d[a], m);
    const __m512d n = _mm512_sqrt_pd(
        _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(d[0], d[0]), _mm512_mul_pd(d[1], d[1])),
                      _mm512_mul_pd(d[2], d[2])));
    for (int a = 0; a < 3; a++)
        d[a] = _mm512_div_pd(d[a], n);
    _mm512_storeu_pd(tb->dx + p, d[0]);
    _mm512_storeu_pd(tb->dy + p, d[1]);
    _mm512_storeu_pd(tb->dz + p, d[2]);
    /* rsv__slab_inv against the bounds, from the eye */
    __m512d tn = _mm512_set1_pd(-INFINITY), tf = _mm512_set1_pd(INFINITY);
    for (int a = 0; a < 3; a++) {
        odd |= _mm512_cmp_pd_mask(d[a], ZERO, _CMP_EQ_OQ);
        const __m512d inv = _mm512_div_pd(ONE, d[a]), o = _mm512_set1_pd(c->eye[a]);
        __m512d ta = _mm512_mul_pd(_mm512_sub_pd(_mm512_set1_pd(r->lo[a]), o), inv);
        __m512d tb2 = _mm512_mul_pd(_mm512_sub_pd(_mm512_set1_pd(r->hi[a]), o), inv);
        const __mmask8 swap = _mm512_cmp_pd_mask(ta, tb2, _CMP_GT_OQ);
        const __m512d lo = _mm512_mask_blend_pd(swap, ta, tb2),
                      hi = _mm512_mask_blend_pd(swap, tb2, ta);
        tn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(lo, tn, _CMP_GT_OQ), tn, lo);
        tf = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(hi, tf, _CMP_LT_OQ), tf, hi);
    }
    tn = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(tn, ZERO, _CMP_LT_OQ), tn, ZERO);
    const __mmask8 hit = _mm512_cmp_pd_mask(tn, tf, _CMP_LE_OQ);
    /* rsv__ray_end(ray, 0, INFINITY): from floor((t1 - t0) / step) + 2 back to the last point
     * with t0 + (k - 1) step <= t1 */
    const __m512d step = _mm512_set1_pd(r->step);
    __m512d k = _mm512_add_pd(_mm512_roundscale_pd(_mm512_div_pd(_mm512_sub_pd(tf, tn), step),
                                                   _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC),
                              TWO);
    __mmask8 back = hit;
    for (int it = 0; it < 4 && back; it++) {
        const __m512d last = _mm512_add_pd(tn, _mm512_mul_pd(_mm512_sub_pd(k, ONE), step));
        back &= _mm512_cmp_pd_mask(k, ZERO, _CMP_GT_OQ) &
                (__mmask8)~_mm512_cmp_pd_mask(last, tf, _CMP_LE_OQ);
        k = _mm512_mask_sub_pd(k, back, k, ONE);
    }
    if (back) { /* one more step back would be needed: recomputed below */
        const __m512d last = _mm512_add_pd(tn, _mm512_mul_pd(_mm512_sub_pd(k, ONE), step));
        odd |= hit & _mm512_cmp_pd_mask(k, ZERO, _CMP_GT_OQ) &
               (__mmask8)~_mm512_cmp_pd_mask(last, tf, _CMP_LE_OQ);
    }
    _mm512_storeu_pd(tb->t0 + p, tn);
    int32_t kk[8];
    _mm256_storeu_si256((__m256i *)kk, _mm512_cvttpd_epi32(k));
    for (int l = 0; l < 8; l++)
        tb->npts[p + l] = hit >> l & 1 ? kk[l] : -1;
    for (int l = 0; l < 8; l++)
        if (odd >> l & 1)
            ray_c(r, stride, i + l, j, tb, p + l);
}
#endif

/* The first pass of build_tile: the rows of each item's disc within the tile (x0 .. x1 - 1,
 * y0 .. y1 - 1) as spans, and the slots each pixel's list may need, counted as differences
 * along tb->rows. Returns the spans' number, SIZE_MAX out of memory. `round`: floor and
 * ceil as instructions (SSE4.1), else by truncation: the same integers. */
TILE_PART size_t count_pass(const lists_sample *restrict sm, const uint32_t *items, size_t count,
                            double inv, int x0, int x1, int y0, int y1, lists_tile *tb, int round)
{
#define FLOOR(x) (round ? (int)floor(x) : ifloor(x))
#define CEIL(x) (round ? (int)ceil(x) : iceil(x))
    size_t spans = 0;
    for (size_t q = 0; q < count; q++) {
        const uint32_t k = items[q];
        if (q + 16 < count) /* the items are scattered over the samples: fetched ahead */
            __builtin_prefetch(&sm[items[q + 16]]);
        const double c = sm[k].pj * inv, rad = sm[k].rp * inv, rr = rad * rad, ci = sm[k].pi * inv;
        int j0 = CEIL(c - rad), j1 = FLOOR(c + rad);
        j0 = j0 < y0 ? y0 : j0;
        j1 = j1 > y1 - 1 ? y1 - 1 : j1;
        if (j0 > j1)
            continue;
        if (grow(&tb->span, &tb->span_cap, spans + (size_t)(j1 - j0 + 1), sizeof *tb->span))
            return SIZE_MAX;
        for (int j = j0; j <= j1; j++) {
            const double dy = j - c, h = rr - dy * dy;
            if (!(h >= 0))
                continue;
            const double hw = sqrt(h);
            int a = CEIL(ci - hw), b = FLOOR(ci + hw);
            a = a < x0 ? x0 : a;
            b = b > x1 - 1 ? x1 - 1 : b;
            if (a > b)
                continue;
            tb->span[spans++] = SPAN(k, j - y0, a - x0, b - x0);
            /* counted as differences along the row: + 1 at a, - 1 after b */
            int32_t *row = tb->rows[j - y0];
            row[a - x0]++;
            row[b - x0 + 1]--;
        }
    }
    return spans;
#undef FLOOR
#undef CEIL
}

/* Builds the lists of tile (tx, ty) from its samples items[0 .. count). Returns -1 out of
 * memory, 1 if they would hold more than LISTS_TILE_MAX entries (the view is marched). */
#define LISTS_TILE_MAX ((uint64_t)1 << 27) /* ~2.7 GB of a thread's lists */
TILE_PART int build_tile(const rsv_renderer *r, const lists_samples *s, const lists_level *lv,
                         const uint32_t *items, size_t count, int tx, int ty, double clear,
                         int simd, lists_tile *tb)
{
    const int x0 = tx * LT, y0 = ty * LT;
    const int x1 = x0 + LT < lv->W ? x0 + LT : lv->W;
    const int y1 = y0 + LT < lv->H ? y0 + LT : lv->H;
    const double r2 = r->field->in.r2, inv = lv->inv;
    const lists_sample *restrict sm = s->sm;
    uint32_t *restrict start = tb->start;
    if (count > LISTS_TILE_MAX) /* (so that no pixel's count below can overflow either) */
        return 1;
    if (count == 0 &&
        (x1 - 1 < lv->hit[0] || x0 > lv->hit[1] || y1 - 1 < lv->hit[2] || y0 > lv->hit[3])) {
        /* no sample, and every ray misses the bounds (level_hits): no list, no ray */
        for (int p = 0; p < LT * LT; p++)
            tb->npts[p] = -1;
        return 0;
    }
    memset(tb->rows, 0, sizeof tb->rows);
    memset(tb->nbright, 0, sizeof tb->nbright);
    start[0] = 0;
    /* the discs' rows within the tile, and the slots each pixel's list may need (floor and
     * ceil as instructions in tile_avx512) */
    const size_t spans = count_pass(sm, items, count, inv, x0, x1, y0, y1, tb, simd);
    if (spans == SIZE_MAX)
        return -1;
    /* the rows' differences into counts (start[p + 1]: pixel p's), then into offsets */
    for (int j = 0; j < LT; j++) {
        int32_t c = 0;
        for (int i = 0; i < LT; i++) {
            c += tb->rows[j][i];
            start[j * LT + i + 1] = (uint32_t)c;
        }
    }
    uint64_t sum = 0;                   /* (in 64 bits: a tile's lists are capped below) */
    for (int p = 0; p < LT * LT; p++) { /* each list starts at a whole vector (LANES) */
        sum += ((uint64_t)start[p + 1] + LANES - 1) & ~(uint64_t)(LANES - 1);
        start[p + 1] = (uint32_t)sum;
    }
    if (sum > LISTS_TILE_MAX)
        return 1;
    const size_t need = start[LT * LT];
    if (grow_aligned(&tb->t, &tb->cap, need, sizeof *tb->t) ||
        grow_aligned(&tb->h2, &tb->h2_cap, need, sizeof *tb->h2) ||
        grow_aligned(&tb->v, &tb->v_cap, need, sizeof *tb->v))
        return -1;
    memcpy(tb->fill, start, sizeof tb->fill);
    for (int j = y0; j < y1; j++) {
        int i = x0;
#if RSV__LISTS_AVX512
        if (simd)
            for (; i + 8 <= x1; i += 8)
                rays_avx512(r, lv->stride, i, j, tb, (j - y0) * LT + (i - x0));
#endif
        for (; i < x1; i++)
            ray_c(r, lv->stride, i, j, tb, (j - y0) * LT + (i - x0));
    }
    fill_pass(s, tb, spans, r->cam.eye, r2, clear);
    /* each list's last vector completed with entries no point is near (t = +inf), so that
     * the windows load whole vectors */
    for (int p = 0; p < LT * LT; p++)
        for (uint32_t q = tb->fill[p]; q & (LANES - 1); q++) {
            tb->t[q] = INFINITY;
            tb->h2[q] = 0;
            tb->v[q] = 0;
        }
    return 0;
}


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
static size_t bright_intervals_c(const double *ts, const double *h2, const float *v, size_t n,
                                 double clear, double r, double t0, double *lo, double *hi)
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
                           double clear, int simd, int32_t *diff, int *lo, int *hi)
{
    double a = 1, b = 0;                             /* the union being merged (none while a > b) */
    double ilo[MARK_CHUNK + 8], ihi[MARK_CHUNK + 8]; /* (a vector's slack) */
    *lo = npts;
    *hi = -1;
    for (uint32_t q = tb->start[p]; q < tb->fill[p]; q += MARK_CHUNK) {
        const size_t n = tb->fill[p] - q < MARK_CHUNK ? tb->fill[p] - q : MARK_CHUNK;
        const size_t m =
#if RSV__LISTS_AVX512
            simd ? bright_intervals_avx512(tb->t + q, tb->h2 + q, tb->v + q, n, clear, r, ray->t0,
                                           ilo, ihi)
                 :
#endif
                 bright_intervals_c(tb->t + q, tb->h2 + q, tb->v + q, n, clear, r, ray->t0, ilo,
                                    ihi);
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
    (void)simd;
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
        mark_needed(tb, p, &ray, npts, in->r, clear, in->simd == RSV__SIMD_AVX512, tb->diff, &lo,
                    &hi);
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


/* Builds tile t's lists and renders its pixels. Returns build_tile's status, or -1 out of
 * memory for a pixel's marks. `build_simd`: the lists built with AVX-512F. */
TILE_PART int tile_body(const rsv_renderer *r, const lists_samples *s, const tile_job *job, long t,
                        lists_tile *tb, rsv__ray_counts *mine, int build_simd)
{
    const lists_level *lv = job->lv;
    const int all = job->all, stride = lv->stride;
    const int tx = (int)(t % lv->tiles_x), ty = (int)(t / lv->tiles_x);
    const uint32_t *items = job->items + job->first[t];
    const int built = build_tile(r, s, lv, items, job->first[t + 1] - job->first[t], tx, ty,
                                 all ? INFINITY : job->clear, build_simd, tb);
    if (built)
        return built;
    const int x0 = tx * LT, y0 = ty * LT;
    for (int j = y0; j < y0 + LT && j < lv->H; j++)
        for (int i = x0; i < x0 + LT && i < lv->W; i++) {
            if (job->skip_coarser && i % 2 == 0 && j % 2 == 0)
                continue;
            const int p = (j - y0) * LT + (i - x0);
            uint8_t *px = job->rgba +
                          4 * ((size_t)(j * stride) * (size_t)r->p.width + (size_t)(i * stride));
            mine->rays++;
            if (tb->npts[p] < 0) { /* the ray misses the bounds */
                memcpy(px, job->missed, 4);
                continue;
            }
            if (!all && tb->nbright[p] == 0) {
                /* no bright sample near the ray: every point is transparent */
                mine->skipped += (uint64_t)tb->npts[p];
                memcpy(px, job->dark, 4);
                continue;
            }
            double res[4];
            if (march_pixel(r, tb, p, all, job->clear, s->margin, job->simd, job->lut, res, mine))
                return -1;
            rsv__store_pixel(r->p.mode, r->p.transparent, r->p.background, res, px);
        }
    return 0;
}
