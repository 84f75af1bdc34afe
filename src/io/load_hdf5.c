/* load_hdf5.c — samples from HDF5: a group of 1-D columns (NeXus NXdata) or an (N,4)
 * dataset, auto-detected or named, read in batches and filtered batch by batch. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "dataset_internal.h"
#include "hdf5_util.h"

#define MAX_LISTED 64   /* objects remembered for error messages */
#define NAME_SIZE 512

typedef struct object_entry {
    char path[NAME_SIZE];
    int is_group;
    int rank;
    hsize_t dims[3];
} object_entry;

typedef struct object_list {
    object_entry *items;
    size_t count, capacity;
} object_list;

/* Names of the column datasets inside a group ("" when absent). */
typedef struct column_names {
    char q[3][NAME_SIZE];
    char intensity[NAME_SIZE];
    char frame[NAME_SIZE];
} column_names;

typedef struct hdf5_source {
    rsv_dataset *ds;
    const char *file;
    hid_t fid;
    double q_scale;    /* the file's Q units to 1/angstrom (1, or 0.1 from 1/nm) */
    hsize_t align;     /* reads take multiples of this many rows (the columns' slices) */
    hsize_t matrix_cols; /* 4: an (N, 4) dataset; 0: a (4, N) one */
    char q_note[96];   /* what the conversion was, for the source line */
} hdf5_source;

static rsv_status fail_hdf5(hdf5_source *src, rsv_status status, const char *what)
{
    char detail[512];
    rsv__hdf5_detail(detail, sizeof detail);
    return rsv__fail(&src->ds->err, status, "%s: %s%s%s", src->file, what, detail[0] ? ": " : "",
                     detail);
}

/* ---- listing the file ------------------------------------------------------------------ */

