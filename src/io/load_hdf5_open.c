/* load_hdf5_open.c — opening one dataset of an HDF5 file for the loader: numeric, of the
 * expected shape (a column, or an (N, M) matrix holding the chosen columns), and with a
 * declared size its storage can hold (a hostile file's made-up size refused before a read). */
#include <stdio.h>
#include <string.h>

#include "load_hdf5.h"

rsv_status rsv__hdf5_fail(rsv__hdf5_source *src, rsv_status status, const char *what)
{
    char detail[512];
    rsv__hdf5_detail(detail, sizeof detail);
    return rsv__fail(&src->ds->err, status, "%s: %s%s%s", src->file, what, detail[0] ? ": " : "",
                     detail);
}

/* A size the file cannot hold is refused before anything is read: chunks never written (HDF5
 * makes up their values from the fill value: a 4 KB file may declare 10^12 samples) or more
 * than any compression packs into the storage. */
static rsv_status check_declared(rsv__hdf5_source *src, hid_t d, const char *path, int rank,
                                 const hsize_t *dims)
{
    rsv_dataset *ds = src->ds;
    hsize_t declared = rank > 0 ? 1 : 0;
    for (int i = 0; i < rank; i++)
        declared = dims[i] && declared > ((hsize_t)1 << 62) / dims[i] ? ((hsize_t)1 << 62)
                                                                      : declared * dims[i];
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
                : written == 0                    ? H5D_SPACE_STATUS_NOT_ALLOCATED
                                                  : H5D_SPACE_STATUS_PART_ALLOCATED;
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
        return rsv__fail(
            &ds->err, RSV_ERR_FORMAT,
            "%s: dataset %s declares %llu values (%.3g bytes) in %.0f bytes of storage, "
            "more than any compression packs: a damaged or hostile file",
            src->file, path, (unsigned long long)declared, (double)declared * element, stored);
    }
    return RSV_OK;
}

/* Opens a dataset and checks it is numeric with the expected rank. Reports its length
 * (first dimension) and second dimension. */
rsv_status rsv__hdf5_open_numeric(rsv__hdf5_source *src, const char *path, int want_rank,
                                  hid_t *out, hsize_t *rows)
{
    rsv_dataset *ds = src->ds;
    hid_t d = H5Dopen2(src->fid, path, H5P_DEFAULT);
    if (d < 0) {
        char what[RSV__HDF5_NAME + 64];
        snprintf(what, sizeof what, "cannot open dataset %s", path);
        return rsv__hdf5_fail(src, RSV_ERR_FORMAT, what);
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
    static const char *const class_names[] = {"integer",         "float",     "time",
                                              "string",          "bitfield",  "opaque",
                                              "compound",        "reference", "enum",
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
                          rsv__hdf5_matrix_layout(&ds->columns, dims, &src->width, &src->transposed,
                                                  src->pick);
    if (!column_ok && !matrix_ok) {
        H5Dclose(d);
        char shape[128];
        rsv__hdf5_dims_text(dims, rank, shape, sizeof shape);
        char expected[160] = "a column (any shape)";
        const hsize_t width = rank == 2 ? (dims[0] < dims[1] ? dims[0] : dims[1]) : 0;
        if (want_rank == 2 && !ds->columns.given)
            snprintf(expected, sizeof expected, "(N, 4) or (4, N) with Qx, Qy, Qz, I%s",
                     rank == 2 ? "; say which of its columns are Qx, Qy, Qz and I with --columns "
                                 "(0-based numbers, e.g. --columns 0,1,2,3)"
                               : "");
        else if (want_rank == 2 && rsv__columns_any_named(&ds->columns))
            snprintf(expected, sizeof expected,
                     "a group whose datasets --columns names (a "
                     "dataset's columns have no names: give 0-based numbers)");
        else if (want_rank == 2 && rank == 2)
            snprintf(expected, sizeof expected,
                     "a column %d for --columns, but its columns are 0 "
                     "to %llu (along its shorter axis)",
                     rsv__columns_max_index(&ds->columns), (unsigned long long)width - 1);
        else if (want_rank == 2)
            snprintf(expected, sizeof expected, "(N, M) with M > %d for --columns",
                     rsv__columns_max_index(&ds->columns));
        return rsv__fail(&ds->err, RSV_ERR_FORMAT, "%s: dataset %s has shape (%s); expected %s",
                         src->file, path, shape, expected);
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
