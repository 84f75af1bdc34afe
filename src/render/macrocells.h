/* macrocells.h — building and marking the macrocells of exact empty-space skipping
 * (internal; the per-point side, rsv__skippable_until, is in ray/lattice.h). */
#ifndef RSV_MACROCELLS_H
#define RSV_MACROCELLS_H

#include "../core/error.h"
#include "../index/index.h"
#include "../ray/lattice.h"

/* The macrocells over the bounds [lo, hi] dilated by the radius rad: cells of side max(2
 * step, rad), enlarged until there are at most 4 Mi of them, each with the largest
 * intensity of the samples whose r-box overlaps it (-1 where none does). */
rsv_status rsv__macrocells_build(rsv__macrocells *mc, rsv__error *err, const rsv__index *ix,
                                 const double lo[3], const double hi[3], double rad, double step);

void rsv__macrocells_free(rsv__macrocells *mc);

/* Marks the cells every estimate in which is provably transparent: those whose estimates
 * are at most `clear` (DVR's v_clear, or MIP's and sum's largest value of s = 0). IDW
 * estimates are weighted means of the samples within r, so in [0, vmax] (`bounded`);
 * otherwise (kriging, which can overshoot) only cells with no sample qualify; nothing is
 * skipped unless `exact`. Then the blocks, the live range and the reaches. */
void rsv__macrocells_mark(rsv__macrocells *mc, double clear, int exact, int bounded);

/* Turns the macrocells' skip flags (dims cells, x fastest; nonzero: skippable) into reaches:
 * 0 where a cell is not skippable, else h = its Chebyshev distance in cells to the nearest
 * cell that is not, capped at `cap` (<= 255), so every cell within h - 1 of it is skippable
 * (cells outside the grid count as skippable). Returns -1 (flags unchanged) if out of memory. */
int rsv__skip_reach(unsigned char *skip, const int dims[3], int cap);

#endif