static herr_t list_object(hid_t root, const char *name, const H5L_info_t *info, void *data)
{
    object_list *list = data;
    if (info->type != H5L_TYPE_HARD)
        return 0;
    hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
    if (obj < 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    object_entry e = {0};
    snprintf(e.path, sizeof e.path, "/%s", name);
    H5I_type_t type = H5Iget_type(obj);
    if (type == H5I_GROUP) {
        e.is_group = 1;
    } else if (type == H5I_DATASET) {
        hid_t space = H5Dget_space(obj);
        int rank = space >= 0 ? H5Sget_simple_extent_ndims(space) : -1;
        e.rank = rank;
        if (rank >= 1 && rank <= 3)
            H5Sget_simple_extent_dims(space, e.dims, NULL);
        if (space >= 0)
            H5Sclose(space);
    } else {
        H5Oclose(obj);
        return 0;
    }
    H5Oclose(obj);
    if (list->count == list->capacity) {
        size_t cap = list->capacity ? 2 * list->capacity : 32;
        object_entry *p = realloc(list->items, cap * sizeof *p);
        if (!p)
            return -1;
        list->items = p;
        list->capacity = cap;
    }
    list->items[list->count++] = e;
    return 0;
}

static void describe_object(const object_entry *e, char *buf, size_t size)
{
    if (e->is_group)
        snprintf(buf, size, "%s (group)", e->path);
    else if (e->rank == 1)
        snprintf(buf, size, "%s (%llu)", e->path, (unsigned long long)e->dims[0]);
    else if (e->rank == 2)
        snprintf(buf, size, "%s (%llu x %llu)", e->path, (unsigned long long)e->dims[0],
                 (unsigned long long)e->dims[1]);
    else
        snprintf(buf, size, "%s (rank %d)", e->path, e->rank);
}

/* Appends ", item" to a bounded list text. */
static void list_append(char *buf, size_t size, const char *item)
{
    size_t len = strlen(buf);
    if (len + 8 >= size)
        return;
    snprintf(buf + len, size - len, "%s%s", len ? ", " : "", item);
    if (strlen(buf) + 8 >= size)
        strcpy(buf + size - 8, ", ...");
}

/* ---- column groups --------------------------------------------------------------------- */

typedef struct child_names {
    char names[256][NAME_SIZE];
    int count;
} child_names;

static herr_t collect_child(hid_t group, const char *name, const H5L_info_t *info, void *data)
{
    (void)group;
    (void)info;
    child_names *c = data;
    if (c->count < 256)
        snprintf(c->names[c->count++], NAME_SIZE, "%s", name);
    return 0;
}

/* Finds `want` among the children: an exact match first, then ignoring case. */
static int find_child(const child_names *c, const char *want, char *out)
{
    for (int pass = 0; pass < 2; pass++)
        for (int i = 0; i < c->count; i++)
            if (pass == 0 ? strcmp(c->names[i], want) == 0 : strcasecmp(c->names[i], want) == 0) {
                strcpy(out, c->names[i]);
                return 1;
            }
    return 0;
}

/* 1 if the group at `path` holds qx, qy, qz and an intensity dataset; fills *names. */
static int group_columns(hid_t fid, const char *path, column_names *names)
{
    hid_t g = H5Gopen2(fid, path, H5P_DEFAULT);
    if (g < 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    child_names *c = calloc(1, sizeof *c);
    int ok = 0;
    if (c && H5Literate(g, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, collect_child, c) >= 0) {
        memset(names, 0, sizeof *names);
        static const char *const axes[3] = {"qx", "qy", "qz"};
        ok = 1;
        for (int a = 0; a < 3; a++)
            ok = ok && find_child(c, axes[a], names->q[a]);
        char signal[NAME_SIZE] = "";
        int have_i = 0;
        if (rsv__hdf5_read_string_attr(g, "signal", signal, sizeof signal))
            have_i = find_child(c, signal, names->intensity);
        static const char *const intensity_names[] = {"intensity", "I", "data"};
        for (int k = 0; !have_i && k < 3; k++)
            have_i = find_child(c, intensity_names[k], names->intensity);
        ok = ok && have_i;
        static const char *const frame_names[] = {"frame", "frames", "frame_index"};
        for (int k = 0; ok && k < 3 && !names->frame[0]; k++)
            find_child(c, frame_names[k], names->frame);
    }
    H5Eclear2(H5E_DEFAULT);
    free(c);
    H5Gclose(g);
    return ok;
}

static void join_path(char *out, size_t size, const char *group, const char *name)
{
    size_t len = strlen(group);
    snprintf(out, size, "%s%s%s", group, (len && group[len - 1] == '/') ? "" : "/", name);
}

/* Opens a dataset and checks it is numeric with the expected rank. Reports its length
 * (first dimension) and second dimension. */
static rsv_status open_numeric(hdf5_source *src, const char *path, int want_rank, hid_t *out,
                               hsize_t *rows, hsize_t *cols)
{
    rsv_dataset *ds = src->ds;
    hid_t d = H5Dopen2(src->fid, path, H5P_DEFAULT);
    if (d < 0) {
        char what[NAME_SIZE + 64];
        snprintf(what, sizeof what, "cannot open dataset %s", path);
        return fail_hdf5(src, RSV_ERR_FORMAT, what);
    }
    hid_t type = H5Dget_type(d);
    H5T_class_t cls = H5Tget_class(type);
    H5Tclose(type);
    hid_t space = H5Dget_space(d);
    int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[H5S_MAX_RANK] = {0};
    if (rank > 0)
        H5Sget_simple_extent_dims(space, dims, NULL);
    H5Sclose(space);
    static const char *const class_names[] = {"integer", "float", "time", "string", "bitfield",
                                              "opaque", "compound", "reference", "enum",
                                              "variable-length", "array"};
    if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
        H5Dclose(d);
        const char *cname = (cls >= 0 && cls <= H5T_ARRAY) ? class_names[cls] : "unknown";
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: dataset %s has %s values; expected numbers (float or integer)",
                         src->file, path, cname);
    }
    const int column_ok = want_rank == 1 && rank >= 1;
    const int matrix_ok = want_rank == 2 && rank == 2 && (dims[1] == 4 || dims[0] == 4);
    if (!column_ok && !matrix_ok) {
        H5Dclose(d);
        char shape[128] = "";
        for (int i = 0; i < rank && i < 4; i++) {
            size_t len = strlen(shape);
            snprintf(shape + len, sizeof shape - len, "%s%llu", i ? " x " : "",
                     (unsigned long long)dims[i]);
        }
        if (rank == 0)
            strcpy(shape, "scalar");
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: dataset %s has shape (%s); expected %s", src->file, path, shape,
                         want_rank == 1 ? "a column (any shape)" : "(N, 4) or (4, N) with Qx, Qy, Qz, I");
    }
    *out = d;
    if (want_rank == 1) { /* raveled in C order */
        hsize_t total = 1;
        for (int i = 0; i < rank; i++)
            total *= dims[i];
        *rows = total;
    } else {
        *rows = dims[1] == 4 ? dims[0] : dims[1];
    }
    if (cols)
        *cols = want_rank == 2 && dims[1] != 4 ? 0 : 4; /* 0: stored as (4, N) */
    return RSV_OK;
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
    snprintf(buf, size, "(");
    for (int i = 0; i < rank; i++) {
        const size_t len = strlen(buf);
        snprintf(buf + len, size - len, "%s%llu", i ? " x " : "", (unsigned long long)dims[i]);
    }
    const size_t len = strlen(buf);
    snprintf(buf + len, size - len, ")");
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

