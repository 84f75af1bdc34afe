/* load_hdf5_read.c — the samples of a group of columns or of an (N, M) dataset into the
 * rsv_dataset: the columns checked against each other, the units of Q, the source line, and
 * the reads in batches, each filtered as it comes (the batch buffers allocated and freed here). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "load_hdf5.h"

static void join_path(char *out, size_t size, const char *group, const char *name)
{
    size_t len = strlen(group);
    snprintf(out, size, "%s%s%s", group, (len && group[len - 1] == '/') ? "" : "/", name);
}

/* The samples of a column's slices along its first axis (1 for a 1-D column): a read must
 * take whole slices. */
static hsize_t slice_size(hid_t d)
{
    hid_t space = H5Dget_space(d);
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[H5S_MAX_RANK] = {0}, inner = 1;
    if (rank > 1)
        H5Sget_simple_extent_dims(space, dims, NULL);
    for (int i = 1; i < rank; i++)
        inner *= dims[i];
    H5Sclose(space);
    return inner ? inner : 1;
}

/* "(10 x 2)": a dataset's shape. */
static void shape_text(hid_t d, char *buf, size_t size)
{
    hid_t space = H5Dget_space(d);
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[H5S_MAX_RANK] = {0};
    if (rank > 0)
        H5Sget_simple_extent_dims(space, dims, NULL);
    H5Sclose(space);
    char shape[128];
    rsv__hdf5_dims_text(dims, rank, shape, sizeof shape);
    snprintf(buf, size, "(%s)", shape);
}

