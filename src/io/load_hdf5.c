/* load_hdf5.c — samples from HDF5: a group of 1-D columns (NeXus NXdata) or an (N,4)
 * dataset, auto-detected or named, read in batches and filtered batch by batch. This file
 * chooses what to read (and says what the file holds when it finds nothing) and runs the
 * probe's child; the reading is in load_hdf5_*.c (load_hdf5.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "load_hdf5.h"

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
static rsv_status fail_missing(rsv__hdf5_source *src, const char *object)
{
    rsv__hdf5_object_list list = {0};
    H5Lvisit(src->fid, H5_INDEX_NAME, H5_ITER_NATIVE, rsv__hdf5_list_object, &list);
    H5Eclear2(H5E_DEFAULT);
    char held[1024] = "", near[RSV__HDF5_NAME + 32] = "";
    const size_t want = strlen(object);
    size_t best = (size_t)-1;
    for (size_t i = 0; i < list.count; i++) {
        char desc[RSV__HDF5_NAME + 64];
        rsv__hdf5_describe_object(&list.items[i], desc, sizeof desc);
        rsv__hdf5_list_append(held, sizeof held, desc);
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
static rsv_status fail_group(rsv__hdf5_source *src, const char *object)
{
    rsv_dataset *ds = src->ds;
    rsv__hdf5_child_names *c = calloc(1, sizeof *c);
    char held[512] = "", missing[4 * RSV__COLUMN_NAME + 16] = "";
    hid_t g = H5Gopen2(src->fid, object, H5P_DEFAULT);
    if (c && g >= 0 &&
        H5Literate(g, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, rsv__hdf5_collect_child, c) >= 0)
        for (int i = 0; i < c->count; i++)
            rsv__hdf5_list_append(held, sizeof held, c->names[i]);
    if (g >= 0)
        H5Gclose(g);
    H5Eclear2(H5E_DEFAULT);
    const rsv__columns *want = &ds->columns;
    const char *names[256];
    for (int i = 0; c && i < c->count; i++)
        names[i] = c->names[i];
    for (int a = 0; want->given && a < 4; a++) /* what --columns names that the group lacks */
        if (want->index[a] < 0 && (!c || rsv__column_named(names, c->count, want->name[a]) < 0))
            rsv__hdf5_list_append(missing, sizeof missing, want->name[a]);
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

static rsv_status load_named(rsv__hdf5_source *src, const char *object)
{
    rsv_dataset *ds = src->ds;
    if (H5Lexists(src->fid, object, H5P_DEFAULT) <= 0 && strcmp(object, "/") != 0) {
        H5Eclear2(H5E_DEFAULT);
        return fail_missing(src, object);
    }
    hid_t obj = H5Oopen(src->fid, object, H5P_DEFAULT);
    if (obj < 0)
        return rsv__hdf5_fail(src, RSV_ERR_FORMAT, "cannot open the named object");
    H5I_type_t type = H5Iget_type(obj);
    H5Oclose(obj);
    if (type == H5I_DATASET)
        return rsv__hdf5_read_matrix(src, object);
    RSV__FAIL_IF(type != H5I_GROUP, &ds->err, RSV_ERR_FORMAT,
                 "%s: %s is neither a dataset nor a group", src->file, object);
    rsv__hdf5_column_names cn;
    if (!rsv__hdf5_group_columns(src->fid, &ds->columns, object, &cn))
        return fail_group(src, object);
    return rsv__hdf5_read_column_group(src, object, &cn);
}

static int matrix_fits(const rsv__columns *want, const hsize_t dims[2])
{
    hsize_t width;
    int transposed, pick[4];
    return rsv__hdf5_matrix_layout(want, dims, &width, &transposed, pick);
}

