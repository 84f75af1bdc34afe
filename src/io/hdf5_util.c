/* hdf5_util.c — quiet HDF5 errors, error detail, string attributes. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdf5_util.h"

void rsv__hdf5_quiet(void)
{
    /* no clean-up of HDF5 at exit (first, before the library starts, or it has no effect): a
     * file whose close failed (its size over RLIMIT_FSIZE, the disk full) stays open in HDF5
     * 1.10, and closing it again at exit crashes (h5py#914); the process's end frees all */
    (void)H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

typedef struct detail_walk {
    char *buf;
    size_t size;
} detail_walk;

/* The stack is walked from the innermost frame outwards; keep the first message. */
static herr_t keep_innermost(unsigned n, const H5E_error2_t *e, void *data)
{
    detail_walk *w = data;
    if (n == 0 && e->desc) {
        snprintf(w->buf, w->size, "%s", e->desc);
        for (char *c = w->buf; *c; c++) /* (a write failure's carries ctime()'s newline) */
            *c = *c == '\n' ? ' ' : *c;
    }
    return 0;
}

void rsv__hdf5_dims_text(const hsize_t *dims, int rank, char *buf, size_t size)
{
    if (size == 0)
        return;
    snprintf(buf, size, "%s", rank <= 0 ? "scalar" : "");
    for (int i = 0; i < rank; i++) {
        const size_t len = strlen(buf);
        snprintf(buf + len, size - len, "%s%llu", i ? " x " : "", (unsigned long long)dims[i]);
    }
}

void rsv__hdf5_detail(char *buf, size_t size)
{
    if (size == 0)
        return;
    buf[0] = '\0';
    detail_walk w = {buf, size};
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &w);
    H5Eclear2(H5E_DEFAULT);
}

int rsv__hdf5_read_string_attr(hid_t obj, const char *name, char *buf, size_t size)
{
    int found = 0;
    if (size == 0 || H5Aexists(obj, name) <= 0)
        return 0;
    hid_t attr = H5Aopen(obj, name, H5P_DEFAULT);
    if (attr < 0)
        return 0;
    hid_t type = H5Aget_type(attr);
    hid_t space = H5Aget_space(attr);
    if (type >= 0 && space >= 0 && H5Tget_class(type) == H5T_STRING &&
        H5Sget_simple_extent_npoints(space) == 1) {
        if (H5Tis_variable_str(type) > 0) {
            hid_t mem = H5Tcopy(H5T_C_S1);
            H5Tset_size(mem, H5T_VARIABLE);
            H5Tset_cset(mem, H5Tget_cset(type)); /* HDF5 converts no character sets */
            char *value = NULL;
            if (H5Aread(attr, mem, &value) >= 0 && value) {
                snprintf(buf, size, "%s", value);
                found = 1;
            }
            if (value)
                H5free_memory(value);
            H5Tclose(mem);
        } else {
            size_t len = H5Tget_size(type);
            char *tmp = calloc(1, len + 1);
            hid_t mem = H5Tcopy(H5T_C_S1);
            H5Tset_size(mem, len + 1);
            H5Tset_strpad(mem, H5T_STR_NULLTERM);
            H5Tset_cset(mem, H5Tget_cset(type));
            if (tmp && H5Aread(attr, mem, tmp) >= 0) {
                snprintf(buf, size, "%s", tmp);
                found = 1;
            }
            free(tmp);
            H5Tclose(mem);
        }
    }
    if (space >= 0)
        H5Sclose(space);
    if (type >= 0)
        H5Tclose(type);
    H5Aclose(attr);
    return found;
}

herr_t rsv__hdf5_write_string_attr(hid_t obj, const char *name, const char *value)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, strlen(value) > 0 ? strlen(value) : 1);
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    H5Tset_cset(type, H5T_CSET_UTF8);
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    herr_t st = attr < 0 ? -1 : H5Awrite(attr, type, value);
    if (attr >= 0)
        H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
    return st;
}

hid_t rsv__hdf5_nx_group(hid_t parent, const char *name, const char *nx_class)
{
    hid_t g = H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (g >= 0 && rsv__hdf5_write_string_attr(g, "NX_class", nx_class) < 0) {
        H5Gclose(g);
        return -1;
    }
    return g;
}
