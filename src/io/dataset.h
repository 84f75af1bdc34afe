/* dataset.h — the layout of rsv_dataset, shared by the loaders and analyses. */
#ifndef RSV_IO_DATASET_H
#define RSV_IO_DATASET_H

#include <stddef.h>
#include <stdint.h>

#include "../core/error.h"
#include "columns.h"

struct rsv_dataset {
    rsv__error err;
    rsv_load_options options;
    rsv__columns columns; /* options.columns, parsed */

    /* Kept samples: origin + (x, y, z), intensity. `capacity` entries allocated per array
     * unless `borrowed` (then the arrays are the caller's and are never freed). */
    double origin[3];
    int origin_set;
    float *x, *y, *z, *intensity;
    size_t count, capacity;
    int borrowed;

    double lo[3], hi[3]; /* bounds of the kept samples (valid when count > 0) */
    double i_min, i_max;

    /* Frame runs: samples [run_start[k], run_start[k+1]) belong to frame run_frame[k]. */
    int frames_known;
    int32_t *run_frame;
    size_t *run_start;
    size_t run_count, run_capacity;

    char units[64];
    char source[512];
    rsv_load_report report;
};

/* Loaders read at most this many samples at a time (and never more than BATCH_SIZE): a
 * block this small (2.4 MB in flight) stays in cache between the kernel's copy, HDF5's
 * conversion and the filter (bench/RESULTS.md: 2^20 measured 4.6x faster than 10^7, 2^16
 * 1.3-2.5x faster than 2^20). The text loader's first batch is RSV__FIRST_READ_BLOCK. */
#define RSV__READ_BLOCK ((size_t)1 << 16)

/* The dataset's origin is the centre of the kept samples among the first this many (the
 * float32 offsets are exact to ~6e-8 of their size, so the origin should lie near the data's
 * centre): HDF5 loaders read these rows once ahead for their bounds
 * (rsv__hdf5_prescan_origin). */
#define RSV__FIRST_READ_BLOCK ((size_t)1 << 20)

/* Samples to read at a time for a BATCH_SIZE of `batch_size`: the first block (`first`),
 * then the others. */
static inline size_t rsv__read_block(size_t batch_size, int first)
{
    const size_t cap = first ? RSV__FIRST_READ_BLOCK : RSV__READ_BLOCK;
    return batch_size < cap ? batch_size : cap;
}

/* The state a failed load rolls back to. */
typedef struct rsv__dataset_mark {
    size_t count, run_count;
    int origin_set, frames_known;
    double lo[3], hi[3], i_min, i_max;
    rsv_load_report report;
    char units[64];
    char source[512];
} rsv__dataset_mark;

void rsv__dataset_mark_take(const rsv_dataset *ds, rsv__dataset_mark *mark);
void rsv__dataset_rollback(rsv_dataset *ds, const rsv__dataset_mark *mark);

/* Checks ds->options (load_options.c) and parses its columns into ds->columns. */
rsv_status rsv__dataset_check_options(rsv_dataset *ds);

/* Gives back the slack of the arrays' geometric growth once a load is complete
 * (dataset_append.c). */
void rsv__dataset_shrink_to_fit(rsv_dataset *ds);

/* Before a load of `total` rows that keeps nearly all of them (no threshold above 0): the
 * arrays for ds->count + total... samples at once, empty arrays as huge pages where offered
 * (rsv__alloc_big: a page fault in 512 at the first touch, where 4 KiB pages cost a fault
 * each), so the batches never grow them; shrunk to fit at the end of the load. */
rsv_status rsv__dataset_reserve(rsv_dataset *ds, size_t total);

/* Filters one batch (NaN/Inf, threshold) and appends what is kept. Sample i is
 * (qx[i*stride], qy[i*stride], qz[i*stride], intensity[i*stride]) and frame[i]; `frame` may
 * be NULL. Counts go to the dataset's report. */
rsv_status rsv__dataset_append_batch(rsv_dataset *ds, size_t n, size_t stride, const double *qx,
                                     const double *qy, const double *qz, const double *intensity,
                                     const int32_t *frame);

/* Widens lo/hi by the samples of a batch that the filter keeps (laid out as for
 * rsv__dataset_append_batch); returns how many, and the non-finite ones in *nonfinite (may
 * be NULL). */
size_t rsv__dataset_kept_bounds(const rsv_dataset *ds, size_t n, size_t stride, const double *qx,
                                const double *qy, const double *qz, const double *intensity,
                                double lo[3], double hi[3], size_t *nonfinite);

/* 0 if no sample of a batch with these n intensities can be kept (each is non-finite or
 * below the threshold, which drops a sample whatever its coordinates); then, if `account`,
 * the batch goes into the report as read and dropped, and its coordinates need not be read.
 * 1 if the batch needs rsv__dataset_append_batch. */
int rsv__dataset_intensity_keeps(rsv_dataset *ds, size_t n, const double *intensity, int account);

/* Keeps the samples of src with I >= threshold and (drop non-NULL) drop[i] == 0, in order,
 * in dst (src itself, or a dataset with room for them and for src's runs), and rebuilds
 * dst's bounds, intensity range and frame runs. Returns the samples kept. */
size_t rsv__dataset_select(rsv_dataset *dst, const rsv_dataset *src, const unsigned char *drop,
                           double threshold);

/* The bounds and intensity range of the kept samples, computed again from scratch. */
void rsv__dataset_update_ranges(rsv_dataset *ds);

/* Loaders (append into ds; the caller handles rollback). `object` may be NULL (auto). */
rsv_status rsv__load_hdf5(rsv_dataset *ds, const char *file, const char *object);
rsv_status rsv__load_text(rsv_dataset *ds, const char *file);

#endif