static rsv_status load_detected(rsv__hdf5_source *src)
{
    rsv_dataset *ds = src->ds;
    rsv__hdf5_object_list list = {0};
    rsv__hdf5_object root = {.path = "/", .is_group = 1};
    if (H5Lvisit(src->fid, H5_INDEX_NAME, H5_ITER_NATIVE, rsv__hdf5_list_object, &list) < 0) {
        free(list.items);
        return rsv__hdf5_fail(src, RSV_ERR_FORMAT, "cannot list the objects in the file");
    }
    /* Candidates: column groups first (conventions §1), else (N,4) datasets. */
    char groups[1024] = "", matrices[1024] = "", seen[1024] = "";
    int n_groups = 0, n_matrices = 0;
    const char *group_path = NULL, *matrix_path = NULL;
    rsv__hdf5_column_names cn = {0}, cn_try;
    char table[RSV__HDF5_NAME + 64] = ""; /* the first 2-D dataset, for the hint */
    hsize_t table_width = 0;
    for (size_t i = 0; i <= list.count; i++) {
        const rsv__hdf5_object *e = i == list.count ? &root : &list.items[i];
        char desc[RSV__HDF5_NAME + 64];
        rsv__hdf5_describe_object(e, desc, sizeof desc);
        if (!e->is_group)
            rsv__hdf5_list_append(seen, sizeof seen, desc);
        if (!e->is_group && e->rank == 2 && !table[0]) {
            snprintf(table, sizeof table, "%s", desc);
            table_width = e->dims[0] < e->dims[1] ? e->dims[0] : e->dims[1];
        }
        if (e->is_group && rsv__hdf5_group_columns(src->fid, &ds->columns, e->path, &cn_try)) {
            if (n_groups++ == 0) {
                group_path = e->path;
                cn = cn_try;
            }
            rsv__hdf5_list_append(groups, sizeof groups, e->path);
        } else if (!e->is_group && e->rank == 2 && matrix_fits(&ds->columns, e->dims)) {
            if (n_matrices++ == 0)
                matrix_path = e->path;
            rsv__hdf5_list_append(matrices, sizeof matrices, e->path);
        }
    }
    rsv_status st;
    if (n_groups == 1)
        st = rsv__hdf5_read_column_group(src, group_path, &cn);
    else if (n_groups > 1)
        st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                       "%s: %d groups hold sample columns (%s); name one as %s:/path", src->file,
                       n_groups, groups, src->file);
    else if (n_matrices == 1)
        st = rsv__hdf5_read_matrix(src, matrix_path);
    else if (n_matrices > 1)
        st = rsv__fail(&ds->err, RSV_ERR_FORMAT,
                       "%s: %d datasets have shape (N, %s) (%s); name one as %s:/path", src->file,
                       n_matrices, ds->columns.given ? "M" : "4", matrices, src->file);
    else {
        /* what to do: --columns for a table, numbers in range, names for 1-D datasets */
        const rsv__columns *want = &ds->columns;
        char hint[RSV__HDF5_NAME + 256];
        if (!want->given && table[0])
            snprintf(hint, sizeof hint,
                     "; say which columns of %s are Qx, Qy, Qz and I with --columns "
                     "(0-based numbers, e.g. --columns 0,1,2,3)",
                     table);
        else if (!want->given)
            snprintf(hint, sizeof hint,
                     "; say which datasets are Qx, Qy, Qz and I with --columns "
                     "(their names, e.g. --columns Q_par,Q_perp,Q_z,counts)");
        else if (!rsv__columns_any_named(want) && table[0])
            snprintf(hint, sizeof hint,
                     "; --columns takes column %d (0-based), but %s has columns "
                     "0 to %llu (along its shorter axis)",
                     rsv__columns_max_index(want), table, (unsigned long long)table_width - 1);
        else if (!rsv__columns_any_named(want))
            snprintf(hint, sizeof hint,
                     "; --columns numbers name a 2-D dataset's columns, and the "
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

/* Opens the file and reads what `object` names (NULL: what it holds), at most `max_rows` rows
 * of each dataset. */
static rsv_status load_file(rsv_dataset *ds, const char *file, const char *object, hsize_t max_rows)
{
    rsv__hdf5_source src = {.ds = ds, .file = file, .max_rows = max_rows, .q_scale = 1, .align = 1};
    src.fid = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (src.fid < 0)
        return rsv__hdf5_fail(&src, RSV_ERR_FORMAT, "cannot open as HDF5 (truncated or damaged?)");
    rsv_status st = object ? load_named(&src, object) : load_detected(&src);
    H5Fclose(src.fid);
    return st;
}

typedef struct probe_job {
    const rsv_dataset *ds;
    const char *file, *object;
} probe_job;

/* The probe's child: the load itself, of the first rows of every dataset it reads (libhdf5
 * parses the metadata, its attributes and its first chunks, where a crafted file breaks it),
 * into a dataset of its own (never freed: the child exits). */
static void probe_body(void *arg)
{
    const probe_job *job = arg;
    rsv_dataset *tmp = rsv_dataset_create(&job->ds->options);
    if (tmp)
        load_file(tmp, job->file, job->object, (hsize_t)1 << 16);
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
    probe_job job = {ds, file, object};
    RSV__TRY(rsv__hdf5_probe(&ds->err, file, probe_body, &job));
    return load_file(ds, file, object, (hsize_t)-1);
}
