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
    hsize_t width;     /* an (N, M) or (M, N) dataset: M, its columns */
    int transposed;    /* 1: (M, N), a column a row */
    int pick[4];       /* its columns that are Qx, Qy, Qz, I */
    int sorted[4];     /* those columns in file order, and each role's place among them */
    int rank[4];
    int in_order;      /* rank[a] == a: read straight into rows of (Qx, Qy, Qz, I) */
    int side_by_side;  /* sorted[k] consecutive: one block (an (N, 4) dataset's case) */
    double *scratch;   /* 4 values a row of a batch, when not in_order or transposed */
    char q_note[96];   /* what the conversion was, for the source line */
} hdf5_source;

static rsv_status fail_hdf5(hdf5_source *src, rsv_status status, const char *what)
{
    char detail[512];
    rsv__hdf5_detail(detail, sizeof detail);
    return rsv__fail(&src->ds->err, status, "%s: %s%s%s", src->file, what, detail[0] ? ": " : "",
                     detail);
}

/* In the probe's child (rsv__hdf5_probe): the rows read of each dataset (all of them
 * otherwise). A child process's own copy: the parent's never changes. */
static hsize_t probe_rows = (hsize_t)-1;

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

/* 1 if the group at `path` holds Qx, Qy, Qz and intensity datasets: those --columns names
 * if it names them, else the names RSV knows (the intensity: NeXus's 'signal' first); fills
 * *names (and the frame column, if the group has one RSV knows). */
