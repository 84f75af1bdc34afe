/* load_hdf5_rows.c — reading rows of an open dataset: a column's slices, the chosen columns
 * of an (N, M) matrix (its read plan and scratch, allocated and freed here), and the prescan
 * of the first rows that places the dataset's origin. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "load_hdf5.h"

static rsv_status fail_read(rsv__hdf5_source *src, const char *path, hsize_t start, hsize_t n)
{
    char what[RSV__HDF5_NAME + 96];
    snprintf(what, sizeof what, "reading %s rows %llu..%llu failed (truncated or damaged?)", path,
             (unsigned long long)start, (unsigned long long)(start + n - 1));
    return rsv__hdf5_fail(src, RSV_ERR_FORMAT, what);
}

/* Reads samples [start, start+n) of a column (raveled in C order: for one of rank > 1, start
 * and n are whole slices along its first axis) into `buf` as `mem_type`. */
rsv_status rsv__hdf5_read_rows(rsv__hdf5_source *src, hid_t d, const char *path, hsize_t start,
                               hsize_t n, hid_t mem_type, void *buf)
{
    hid_t fspace = H5Dget_space(d);
    const int frank = H5Sget_simple_extent_ndims(fspace);
    hsize_t off[H5S_MAX_RANK] = {start}, cnt[H5S_MAX_RANK] = {n}, dims[H5S_MAX_RANK] = {0};
    H5Sget_simple_extent_dims(fspace, dims, NULL);
    hsize_t slice = 1;
    for (int i = 1; i < frank; i++) { /* whole slices along the first axis */
        slice *= dims[i];
        off[i] = 0;
        cnt[i] = dims[i];
    }
    off[0] = start / slice;
    cnt[0] = n / slice;
    hid_t mspace = H5Screate_simple(1, &n, NULL);
    herr_t st = H5Sselect_hyperslab(fspace, H5S_SELECT_SET, off, NULL, cnt, NULL);
    if (st >= 0)
        st = H5Dread(d, mem_type, mspace, fspace, H5P_DEFAULT, buf);
    H5Sclose(mspace);
    H5Sclose(fspace);
    return st < 0 ? fail_read(src, path, start, n) : RSV_OK;
}

/* How the chosen columns are read (once a dataset): their file order, each role's place in
 * it, whether they form one block, and a batch's scratch (`batch` rows) where the values must
 * be reordered. */
rsv_status rsv__hdf5_matrix_plan(rsv__hdf5_source *src, hsize_t batch)
{
    for (int a = 0; a < 4; a++)
        src->sorted[a] = src->pick[a];
    for (int a = 1; a < 4; a++)
        for (int b = a; b > 0 && src->sorted[b - 1] > src->sorted[b]; b--) {
            const int t = src->sorted[b];
            src->sorted[b] = src->sorted[b - 1];
            src->sorted[b - 1] = t;
        }
    src->in_order = src->side_by_side = 1;
    for (int a = 0; a < 4; a++) {
        for (int k = 0; k < 4; k++)
            if (src->sorted[k] == src->pick[a])
                src->rank[a] = k;
        src->in_order = src->in_order && src->rank[a] == a;
        src->side_by_side = src->side_by_side &&
                            (a == 0 || src->sorted[a] == src->sorted[a - 1] + 1);
    }
    src->scratch = NULL;
    if (src->transposed || !src->in_order) {
        src->scratch = malloc((batch ? batch : 1) * 4 * sizeof *src->scratch);
        RSV__FAIL_IF(!src->scratch, &src->ds->err, RSV_ERR_NOMEM, "%s: out of memory for %llu rows",
                     src->file, (unsigned long long)batch);
    }
    return RSV_OK;
}

void rsv__hdf5_matrix_plan_free(rsv__hdf5_source *src)
{
    free(src->scratch);
    src->scratch = NULL;
}

/* Reads samples [start, start+n) of an (N, M) or (M, N) dataset as rows of (Qx, Qy, Qz, I)
 * into buf[4n], as rsv__hdf5_matrix_plan says: only the four chosen columns are read (one
 * block when they are side by side, as in an (N, 4) dataset). */