/* Reads rows [start, start+n) of a column (raveled in C order: for one of rank > 1, start
 * and n are whole slices along its first axis), an (N, 4) dataset (cols 4) or a (4, N) one
 * (cols 0: transposed into rows of 4) into `buf` as `mem_type`. */
static rsv_status read_rows(hdf5_source *src, hid_t d, const char *path, hsize_t start,
                            hsize_t n, hsize_t cols, hid_t mem_type, void *buf)
{
    hid_t fspace = H5Dget_space(d);
    const int frank = H5Sget_simple_extent_ndims(fspace);
    hsize_t off[H5S_MAX_RANK] = {start, 0}, cnt[H5S_MAX_RANK] = {n, cols}, dims[H5S_MAX_RANK] = {0};
    H5Sget_simple_extent_dims(fspace, dims, NULL);
    double *transposed = NULL;
    if (cols == 1 && frank > 1) { /* whole slices along the first axis */
        hsize_t slice = 1;
        for (int i = 1; i < frank; i++) {
            slice *= dims[i];
            off[i] = 0;
            cnt[i] = dims[i];
        }
        off[0] = start / slice;
        cnt[0] = n / slice;
    } else if (cols == 0) { /* (4, N): the four rows' columns [start, start + n) */
        off[0] = 0;
        off[1] = start;
        cnt[0] = 4;
        cnt[1] = n;
        transposed = malloc((n ? n : 1) * 4 * sizeof *transposed);
        if (!transposed) {
            H5Sclose(fspace);
            return rsv__fail(&src->ds->err, RSV_ERR_NOMEM, "%s: out of memory for %llu rows",
                             src->file, (unsigned long long)n);
        }
    }
    const hsize_t mcnt[2] = {n, 4};
    hid_t mspace = H5Screate_simple(cols == 1 ? 1 : 2, mcnt, NULL);
    herr_t st = H5Sselect_hyperslab(fspace, H5S_SELECT_SET, off, NULL, cnt, NULL);
    if (st >= 0)
        st = H5Dread(d, mem_type, mspace, fspace, H5P_DEFAULT, transposed ? (void *)transposed : buf);
    H5Sclose(mspace);
    H5Sclose(fspace);
    if (transposed && st >= 0) {
        double *out = buf;
        for (hsize_t i = 0; i < n; i++)
            for (int c = 0; c < 4; c++)
                out[4 * i + (hsize_t)c] = transposed[(hsize_t)c * n + i];
    }
    free(transposed);
    if (st < 0) {
        char what[NAME_SIZE + 96];
        snprintf(what, sizeof what, "reading %s rows %llu..%llu failed (truncated or damaged?)",
                 path, (unsigned long long)start, (unsigned long long)(start + n - 1));
        return fail_hdf5(src, RSV_ERR_FORMAT, what);
    }
    return RSV_OK;
}