static int group_columns(hid_t fid, const rsv__columns *want, const char *path, column_names *names)
{
    if (want->given && !rsv__columns_any_named(want))
        return 0; /* numbers name an (N, M) dataset's columns */
    hid_t g = H5Gopen2(fid, path, H5P_DEFAULT);
    if (g < 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    child_names *c = calloc(1, sizeof *c);
    const char **list = malloc(256 * sizeof *list);
    int ok = 0;
    if (c && list && H5Literate(g, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, collect_child, c) >= 0) {
        memset(names, 0, sizeof *names);
        for (int i = 0; i < c->count; i++)
            list[i] = c->names[i];
        char signal[NAME_SIZE] = "";
        rsv__hdf5_read_string_attr(g, "signal", signal, sizeof signal);
        ok = 1;
        for (int a = 0; a < 4 && ok; a++) {
            const int k = !want->given ? rsv__column_find(list, c->count, a, signal)
                          : want->index[a] < 0 ? rsv__column_named(list, c->count, want->name[a])
                                               : -1;
            ok = k >= 0;
            if (ok)
                strcpy(a < 3 ? names->q[a] : names->intensity, c->names[k]);
        }
        const int k = ok ? rsv__column_find(list, c->count, RSV__COL_FRAME, NULL) : -1;
        if (k >= 0)
            strcpy(names->frame, c->names[k]);
    }
    H5Eclear2(H5E_DEFAULT);
    free(list);
    free(c);
    H5Gclose(g);
    return ok;
}

/* How an (a, b) dataset holds the samples: (N, 4) or (4, N) without --columns; with its
 * numbers, the columns along the shorter axis (the second on a tie), which must hold them.
 * Fills width/transposed/pick; 0 if it cannot. */
static int matrix_layout(const rsv__columns *want, const hsize_t dims[2], hsize_t *width,
                         int *transposed, int pick[4])
{
    for (int a = 0; a < 4; a++)
        pick[a] = want->given ? want->index[a] : a;
    if (!want->given) {
        *transposed = dims[1] != 4;
        *width = 4;
        return dims[1] == 4 || dims[0] == 4;
    }
    if (rsv__columns_any_named(want))
        return 0;
    *transposed = dims[0] < dims[1]; /* the samples along the longer axis */
    *width = *transposed ? dims[0] : dims[1];
    return *width > (hsize_t)rsv__columns_max_index(want);
}

static void join_path(char *out, size_t size, const char *group, const char *name)
{
    size_t len = strlen(group);
    snprintf(out, size, "%s%s%s", group, (len && group[len - 1] == '/') ? "" : "/", name);
}

/* A size the file cannot hold is refused before anything is read: chunks never written (HDF5
 * makes up their values from the fill value: a 4 KB file may declare 10^12 samples) or more
 * than any compression packs into the storage. */
static rsv_status check_declared(hdf5_source *src, hid_t d, const char *path, int rank,
                                 const hsize_t *dims)
{
    rsv_dataset *ds = src->ds;
    hsize_t declared = rank > 0 ? 1 : 0;
    for (int i = 0; i < rank; i++)
        declared = dims[i] && declared > ((hsize_t)1 << 62) / dims[i] ? ((hsize_t)1 << 62) : declared * dims[i];
    /* written: every chunk of a chunked dataset (compressed ones never count as wholly
     * "allocated"), the storage of a contiguous one */
    H5D_space_status_t alloc = H5D_SPACE_STATUS_ERROR;
    herr_t known = H5Dget_space_status(d, &alloc);
    hid_t dcpl = H5Dget_create_plist(d);
    if (dcpl >= 0 && H5Pget_layout(dcpl) == H5D_CHUNKED && rank > 0) {
        hsize_t chunk[H5S_MAX_RANK] = {0}, expected = 1, written = 0;
        const int crank = H5Pget_chunk(dcpl, H5S_MAX_RANK, chunk);
        for (int i = 0; i < crank && i < rank; i++)
            expected = chunk[i] ? (expected > ((hsize_t)1 << 62) / (dims[i] / chunk[i] + 1)
                                       ? ((hsize_t)1 << 62)
                                       : expected * ((dims[i] + chunk[i] - 1) / chunk[i]))
                                : expected;
        hid_t all = H5Dget_space(d); /* (HDF5 1.10 refuses H5S_ALL here) */
        known = all >= 0 ? H5Dget_num_chunks(d, all, &written) : -1;
        if (all >= 0)
            H5Sclose(all);
        alloc = known >= 0 && written >= expected ? H5D_SPACE_STATUS_ALLOCATED
              : written == 0 ? H5D_SPACE_STATUS_NOT_ALLOCATED : H5D_SPACE_STATUS_PART_ALLOCATED;
    }
    if (dcpl >= 0)
        H5Pclose(dcpl);
    H5Eclear2(H5E_DEFAULT);
    hid_t ftype = H5Dget_type(d);
    const double element = ftype >= 0 ? (double)H5Tget_size(ftype) : 1;
    if (ftype >= 0)
        H5Tclose(ftype);
    const double stored = (double)H5Dget_storage_size(d);
    if (declared > 0 && known >= 0 && alloc != H5D_SPACE_STATUS_ALLOCATED) {
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: dataset %s declares %llu values but %s of its storage was ever "
                         "written (HDF5 would make up the rest from its fill value): a damaged or "
                         "hostile file",
                         src->file, path, (unsigned long long)declared,
                         alloc == H5D_SPACE_STATUS_NOT_ALLOCATED ? "none" : "only part");
    }
    if (declared > 0 && (double)declared * element > 4096.0 * (stored + 4096)) {
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: dataset %s declares %llu values (%.3g bytes) in %.0f bytes of storage, "
                         "more than any compression packs: a damaged or hostile file",
                         src->file, path, (unsigned long long)declared, (double)declared * element, stored);
    }
    return RSV_OK;
}

/* Opens a dataset and checks it is numeric with the expected rank. Reports its length
 * (first dimension) and second dimension. */
