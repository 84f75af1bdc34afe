/* ray_lists.h — the CPU's image-order path for IDW renders (internal).
 *
 * The march (renderer.c) asks the index for the candidates of every point it estimates.
 * For IDW this path turns the work around: each sample a view can need is projected onto
 * the image once, and every pixel whose ray passes within r of it gets the sample in its
 * list, with t (its parameter along the ray) and h2 (the square of its distance from the
 * ray), so that its distance from the ray's point at t_k is sqrt(h2 + (t - t_k)^2). The
 * samples are taken in order of their distance from the eye, so each list is ordered by t
 * up to a small margin, and an estimate tests only the window of the list within r of its
 * point along the ray. The lists also skip exactly: a point is estimated only if a sample
 * within r of it is brighter than the largest value the transfer function (or the mode)
 * shows as nothing, since an IDW estimate is a weighted mean. The images are those of the
 * march up to the weights' rounding (single precision here, double there).
 *
 * Used for IDW with the isotropic metric, without leaf mode or legacy skipping, on the CPU,
 * for images (and progressive levels) of at least half as many pixels as the field has
 * samples: smaller ones are marched, as the lists' cost per view grows with the samples. So
 * the first levels of a large progressive image may be marched and the last ones not; the
 * final image then equals a one-pass render within the lists' tolerance (below).
 * A view with a sample within 4 r of the eye's plane, a view too wide for the bound of a
 * sample's disc of pixels, or one whose lists would hold more than 1024 entries a pixel (the
 * eye close to the data) is marched instead. */
#ifndef RSV_RAY_LISTS_H
#define RSV_RAY_LISTS_H

#include "renderer.h"

/* The chosen samples of one view, cached by the renderer until its camera or set-up
 * changes (rsv__lists_invalidate); and, for exact skipping, which samples any view can need,
 * kept across views until the renderer marks its macrocells again (a new TF, mode, skipping,
 * field or step: whatever may change the clear value). */
struct rsv__lists;
void rsv__lists_free(struct rsv__lists *l);
void rsv__lists_invalidate(struct rsv__lists *l); /* NULL: nothing to do */

/* 1 if the renderer's set-up takes the lists for its level of pixels every stride-th
 * (see above; the renderer's debug.lists, from RSV_LISTS=0 or 1 in the environment, decides
 * otherwise). The cost model (bench/RESULTS.md, issue #24): the lists cost about
 * RSV__LISTS_PIXEL_SAMPLES / P of a march per sample they choose (its choice, sort and bins,
 * ~50 ns) against the march's per pixel (~0.5 us at the sizes where the two meet), their
 * per-pixel part a third of the march's or less: the lists render P pixels when
 * P >= chosen / RSV__LISTS_PIXEL_SAMPLES. The chosen samples are at most the index's n; with
 * exact skipping they are those an estimate may need (rsv__lists_needed_count), counted
 * when n alone does not decide, the level has at least RSV__LISTS_MIN_PIXELS pixels (below
 * that a coarse preview marches without the count's pass over every sample) and n is at
 * most RSV__LISTS_COUNT_SAMPLES P (the count, 5-60 ns a sample, then costs no more than
 * about the march's ~0.5 us a pixel; the 121 M-sample `sparse` preset at 1024^2 marches
 * without it). May compute and cache the needed samples (hence not const). */
#define RSV__LISTS_PIXEL_SAMPLES 10
#define RSV__LISTS_MIN_PIXELS 16384
#define RSV__LISTS_COUNT_SAMPLES 50
int rsv__lists_usable(rsv_renderer *r, int stride);

/* The decision of rsv__lists_usable for P pixels and `chosen` samples (tests). */
int rsv__lists_pay(double pixels, double chosen);

/* The lists' memory bound: their chosen samples (32 bytes each, and about 16 more for their
 * eye distances and bins) within the index's own (16 bytes a sample) plus 256 MiB, so that a
 * large image of a large set does not double its memory (it marches, or counts the samples
 * it needs first). */
int rsv__lists_fit(double index_samples, double chosen);

/* How many index samples exact skipping's estimates may need for the renderer's current
 * marking (the samples the lists would choose from), computing and caching them: 0 and
 * *count, or -1 (no exact skipping with a clear value, or out of memory). */
int rsv__lists_needed_count(rsv_renderer *r, size_t *count);

/* Renders the level of the pixels (i, j) with i % stride == 0 and j % stride == 0, skipping
 * those of the coarser level (stride * 2) when `skip_coarser`, into rgba, adding the rays'
 * counters to *cnt. Returns 0 when done (or cancelled: r->cancel), 1 where this view must
 * be marched instead, -1 out of memory (the march may still manage); on either, the pixels
 * and counters are to be rendered again. */
int rsv__lists_render(rsv_renderer *r, uint8_t *rgba, int stride, int skip_coarser,
                      rsv__ray_counts *cnt, rsv_progress_fn progress, void *user);

/* The disc of pixels (centre *pi, *pj, radius *rp) that holds every pixel whose ray passes
 * within r of the point w (relative to the eye, in front of it and farther than r); 0 where
 * it cannot be bounded (a view too wide). */
int rsv__lists_footprint(const rsv__camera *c, const double w[3], double r, double *pi, double *pj,
                         double *rp);

/* The disc's radius in single precision, widened so that the disc about the centre rounded
 * to float, ((float)pi, (float)pj), holds the disc of (pi, pj, rp): rp and the centre round
 * by at most 2^-24 of themselves, and 2^-20 of each is added (the pixels this adds lie
 * beyond the footprint's own margin, and the fill tests every pixel). */
float rsv__lists_disc_float(double pi, double pj, double rp);

/* Tests: the samples exact skipping keeps for the renderer's current marking (1 a sample,
 * in index order), or NULL when they are not found for it (no lists yet, clear < 0, or the
 * eye far from the data: see choose); and the macrocells' test behind them. */
const unsigned char *rsv__lists_needed(const rsv_renderer *r);
int rsv__lists_near_live(const rsv__macrocells *mc, const double p[3]);

#endif