/* The origin of the float32 offsets is the centre of the kept samples of the first block
 * (rsv__dataset_append_batch), so it should see a good part of the file: the first
 * RSV__FIRST_READ_BLOCK rows are read once ahead, in small blocks, for their kept bounds only
 * (re-reading them costs ~1/100 of a large file's load; a large first block cost more in page
 * faults, bench/RESULTS.md). `cols` 1: d[0..3] are the columns; 4: d[0] is the (N, 4) matrix.
 * buf holds `batch` rows. */
static rsv_status prescan_origin(hdf5_source *src, const hid_t *d, const char *const *paths,
                                 hsize_t cols, hsize_t total, hsize_t batch, double *buf)
{
    rsv_dataset *ds = src->ds;
    if (ds->origin_set || ds->count > 0)
        return RSV_OK;
    hsize_t upto = total < RSV__FIRST_READ_BLOCK ? total : RSV__FIRST_READ_BLOCK;
    upto -= upto % src->align; /* whole slices of every column */
    if (upto <= batch)
        return RSV_OK; /* the first block is all of it: nothing to gain */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    size_t kept = 0;
    for (hsize_t start = 0; start < upto; start += batch) {
        const hsize_t n = upto - start < batch ? upto - start : batch;
        if (cols == 1) {
            RSV__TRY(read_rows(src, d[3], paths[3], start, n, 1, H5T_NATIVE_DOUBLE, buf + 3 * n));
            if (!rsv__dataset_intensity_keeps(ds, n, buf + 3 * n, 0))
                continue; /* nothing kept: the coordinates are not needed */
            for (int c = 0; c < 3; c++)
                RSV__TRY(read_rows(src, d[c], paths[c], start, n, 1, H5T_NATIVE_DOUBLE, buf + c * n));
            kept += rsv__dataset_kept_bounds(ds, n, 1, buf, buf + n, buf + 2 * n, buf + 3 * n, lo, hi, NULL);
        } else {
            RSV__TRY(read_rows(src, d[0], paths[0], start, n, src->matrix_cols, H5T_NATIVE_DOUBLE, buf));
            kept += rsv__dataset_kept_bounds(ds, n, 4, buf, buf + 1, buf + 2, buf + 3, lo, hi, NULL);
        }
    }
    if (kept) {
        for (int a = 0; a < 3; a++)
            ds->origin[a] = 0.5 * (lo[a] + hi[a]) * src->q_scale;
        ds->origin_set = 1;
    }
    return RSV_OK;
}

/* Storage bytes of a dataset (compressed size on disk). */
static double storage_bytes(hid_t d) { return (double)H5Dget_storage_size(d); }

/* The units of Q: the option, else the 'units' attribute of the Q dataset at `path` (none:
 * 1/angstrom); sets src->q_scale. Units it does not know are an error. */
static rsv_status read_units(hdf5_source *src, hid_t d, const char *path)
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
    else if (ds->options.units == RSV_UNITS_ANGSTROM && have && rsv_q_units_parse(units) != RSV_UNITS_ANGSTROM)
        snprintf(src->q_note, sizeof src->q_note, "; Q taken as 1/angstrom (--units; the file says '%.30s')", units);
    snprintf(ds->units, sizeof ds->units, "1/angstrom");
    return RSV_OK;
}