static rsv_status open_numeric(hdf5_source *src, const char *path, int want_rank, hid_t *out,
                               hsize_t *rows)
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
    const int matrix_ok = want_rank == 2 && rank == 2 &&
                          matrix_layout(&ds->columns, dims, &src->width, &src->transposed, src->pick);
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
        char expected[160] = "a column (any shape)";
        const hsize_t width = rank == 2 ? (dims[0] < dims[1] ? dims[0] : dims[1]) : 0;
        if (want_rank == 2 && !ds->columns.given)
            snprintf(expected, sizeof expected, "(N, 4) or (4, N) with Qx, Qy, Qz, I%s",
                     rank == 2 ? "; say which of its columns are Qx, Qy, Qz and I with --columns "
                                 "(0-based numbers, e.g. --columns 0,1,2,3)" : "");
        else if (want_rank == 2 && rsv__columns_any_named(&ds->columns))
            snprintf(expected, sizeof expected, "a group whose datasets --columns names (a "
                     "dataset's columns have no names: give 0-based numbers)");
        else if (want_rank == 2 && rank == 2)
            snprintf(expected, sizeof expected, "a column %d for --columns, but its columns are 0 "
                     "to %llu (along its shorter axis)", rsv__columns_max_index(&ds->columns),
                     (unsigned long long)width - 1);
        else if (want_rank == 2)
            snprintf(expected, sizeof expected, "(N, M) with M > %d for --columns",
                     rsv__columns_max_index(&ds->columns));
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: dataset %s has shape (%s); expected %s", src->file, path, shape,
                         expected);
    }
    if (check_declared(src, d, path, rank, dims) != RSV_OK) {
        H5Dclose(d);
        return RSV_ERR_FORMAT;
    }
    *out = d;
    if (want_rank == 1) { /* raveled in C order */
        hsize_t total = 1;
        for (int i = 0; i < rank; i++)
            total *= dims[i];
        *rows = total;
    } else {
        *rows = src->transposed ? dims[1] : dims[0];
    }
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

static rsv_status fail_read(hdf5_source *src, const char *path, hsize_t start, hsize_t n)
{
    char what[NAME_SIZE + 96];
    snprintf(what, sizeof what, "reading %s rows %llu..%llu failed (truncated or damaged?)", path,
             (unsigned long long)start, (unsigned long long)(start + n - 1));
    return fail_hdf5(src, RSV_ERR_FORMAT, what);
}

/* Reads samples [start, start+n) of a column (raveled in C order: for one of rank > 1, start
 * and n are whole slices along its first axis) into `buf` as `mem_type`. */
static rsv_status read_rows(hdf5_source *src, hid_t d, const char *path, hsize_t start,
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
static rsv_status matrix_plan(hdf5_source *src, hsize_t batch)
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
        src->side_by_side = src->side_by_side && (a == 0 || src->sorted[a] == src->sorted[a - 1] + 1);
    }
    src->scratch = NULL;
    if (src->transposed || !src->in_order) {
        src->scratch = malloc((batch ? batch : 1) * 4 * sizeof *src->scratch);
        RSV__FAIL_IF(!src->scratch, &src->ds->err, RSV_ERR_NOMEM, "%s: out of memory for %llu rows",
                     src->file, (unsigned long long)batch);
    }
    return RSV_OK;
}

/* Reads samples [start, start+n) of an (N, M) or (M, N) dataset as rows of (Qx, Qy, Qz, I)
 * into buf[4n], as matrix_plan says: only the four chosen columns are read (one block when
 * they are side by side, as in an (N, 4) dataset). */