static hsize_t gcd(hsize_t a, hsize_t b)
{
    while (b) {
        const hsize_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

/* Storage bytes of a dataset (compressed size on disk). */
static double storage_bytes(hid_t d) { return (double)H5Dget_storage_size(d); }

/* The units of Q: the option, else the 'units' attribute of the Q dataset at `path` (none:
 * 1/angstrom); sets src->q_scale. Units it does not know are an error. */
static rsv_status read_units(rsv__hdf5_source *src, hid_t d, const char *path)
{
    rsv_dataset *ds = src->ds;
    char units[64] = "";
    const int have = rsv__hdf5_read_string_attr(d, "units", units, sizeof units) && units[0];
    rsv_q_units u = ds->options.units;
    if (u == RSV_UNITS_FILE && have) {
        u = rsv_q_units_parse(units);
        RSV__FAIL_IF(u == RSV_UNITS_FILE, &ds->err, RSV_ERR_FORMAT,
                     "%s:%s: the units of Q '%s' are neither 1/angstrom nor 1/nm: say which they "
                     "are with --units 1/angstrom or --units 1/nm",
                     src->file, path, units);
    }
    src->q_scale = u == RSV_UNITS_NM ? 0.1 : 1;
    src->q_note[0] = '\0';
    if (u == RSV_UNITS_NM)
        snprintf(src->q_note, sizeof src->q_note, "; Q in 1/nm%s, converted to 1/angstrom",
                 ds->options.units == RSV_UNITS_NM ? " (--units)" : "");
    else if (ds->options.units == RSV_UNITS_ANGSTROM && have &&
             rsv_q_units_parse(units) != RSV_UNITS_ANGSTROM)
        snprintf(src->q_note, sizeof src->q_note,
                 "; Q taken as 1/angstrom (--units; the file says '%.30s')", units);
    snprintf(ds->units, sizeof ds->units, "1/angstrom");
    return RSV_OK;
}

/* Scales n coordinate triples (x, y, z at buf[i*stride + c*cstride]) into 1/angstrom. */
static void scale_q(const rsv__hdf5_source *src, double *buf, size_t n, size_t stride,
                    size_t cstride)
{
    if (src->q_scale == 1)
        return;
    for (size_t i = 0; i < n; i++)
        for (size_t c = 0; c < 3; c++)
            buf[i * stride + c * cstride] *= src->q_scale;
}

/* 1 if the columns are a grid (rsv grid's NeXus): 1-D axes of lengths NX, NY, NZ and an
 * intensity of shape (NX, NY, NZ). */
static int is_grid(hid_t const d[4], const hsize_t rows[4])
{
    hid_t sp = H5Dget_space(d[3]);
    hsize_t dims[8];
    const int rank = sp < 0 ? -1 : H5Sget_simple_extent_dims(sp, dims, NULL);
    if (sp >= 0)
        H5Sclose(sp);
    return rank == 3 && dims[0] == rows[0] && dims[1] == rows[1] && dims[2] == rows[2] &&
           !(rows[0] == rows[1] && rows[1] == rows[2] && rows[0] == rows[3]);
}

/* A grid read as samples: each voxel with a finite value at its centre (qx[i], qy[j], qz[k]);
 * the empty ones (NaN) are dropped as non-finite. Whole planes of i at a time. */
static rsv_status read_grid(rsv__hdf5_source *src, const char *group, hid_t const d[4],
                            char paths[][2 * RSV__HDF5_NAME], const hsize_t rows[4])
{
    rsv_dataset *ds = src->ds;
    const hsize_t nx = rows[0], ny = rows[1], nz = rows[2], plane = ny * nz, total = nx * plane;
    double *axis[3] = {malloc(nx * sizeof(double)), malloc(ny * sizeof(double)),
                       malloc(nz * sizeof(double))};
    const hsize_t block = rsv__read_block(ds->options.batch_size, 0);
    const hsize_t batch = block >= plane ? block - block % plane : plane;
    double *buf = malloc(4 * (batch < total ? batch : total) * sizeof *buf);
    rsv_status st = axis[0] && axis[1] && axis[2] && buf
                        ? RSV_OK
                        : rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory for the grid",
                                    src->file);
    for (int a = 0; a < 3 && st == RSV_OK; a++) {
        st = rsv__hdf5_read_rows(src, d[a], paths[a], 0, rows[a], H5T_NATIVE_DOUBLE, axis[a]);
        for (hsize_t i = 0; st == RSV_OK && i < rows[a]; i++)
            axis[a][i] *= src->q_scale;
    }
    if (st == RSV_OK && !ds->origin_set && ds->count == 0) { /* the grid's centre */
        for (int a = 0; a < 3; a++)
            ds->origin[a] = 0.5 * (axis[a][0] + axis[a][rows[a] - 1]);
        ds->origin_set = 1;
    }
    if (st == RSV_OK)
        snprintf(ds->source, sizeof ds->source,
                 "%s:%s (a grid: %s (%llu, %llu, %llu) on the axes %s, %s, %s%s)", src->file, group,
                 paths[3], (unsigned long long)nx, (unsigned long long)ny, (unsigned long long)nz,
                 paths[0], paths[1], paths[2], src->q_note);
    src->align = plane;
    for (hsize_t start = 0; st == RSV_OK && start < total; start += batch) {
        const hsize_t n = total - start < batch ? total - start : batch;
        st = rsv__hdf5_read_rows(src, d[3], paths[3], start, n, H5T_NATIVE_DOUBLE, buf + 3 * n);
        for (hsize_t e = 0; st == RSV_OK && e < n; e++) {
            const hsize_t v = start + e;
            buf[e] = axis[0][v / plane];
            buf[n + e] = axis[1][(v / nz) % ny];
            buf[2 * n + e] = axis[2][v % nz];
        }
        if (st == RSV_OK)
            st = rsv__dataset_append_batch(ds, n, 1, buf, buf + n, buf + 2 * n, buf + 3 * n, NULL);
        ds->report.bytes_read += 4 * (uint64_t)n;
        ds->report.batches++;
    }
    for (int a = 0; a < 3; a++)
        free(axis[a]);
    free(buf);
    return st;
}

rsv_status rsv__hdf5_read_column_group(rsv__hdf5_source *src, const char *group,
                                       const rsv__hdf5_column_names *cn)
{
    rsv_dataset *ds = src->ds;
    const char *labels[5] = {cn->q[0], cn->q[1], cn->q[2], cn->intensity, cn->frame};
    int ncols = cn->frame[0] && ds->options.keep_frames ? 5 : 4;
    hid_t d[5] = {-1, -1, -1, -1, -1};
    char paths[5][2 * RSV__HDF5_NAME];
    hsize_t rows[5] = {0};
    rsv_status st = RSV_OK;
    for (int c = 0; c < ncols && st == RSV_OK; c++) {
        join_path(paths[c], sizeof paths[c], group, labels[c]);
        st = rsv__hdf5_open_numeric(src, paths[c], 1, &d[c], &rows[c]);
    }
    if (st == RSV_OK && ncols == 4 && is_grid(d, rows)) { /* rsv grid's NeXus, read back */
        st = read_units(src, d[0], paths[0]);
        if (st == RSV_OK)
            st = read_grid(src, group, d, paths, rows);
        for (int c = 0; c < 4; c++)
            H5Dclose(d[c]);
        return st;
    }
    for (int c = 1; c < ncols && st == RSV_OK; c++)
        if (rows[c] != rows[0]) {
            char s0[96], sc[96];
            shape_text(d[0], s0, sizeof s0);
            shape_text(d[c], sc, sizeof sc);
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                           "%s: columns differ in size: %s %s has %llu samples, %s %s has %llu "
                           "(columns of any shape are raveled, but must hold as many)",
                           src->file, paths[0], s0, (unsigned long long)rows[0], paths[c], sc,
                           (unsigned long long)rows[c]);
        }
    double *buf = NULL;
    int32_t *frames = NULL;
    /* columns of any shape, raveled: reads take whole slices of each along its first axis;
     * 3-D columns without a frame column give the frame from their first axis */
    hsize_t align = 1, islice = 1;
    int axis_frames = 0;
    for (int c = 0; c < ncols && st == RSV_OK; c++) {
        const hsize_t sl = slice_size(d[c]);
        const hsize_t g = gcd(align, sl);
        if (align / g > ((hsize_t)1 << 40) / sl) { /* (the columns are closed below) */
            st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                           "%s: the columns' shapes have no common read size", src->file);
            break;
        }
        align = align / g * sl;
        if (c == 3) {
            islice = sl;
            hid_t sp = H5Dget_space(d[3]);
            axis_frames = ncols == 4 && ds->options.keep_frames &&
                          H5Sget_simple_extent_ndims(sp) >= 3;
            H5Sclose(sp);
        }
    }
    src->align = align;
    if (st == RSV_OK)
        st = read_units(src, d[0], paths[0]);
    if (st == RSV_OK) {
        snprintf(ds->source, sizeof ds->source, "%s:%s (columns %s, %s, %s, %s%s%s%s%s)", src->file,
                 group, labels[0], labels[1], labels[2], labels[3], ncols == 5 ? "; frames " : "",
                 ncols == 5 ? labels[4] : "", axis_frames ? "; frames from the first axis" : "",
                 src->q_note);
        const hsize_t total = rows[0];
        const hsize_t block = rsv__read_block(ds->options.batch_size, 0);
        hsize_t batch = block >= align ? block - block % align : align;
        batch = total < batch ? total : batch;
        double bytes_per_row = 0,
               intensity_per_row = total ? storage_bytes(d[3]) / (double)total : 0;
        for (int c = 0; c < ncols; c++)
            bytes_per_row += total ? storage_bytes(d[c]) / (double)total : 0;
        buf = malloc((batch ? batch : 1) * 4 * sizeof(double));
        frames = ncols == 5 || axis_frames ? malloc((batch ? batch : 1) * sizeof(int32_t)) : NULL;
        if (!buf || ((ncols == 5 || axis_frames) && !frames))
            st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory for a batch of %llu samples",
                           src->file, (unsigned long long)batch);
        const char *const names[4] = {paths[0], paths[1], paths[2], paths[3]};
        if (st == RSV_OK)
            st = rsv__hdf5_prescan_origin(src, d, names, 1, total, batch, buf);
        if (st == RSV_OK)
            st = rsv__dataset_reserve(ds,
                                      ds->count +
                                          (size_t)(total < src->max_rows ? total : src->max_rows));
        for (hsize_t start = 0; st == RSV_OK && start < total && start < src->max_rows;
             start += batch) {
            hsize_t n = total - start < batch ? total - start : batch;
            /* the intensities first: a block that keeps nothing (most of a thresholded scan)
             * is counted from them alone, its coordinates and frames not read */
            st = rsv__hdf5_read_rows(src, d[3], paths[3], start, n, H5T_NATIVE_DOUBLE, buf + 3 * n);
            const int keeps = st == RSV_OK && rsv__dataset_intensity_keeps(ds, n, buf + 3 * n, 1);
            for (int c = 0; c < 3 && keeps && st == RSV_OK; c++)
                st = rsv__hdf5_read_rows(src, d[c], paths[c], start, n, H5T_NATIVE_DOUBLE,
                                         buf + c * n);
            if (st == RSV_OK && keeps)
                scale_q(src, buf, n, 1, n);
            if (st == RSV_OK && !keeps) {
                ds->report.bytes_read += (uint64_t)(intensity_per_row * (double)n);
                ds->report.batches++;
                continue;
            }
            if (st == RSV_OK && ncols == 5)
                st = rsv__hdf5_read_rows(src, d[4], paths[4], start, n, H5T_NATIVE_INT32, frames);
            for (hsize_t i = 0; st == RSV_OK && axis_frames && i < n; i++)
                frames[i] = (int32_t)((start + i) / islice);
            if (st == RSV_OK)
                st = rsv__dataset_append_batch(ds, n, 1, buf, buf + n, buf + 2 * n, buf + 3 * n,
                                               frames);
            ds->report.bytes_read += (uint64_t)(bytes_per_row * (double)n);
            ds->report.batches++;
        }
    }
    free(buf);
    free(frames);
    for (int c = 0; c < 5; c++)
        if (d[c] >= 0)
            H5Dclose(d[c]);
    return st;
}

