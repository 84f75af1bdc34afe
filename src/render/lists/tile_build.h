/* tile_build.h — one tile's lists in the image-order path (part of tile_parts.h): each
 * pixel's ray (entry, lattice points), the rows of each sample's disc within the tile, and
 * the lists filled from them, ordered by t. */
#ifndef RSV__LISTS_AVX512
#error "define RSV__LISTS_AVX512 (0 or 1) before including this file (tile.c, tile_avx512.c)"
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
 * along tb->rows. Returns the spans' number, SIZE_MAX out of memory. Floor and ceil as
 * instructions in the AVX-512F build (SSE4.1's), else by truncation: the same integers. */
TILE_PART size_t count_pass(const lists_sample *restrict sm, const uint32_t *items, size_t count,
                            double inv, int x0, int x1, int y0, int y1, lists_tile *tb)
{
#define FLOOR(x) (RSV__LISTS_AVX512 ? (int)floor(x) : ifloor(x))
#define CEIL(x) (RSV__LISTS_AVX512 ? (int)ceil(x) : iceil(x))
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
                         lists_tile *tb)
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
    const size_t spans = count_pass(sm, items, count, inv, x0, x1, y0, y1, tb);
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