static rsv_status read_matrix_rows(hdf5_source *src, hid_t d, const char *path, hsize_t start,
                                   hsize_t n, double *buf)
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
static rsv_status prescan_origin(hdf5_source *src, const hid_t *d, const char *const *paths,
                                 hsize_t cols, hsize_t total, hsize_t batch, double *buf)
{
    rsv_dataset *ds = src->ds;
    if (ds->origin_set || ds->count > 0)
        return RSV_OK;
    hsize_t upto = total < RSV__FIRST_READ_BLOCK ? total : RSV__FIRST_READ_BLOCK;
    upto = upto < probe_rows ? upto : probe_rows;
    upto -= upto % src->align; /* whole slices of every column */
    if (upto <= batch)
        return RSV_OK; /* the first block is all of it: nothing to gain */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    size_t kept = 0;
    for (hsize_t start = 0; start < upto; start += batch) {
        const hsize_t n = upto - start < batch ? upto - start : batch;
        if (cols == 1) {
            RSV__TRY(read_rows(src, d[3], paths[3], start, n, H5T_NATIVE_DOUBLE, buf + 3 * n));
            if (!rsv__dataset_intensity_keeps(ds, n, buf + 3 * n, 0))
                continue; /* nothing kept: the coordinates are not needed */
            for (int c = 0; c < 3; c++)
                RSV__TRY(read_rows(src, d[c], paths[c], start, n, H5T_NATIVE_DOUBLE, buf + c * n));
            kept += rsv__dataset_kept_bounds(ds, n, 1, buf, buf + n, buf + 2 * n, buf + 3 * n, lo, hi, NULL);
        } else {
            RSV__TRY(read_matrix_rows(src, d[0], paths[0], start, n, buf));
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
        st = open_numeric(src, paths[c], 1, &d[c], &rows[c]);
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
        for (hsize_t start = 0; st == RSV_OK && start < total && start < probe_rows; start += batch) {
            hsize_t n = total - start < batch ? total - start : batch;
            /* the intensities first: a block that keeps nothing (most of a thresholded scan)
             * is counted from them alone, its coordinates and frames not read */
            st = read_rows(src, d[3], paths[3], start, n, H5T_NATIVE_DOUBLE, buf + 3 * n);
            const int keeps = st == RSV_OK && rsv__dataset_intensity_keeps(ds, n, buf + 3 * n, 1);
            for (int c = 0; c < 3 && keeps && st == RSV_OK; c++)
                st = read_rows(src, d[c], paths[c], start, n, H5T_NATIVE_DOUBLE, buf + c * n);
            if (st == RSV_OK && keeps)
                scale_q(src, buf, n, 1, n);
            if (st == RSV_OK && !keeps) {
                ds->report.bytes_read += (uint64_t)(intensity_per_row * (double)n);
                ds->report.batches++;
                continue;
            }
            if (st == RSV_OK && ncols == 5)
                st = read_rows(src, d[4], paths[4], start, n, H5T_NATIVE_INT32, frames);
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
    hsize_t total;
    RSV__TRY(open_numeric(src, path, 2, &d, &total));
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
    const double bytes_per_row = total ? storage_bytes(d) / (double)total * 4 / (double)src->width : 0;
    double *buf = malloc((batch ? batch : 1) * 4 * sizeof(double));
    rsv_status st = RSV_OK;
    if (!buf)
        st = rsv__fail(&ds->err, RSV_ERR_NOMEM, "%s: out of memory for a batch of %llu samples",
                       src->file, (unsigned long long)batch);
    if (st == RSV_OK)
        st = matrix_plan(src, batch);
    if (st == RSV_OK)
        st = prescan_origin(src, &d, &path, 4, total, batch, buf);
    for (hsize_t start = 0; st == RSV_OK && start < total && start < probe_rows; start += batch) {
        hsize_t n = total - start < batch ? total - start : batch;
        st = read_matrix_rows(src, d, path, start, n, buf);
        if (st == RSV_OK) {
            scale_q(src, buf, n, 4, 1);
            st = rsv__dataset_append_batch(ds, n, 4, buf, buf + 1, buf + 2, buf + 3, NULL);
        }
        ds->report.bytes_read += (uint64_t)(bytes_per_row * (double)n);
        ds->report.batches++;
    }
    free(buf);
    free(src->scratch);
    src->scratch = NULL;
    H5Dclose(d);
    return st;
}

/* ---- choosing what to read ------------------------------------------------------------- */

/* The edit distance of a and b (their first 127 bytes). */
static size_t edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b), row[128];
    la = la > 127 ? 127 : la;
    lb = lb > 127 ? 127 : lb;
    for (size_t j = 0; j <= lb; j++)
        row[j] = j;
    for (size_t i = 1; i <= la; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= lb; j++) {
            const size_t up = row[j], sub = diag + (a[i - 1] != b[j - 1]);
            const size_t del = up + 1, ins = row[j - 1] + 1;
            row[j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
            diag = up;
        }
    }
    return row[lb];
}

/* A named object that is not there: what the file holds (as h5ls would list it, the first
 * few), the nearest path (one that begins with the name given, else the fewest edits) and
 * the form to use. */
static rsv_status fail_missing(hdf5_source *src, const char *object)
{
    object_list list = {0};
    H5Lvisit(src->fid, H5_INDEX_NAME, H5_ITER_NATIVE, list_object, &list);
    H5Eclear2(H5E_DEFAULT);
    char held[1024] = "", near[NAME_SIZE + 32] = "";
    const size_t want = strlen(object);
    size_t best = (size_t)-1;
    for (size_t i = 0; i < list.count; i++) {
        char desc[NAME_SIZE + 64];
        describe_object(&list.items[i], desc, sizeof desc);
        list_append(held, sizeof held, desc);
        /* the nearest path: one that begins with the name, else the fewest edits (at most
         * about a third of the name's length) */
        const char *path = list.items[i].path;
        const size_t d = strncmp(path, object, want) == 0 ? 0 : edit_distance(path, object);
        if (d < best && d <= (want + 2) / 3) {
            best = d;
            snprintf(near, sizeof near, " (did you mean %s?)", path);
        }
    }
    free(list.items);
    return rsv__fail(&src->ds->err, RSV_ERR_FORMAT,
                     "%s: no object %s in the file%s; it holds %s: name a group of qx, qy, qz, "
                     "intensity columns or an (N, 4) dataset as %s:/path",
                     src->file, object, near, held[0] ? held : "nothing", src->file);
}

/* A named group without the columns: what it holds and what was looked for. */
static rsv_status fail_group(hdf5_source *src, const char *object)
{
    rsv_dataset *ds = src->ds;
    child_names *c = calloc(1, sizeof *c);
    char held[512] = "", missing[4 * RSV__COLUMN_NAME + 16] = "";
    hid_t g = H5Gopen2(src->fid, object, H5P_DEFAULT);
    if (c && g >= 0 && H5Literate(g, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, collect_child, c) >= 0)
        for (int i = 0; i < c->count; i++)
            list_append(held, sizeof held, c->names[i]);
    if (g >= 0)
        H5Gclose(g);
    H5Eclear2(H5E_DEFAULT);
    const rsv__columns *want = &ds->columns;
    const char *names[256];
    for (int i = 0; c && i < c->count; i++)
        names[i] = c->names[i];
    for (int a = 0; want->given && a < 4; a++) /* what --columns names that the group lacks */
        if (want->index[a] < 0 && (!c || rsv__column_named(names, c->count, want->name[a]) < 0))
            list_append(missing, sizeof missing, want->name[a]);
    free(c);
    char given[4 * RSV__COLUMN_NAME + 8];
    rsv__columns_text(want, given, sizeof given);
    if (want->given && !rsv__columns_any_named(want))
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: %s is a group, whose columns are its datasets: give --columns their "
                         "names, not numbers (it holds %s)",
                         src->file, object, held[0] ? held : "nothing");
    if (want->given)
        return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                         "%s: group %s has no dataset %s of --columns %s (it holds %s)", src->file,
                         object, missing, given, held[0] ? held : "nothing");
    return rsv__fail(&ds->err, RSV_ERR_FORMAT,
                     "%s: group %s lacks the columns qx, qy, qz and intensity (or I, data, counts, "
                     "or the NeXus 'signal' dataset); it holds %s: say which are Qx, Qy, Qz and I "
                     "with --columns",
                     src->file, object, held[0] ? held : "nothing");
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
    if (!group_columns(src->fid, &ds->columns, object, &cn))
        return fail_group(src, object);
    return read_column_group(src, object, &cn);
}

