/* load_hdf5_objects.c — what an HDF5 file holds, for the loader: its groups and datasets
 * (listed for detection and messages), the columns RSV knows or --columns names inside a
 * group, and how an (N, M) dataset holds the samples. Reads no samples. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "load_hdf5.h"

/* ---- listing the file ------------------------------------------------------------------ */

herr_t rsv__hdf5_list_object(hid_t root, const char *name, const H5L_info_t *info, void *data)
{
    rsv__hdf5_object_list *list = data;
    if (info->type != H5L_TYPE_HARD)
        return 0;
    hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
    if (obj < 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    rsv__hdf5_object e = {0};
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
        rsv__hdf5_object *p = realloc(list->items, cap * sizeof *p);
        if (!p)
            return -1;
        list->items = p;
        list->capacity = cap;
    }
    list->items[list->count++] = e;
    return 0;
}

void rsv__hdf5_describe_object(const rsv__hdf5_object *e, char *buf, size_t size)
{
    char shape[96];
    if (e->rank <= 3) /* the dims kept */
        rsv__hdf5_dims_text(e->dims, e->rank, shape, sizeof shape);
    else
        snprintf(shape, sizeof shape, "rank %d", e->rank);
    snprintf(buf, size, "%s (%s)", e->path, e->is_group ? "group" : shape);
}

/* Appends ", item" to a bounded list text. */
void rsv__hdf5_list_append(char *buf, size_t size, const char *item)
{
    size_t len = strlen(buf);
    if (len + 8 >= size)
        return;
    snprintf(buf + len, size - len, "%s%s", len ? ", " : "", item);
    if (strlen(buf) + 8 >= size)
        strcpy(buf + size - 8, ", ...");
}

/* ---- column groups --------------------------------------------------------------------- */

herr_t rsv__hdf5_collect_child(hid_t group, const char *name, const H5L_info_t *info, void *data)
{
    (void)group;
    (void)info;
    rsv__hdf5_child_names *c = data;
    if (c->count < 256)
        snprintf(c->names[c->count++], RSV__HDF5_NAME, "%s", name);
    return 0;
}

/* 1 if the group at `path` holds Qx, Qy, Qz and intensity datasets: those --columns names
 * if it names them, else the names RSV knows (the intensity: NeXus's 'signal' first); fills
 * *names (and the frame column, if the group has one RSV knows). */
int rsv__hdf5_group_columns(hid_t fid, const rsv__columns *want, const char *path,
                            rsv__hdf5_column_names *names)
{
    if (want->given && !rsv__columns_any_named(want))
        return 0; /* numbers name an (N, M) dataset's columns */
    hid_t g = H5Gopen2(fid, path, H5P_DEFAULT);
    if (g < 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    rsv__hdf5_child_names *c = calloc(1, sizeof *c);
    const char **list = malloc(256 * sizeof *list);
    int ok = 0;
    if (c && list &&
        H5Literate(g, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, rsv__hdf5_collect_child, c) >= 0) {
        memset(names, 0, sizeof *names);
        for (int i = 0; i < c->count; i++)
            list[i] = c->names[i];
        char signal[RSV__HDF5_NAME] = "";
        rsv__hdf5_read_string_attr(g, "signal", signal, sizeof signal);
        ok = 1;
        for (int a = 0; a < 4 && ok; a++) {
            const int k = !want->given         ? rsv__column_find(list, c->count, a, signal)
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
int rsv__hdf5_matrix_layout(const rsv__columns *want, const hsize_t dims[2], hsize_t *width,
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