rsv_status rsv__hdf5_read_matrix(rsv__hdf5_source *src, const char *path)
{
    rsv_dataset *ds = src->ds;
    hid_t d;
    hsize_t total;
    RSV__TRY(rsv__hdf5_open_numeric(src, path, 2, &d, &total));
    if (read_units(src, d, path) != RSV_OK) {
        H5Dclose(d);
        return RSV_ERR_FORMAT;
    }
    char layout[96];
    if (ds->columns.given)
        snprintf(layout, sizeof layout, "%s x %s: columns %d, %d, %d, %d (--columns)",
                 src->transposed ? "M" : "N", src->transposed ? "N" : "M", src->pick[0],
                 src->pick[1], src->pick[2], src->pick[3]);
    else
        snprintf(layout, sizeof layout, "%s: Qx, Qy, Qz, I", src->transposed ? "4 x N" : "N x 4");
    snprintf(ds->source, sizeof ds->source, "%s:%s (%s%s)", src->file, path, layout, src->q_note);
    const hsize_t block = rsv__read_block(ds->options.batch_size, 0);
    const hsize_t batch = total < block ? total : block;
    /* the four columns' share of the storage */
    const double bytes_per_row = total ? storage_bytes(d) / (double)total * 4 / (double)src->width
                                       : 0;
    double *buf = malloc((batch ? batch : 1) * 4 * sizeof(double));
    rsv_status st = RSV_OK;
    if (!buf)
        st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory for a batch of %llu samples",
                       src->file, (unsigned long long)batch);
    if (st == RSV_OK)
        st = rsv__hdf5_matrix_plan(src, batch);
    if (st == RSV_OK)
        st = rsv__hdf5_prescan_origin(src, &d, &path, 4, total, batch, buf);
    for (hsize_t start = 0; st == RSV_OK && start < total && start < src->max_rows;
         start += batch) {
        hsize_t n = total - start < batch ? total - start : batch;
        st = rsv__hdf5_read_matrix_rows(src, d, path, start, n, buf);
        if (st == RSV_OK) {
            scale_q(src, buf, n, 4, 1);
            st = rsv__dataset_append_batch(ds, n, 4, buf, buf + 1, buf + 2, buf + 3, NULL);
        }
        ds->report.bytes_read += (uint64_t)(bytes_per_row * (double)n);
        ds->report.batches++;
    }
    free(buf);
    rsv__hdf5_matrix_plan_free(src);
    H5Dclose(d);
    return st;
}