static int matrix_fits(const rsv__columns *want, const hsize_t dims[2])
{
    hsize_t width;
    int transposed, pick[4];
    return matrix_layout(want, dims, &width, &transposed, pick);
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
    /* Candidates: column groups first (conventions §1), else (N,4) datasets. */
    char groups[1024] = "", matrices[1024] = "", seen[1024] = "";
    int n_groups = 0, n_matrices = 0;
    const char *group_path = NULL, *matrix_path = NULL;
    column_names cn = {0}, cn_try;
    char table[NAME_SIZE + 64] = ""; /* the first 2-D dataset, for the hint */
    hsize_t table_width = 0;
    for (size_t i = 0; i <= list.count; i++) {
        const object_entry *e = i == list.count ? &root : &list.items[i];
        char desc[NAME_SIZE + 64];
        describe_object(e, desc, sizeof desc);
        if (!e->is_group)
            list_append(seen, sizeof seen, desc);
        if (!e->is_group && e->rank == 2 && !table[0]) {
            snprintf(table, sizeof table, "%s", desc);
            table_width = e->dims[0] < e->dims[1] ? e->dims[0] : e->dims[1];
        }
        if (e->is_group && group_columns(src->fid, &ds->columns, e->path, &cn_try)) {
            if (n_groups++ == 0) {
                group_path = e->path;
                cn = cn_try;
            }
            list_append(groups, sizeof groups, e->path);
        } else if (!e->is_group && e->rank == 2 && matrix_fits(&ds->columns, e->dims)) {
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
                       "%s: %d datasets have shape (N, %s) (%s); name one as %s:/path", src->file,
                       n_matrices, ds->columns.given ? "M" : "4", matrices, src->file);
    else {
        /* what to do: --columns for a table, numbers in range, names for 1-D datasets */
        const rsv__columns *want = &ds->columns;
        char hint[NAME_SIZE + 256];
        if (!want->given && table[0])
            snprintf(hint, sizeof hint, "; say which columns of %s are Qx, Qy, Qz and I with --columns "
                     "(0-based numbers, e.g. --columns 0,1,2,3)", table);
        else if (!want->given)
            snprintf(hint, sizeof hint, "; say which datasets are Qx, Qy, Qz and I with --columns "
                     "(their names, e.g. --columns Q_par,Q_perp,Q_z,counts)");
        else if (!rsv__columns_any_named(want) && table[0])
            snprintf(hint, sizeof hint, "; --columns takes column %d (0-based), but %s has columns "
                     "0 to %llu (along its shorter axis)", rsv__columns_max_index(want), table,
                     (unsigned long long)table_width - 1);
        else if (!rsv__columns_any_named(want))
            snprintf(hint, sizeof hint, "; --columns numbers name a 2-D dataset's columns, and the "
                     "file has none: name 1-D datasets instead");
        else
            snprintf(hint, sizeof hint, "; no group holds datasets named as --columns says");
        st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                       "%s: no samples found: expected a group with qx, qy, qz, intensity "
                       "datasets or one (N, 4) dataset%s; the file has %s",
                       src->file, hint, seen[0] ? seen : "no datasets");
    }
    free(list.items);
    return st;
}

typedef struct probe_job {
    const rsv_dataset *ds;
    const char *file, *object;
} probe_job;

/* The probe's child: the load itself, of the first rows of every dataset it reads (libhdf5
 * parses the metadata, its attributes and its first chunks, where a crafted file breaks it),
 * into a dataset of its own. */
static void probe_body(void *arg)
{
    const probe_job *job = arg;
    probe_rows = (hsize_t)1 << 16;
    rsv_dataset *tmp = rsv_dataset_create(&job->ds->options);
    if (tmp)
        rsv__load_hdf5(tmp, job->file, job->object);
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
    if (probe_rows == (hsize_t)-1) { /* (not in the probe's child itself) */
        probe_job job = {ds, file, object};
        RSV__TRY(rsv__hdf5_probe(&ds->err, file, probe_body, &job));
    }
    hdf5_source src = {.ds = ds, .file = file, .q_scale = 1, .align = 1};
    src.fid = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (src.fid < 0)
        return fail_hdf5(&src, RSV_ERR_FORMAT, "cannot open as HDF5 (truncated or damaged?)");
    rsv_status st = object ? load_named(&src, object) : load_detected(&src);
    H5Fclose(src.fid);
    return st;
}