rsv_status rsv__hdf5_read_matrix_rows(rsv__hdf5_source *src, hid_t d, const char *path,
                                      hsize_t start, hsize_t n, double *buf)
{
    const int *sorted = src->sorted, *rank = src->rank, side_by_side = src->side_by_side;
    double *scratch = src->scratch;
    hid_t fspace = H5Dget_space(d);
    herr_t st = 0;
    for (int k = 0; k < 4 && st >= 0; k++) { /* the union of the chosen columns */
        if (side_by_side && k > 0)
            break;
        const hsize_t width = side_by_side ? 4 : 1, col = (hsize_t)sorted[k];
        const hsize_t off[2] = {src->transposed ? col : start, src->transposed ? start : col};
        const hsize_t cnt[2] = {src->transposed ? width : n, src->transposed ? n : width};
        st = H5Sselect_hyperslab(fspace, k ? H5S_SELECT_OR : H5S_SELECT_SET, off, NULL, cnt, NULL);
    }
    const hsize_t mcnt[2] = {n, 4};
    hid_t mspace = H5Screate_simple(2, mcnt, NULL);
    if (st >= 0)
        st = H5Dread(d, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, scratch ? scratch : buf);
    H5Sclose(mspace);
    H5Sclose(fspace);
    if (scratch && st >= 0) /* file order: [i][k] for (N, M), [k][i] for (M, N) */
        for (hsize_t i = 0; i < n; i++)
            for (int a = 0; a < 4; a++)
                buf[4 * i + (hsize_t)a] = src->transposed ? scratch[(hsize_t)rank[a] * n + i]
                                                          : scratch[4 * i + (hsize_t)rank[a]];
    return st < 0 ? fail_read(src, path, start, n) : RSV_OK;
}

/* The origin of the float32 offsets is the centre of the kept samples of the first block
 * (rsv__dataset_append_batch), so it should see a good part of the file: the first
 * RSV__FIRST_READ_BLOCK rows are read once ahead, in small blocks, for their kept bounds only
 * (re-reading them costs ~1/100 of a large file's load; a large first block cost more in page
 * faults, bench/RESULTS.md). `cols` 1: d[0..3] are the columns; 4: d[0] is the (N, 4) matrix.
 * buf holds `batch` rows. */
rsv_status rsv__hdf5_prescan_origin(rsv__hdf5_source *src, const hid_t *d, const char *const *paths,
                                    hsize_t cols, hsize_t total, hsize_t batch, double *buf)
{
    rsv_dataset *ds = src->ds;
    if (ds->origin_set || ds->count > 0)
        return RSV_OK;
    hsize_t upto = total < RSV__FIRST_READ_BLOCK ? total : RSV__FIRST_READ_BLOCK;
    upto = upto < src->max_rows ? upto : src->max_rows;
    upto -= upto % src->align; /* whole slices of every column */
    if (upto <= batch)
        return RSV_OK; /* the first block is all of it: nothing to gain */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    size_t kept = 0;
    for (hsize_t start = 0; start < upto; start += batch) {
        const hsize_t n = upto - start < batch ? upto - start : batch;
        if (cols == 1) {
            RSV__TRY(
                rsv__hdf5_read_rows(src, d[3], paths[3], start, n, H5T_NATIVE_DOUBLE, buf + 3 * n));
            if (!rsv__dataset_intensity_keeps(ds, n, buf + 3 * n, 0))
                continue; /* nothing kept: the coordinates are not needed */
            for (int c = 0; c < 3; c++)
                RSV__TRY(rsv__hdf5_read_rows(src, d[c], paths[c], start, n, H5T_NATIVE_DOUBLE,
                                             buf + c * n));
            kept += rsv__dataset_kept_bounds(ds, n, 1, buf, buf + n, buf + 2 * n, buf + 3 * n, lo,
                                             hi, NULL);
        } else {
            RSV__TRY(rsv__hdf5_read_matrix_rows(src, d[0], paths[0], start, n, buf));
            kept += rsv__dataset_kept_bounds(ds, n, 4, buf, buf + 1, buf + 2, buf + 3, lo, hi,
                                             NULL);
        }
    }
    if (kept) {
        for (int a = 0; a < 3; a++)
            ds->origin[a] = 0.5 * (lo[a] + hi[a]) * src->q_scale;
        ds->origin_set = 1;
    }
    return RSV_OK;
}