/* Scales n coordinate triples (x, y, z at buf[i*stride + c*cstride]) into 1/angstrom. */
static void scale_q(const hdf5_source *src, double *buf, size_t n, size_t stride, size_t cstride)
{
    if (src->q_scale == 1)
        return;
    for (size_t i = 0; i < n; i++)
        for (size_t c = 0; c < 3; c++)
            buf[i * stride + c * cstride] *= src->q_scale;
}

static rsv_status read_column_group(hdf5_source *src, const char *group, const column_names *cn)
{
    rsv_dataset *ds = src->ds;
    const char *labels[5] = {cn->q[0], cn->q[1], cn->q[2], cn->intensity, cn->frame};
    int ncols = cn->frame[0] && ds->options.keep_frames ? 5 : 4;
    hid_t d[5] = {-1, -1, -1, -1, -1};
    char paths[5][2 * NAME_SIZE];
    hsize_t rows[5] = {0};
    rsv_status st = RSV_OK;
    for (int c = 0; c < ncols && st == RSV_OK; c++) {
        join_path(paths[c], sizeof paths[c], group, labels[c]);
        st = open_numeric(src, paths[c], 1, &d[c], &rows[c], NULL);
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
        RSV__FAIL_IF(align / g > ((hsize_t)1 << 40) / sl, &ds->err, RSV_ERR_FORMAT,
                     "%s: the columns' shapes have no common read size", src->file);
        align = align / g * sl;
        if (c == 3) {
            islice = sl;
            hid_t sp = H5Dget_space(d[3]);
            axis_frames = ncols == 4 && ds->options.keep_frames && H5Sget_simple_extent_ndims(sp) >= 3;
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
        double bytes_per_row = 0, intensity_per_row = total ? storage_bytes(d[3]) / (double)total : 0;
        for (int c = 0; c < ncols; c++)
            bytes_per_row += total ? storage_bytes(d[c]) / (double)total : 0;
        buf = malloc((batch ? batch : 1) * 4 * sizeof(double));
        frames = ncols == 5 || axis_frames ? malloc((batch ? batch : 1) * sizeof(int32_t)) : NULL;
        if (!buf || ((ncols == 5 || axis_frames) && !frames))
            st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory for a batch of %llu samples",
                           src->file, (unsigned long long)batch);
        const char *const names[4] = {paths[0], paths[1], paths[2], paths[3]};
        if (st == RSV_OK)
            st = prescan_origin(src, d, names, 1, total, batch, buf);
        for (hsize_t start = 0; st == RSV_OK && start < total; start += batch) {
            hsize_t n = total - start < batch ? total - start : batch;
            /* the intensities first: a block that keeps nothing (most of a thresholded scan)
             * is counted from them alone, its coordinates and frames not read */
            st = read_rows(src, d[3], paths[3], start, n, 1, H5T_NATIVE_DOUBLE, buf + 3 * n);
            const int keeps = st == RSV_OK && rsv__dataset_intensity_keeps(ds, n, buf + 3 * n, 1);
            for (int c = 0; c < 3 && keeps && st == RSV_OK; c++)
                st = read_rows(src, d[c], paths[c], start, n, 1, H5T_NATIVE_DOUBLE, buf + c * n);
            if (st == RSV_OK && keeps)
                scale_q(src, buf, n, 1, n);
            if (st == RSV_OK && !keeps) {
                ds->report.bytes_read += (uint64_t)(intensity_per_row * (double)n);
                ds->report.batches++;
                continue;
            }
            if (st == RSV_OK && ncols == 5)
                st = read_rows(src, d[4], paths[4], start, n, 1, H5T_NATIVE_INT32, frames);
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

static rsv_status read_matrix(hdf5_source *src, const char *path)
{
    rsv_dataset *ds = src->ds;
    hid_t d;
    hsize_t total, cols;
    RSV__TRY(open_numeric(src, path, 2, &d, &total, &cols));
    src->matrix_cols = cols;
    if (read_units(src, d, path) != RSV_OK) {
        H5Dclose(d);
        return RSV_ERR_FORMAT;
    }
    snprintf(ds->source, sizeof ds->source, "%s:%s (%s: Qx, Qy, Qz, I%s)", src->file, path,
             cols ? "N x 4" : "4 x N", src->q_note);
    const hsize_t block = rsv__read_block(ds->options.batch_size, 0);
    const hsize_t batch = total < block ? total : block;
    const double bytes_per_row = total ? storage_bytes(d) / (double)total : 0;
    double *buf = malloc((batch ? batch : 1) * 4 * sizeof(double));
    rsv_status st = RSV_OK;
    if (!buf)
        st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory for a batch of %llu samples",
                       src->file, (unsigned long long)batch);
    if (st == RSV_OK)
        st = prescan_origin(src, &d, &path, 4, total, batch, buf);
    for (hsize_t start = 0; st == RSV_OK && start < total; start += batch) {
        hsize_t n = total - start < batch ? total - start : batch;
        st = read_rows(src, d, path, start, n, cols, H5T_NATIVE_DOUBLE, buf);
        if (st == RSV_OK) {
            scale_q(src, buf, n, 4, 1);
            st = rsv__dataset_append_batch(ds, n, 4, buf, buf + 1, buf + 2, buf + 3, NULL);
        }
        ds->report.bytes_read += (uint64_t)(bytes_per_row * (double)n);
        ds->report.batches++;
    }
    free(buf);
    H5Dclose(d);
    return st;
}

/* ---- choosing what to read ------------------------------------------------------------- */

/* A named object that is not there: what the file holds (as h5ls would list it, the first
 * few), the one whose path begins with the name given if any, and the form to use. */
static rsv_status fail_missing(hdf5_source *src, const char *object)
{
    object_list list = {0};
    H5Lvisit(src->fid, H5_INDEX_NAME, H5_ITER_NATIVE, list_object, &list);
    H5Eclear2(H5E_DEFAULT);
    char held[1024] = "", near[NAME_SIZE + 32] = "";
    const size_t want = strlen(object);
    for (size_t i = 0; i < list.count; i++) {
        char desc[NAME_SIZE + 64];
        describe_object(&list.items[i], desc, sizeof desc);
        list_append(held, sizeof held, desc);
        if (!near[0] && strncmp(list.items[i].path, object, want) == 0)
            snprintf(near, sizeof near, " (did you mean %s?)", list.items[i].path);
    }
    free(list.items);
    return rsv__fail(&src->ds->err, RSV_ERR_FORMAT,
                     "%s: no object %s in the file%s; it holds %s: name a group of qx, qy, qz, "
                     "intensity columns or an (N, 4) dataset as %s:/path",
                     src->file, object, near, held[0] ? held : "nothing", src->file);
}

static rsv_status load_named(hdf5_source *src, const char *object)
{
    rsv_dataset *ds = src->ds;
    if (H5Lexists(src->fid, object, H5P_DEFAULT) <= 0 && strcmp(object, "/") != 0) {
        H5Eclear2(H5E_DEFAULT);
        return fail_missing(src, object);
    }
    hid_t obj = H5Oopen(src->fid, object, H5P_DEFAULT);
    if (obj < 0)
        return fail_hdf5(src, RSV_ERR_FORMAT, "cannot open the named object");
    H5I_type_t type = H5Iget_type(obj);
    H5Oclose(obj);
    if (type == H5I_DATASET)
        return read_matrix(src, object);
    RSV__FAIL_IF(type != H5I_GROUP, &ds->err, RSV_ERR_FORMAT,
                 "%s: %s is neither a dataset nor a group", src->file, object);
    column_names cn;
    RSV__FAIL_IF(!group_columns(src->fid, object, &cn), &ds->err, RSV_ERR_FORMAT,
                 "%s: group %s lacks the columns qx, qy, qz and intensity (or I, data, or the "
                 "NeXus 'signal' dataset)",
                 src->file, object);
    return read_column_group(src, object, &cn);
}

static rsv_status load_detected(hdf5_source *src)
{
    rsv_dataset *ds = src->ds;
    object_list list = {0};
    object_entry root = {.path = "/", .is_group = 1};
    if (H5Lvisit(src->fid, H5_INDEX_NAME, H5_ITER_NATIVE, list_object, &list) < 0) {
        free(list.items);
        return fail_hdf5(src, RSV_ERR_FORMAT, "cannot list the objects in the file");
    }
    /* Candidates: column groups first (SPEC §1), else (N,4) datasets. */
    char groups[1024] = "", matrices[1024] = "", seen[1024] = "";
    int n_groups = 0, n_matrices = 0;
    const char *group_path = NULL, *matrix_path = NULL;
    column_names cn = {0}, cn_try;
    for (size_t i = 0; i <= list.count; i++) {
        const object_entry *e = i == list.count ? &root : &list.items[i];
        char desc[NAME_SIZE + 64];
        describe_object(e, desc, sizeof desc);
        if (!e->is_group)
            list_append(seen, sizeof seen, desc);
        if (e->is_group && group_columns(src->fid, e->path, &cn_try)) {
            if (n_groups++ == 0) {
                group_path = e->path;
                cn = cn_try;
            }
            list_append(groups, sizeof groups, e->path);
        } else if (!e->is_group && e->rank == 2 && (e->dims[1] == 4 || e->dims[0] == 4)) {
            if (n_matrices++ == 0)
                matrix_path = e->path;
            list_append(matrices, sizeof matrices, e->path);
        }
    }
    rsv_status st;
    if (n_groups == 1)
        st = read_column_group(src, group_path, &cn);
    else if (n_groups > 1)
        st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                       "%s: %d groups hold sample columns (%s); name one as %s:/path", src->file,
                       n_groups, groups, src->file);
    else if (n_matrices == 1)
        st = read_matrix(src, matrix_path);
    else if (n_matrices > 1)
        st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                       "%s: %d datasets have shape (N, 4) (%s); name one as %s:/path", src->file,
                       n_matrices, matrices, src->file);
    else
        st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                       "%s: no samples found: expected a group with 1-D qx, qy, qz, intensity "
                       "datasets or one (N, 4) dataset; the file has %s",
                       src->file, seen[0] ? seen : "no datasets");
    free(list.items);
    return st;
}

rsv_status rsv__load_hdf5(rsv_dataset *ds, const char *file, const char *object)
{
    rsv__hdf5_quiet();
    FILE *f = fopen(file, "rb");
    RSV__FAIL_IF(!f, &ds->err, RSV_ERR_IO, "%s: cannot open: %s", file, strerror(errno));
    unsigned char head[8] = {0};
    size_t got = fread(head, 1, sizeof head, f);
    fclose(f);
    RSV__FAIL_IF(got == 0, &ds->err, RSV_ERR_FORMAT, "%s: the file is empty", file);
    htri_t is_hdf5 = H5Fis_hdf5(file);
    H5Eclear2(H5E_DEFAULT);
    RSV__FAIL_IF(is_hdf5 <= 0, &ds->err, RSV_ERR_FORMAT,
                 "%s: not an HDF5 file (no HDF5 signature); text input needs a .csv, .txt, .tsv, "
                 ".xyz or .dat name",
                 file);
    hdf5_source src = {.ds = ds, .file = file, .q_scale = 1, .align = 1};
    src.fid = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (src.fid < 0)
        return fail_hdf5(&src, RSV_ERR_FORMAT, "cannot open as HDF5 (truncated or damaged?)");
    rsv_status st = object ? load_named(&src, object) : load_detected(&src);
    H5Fclose(src.fid);
    return st;
}
