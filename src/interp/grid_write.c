/* grid_write.c — a grid of the field written slab by slab (rsv_field_grid_write), through a
 * temporary file renamed at the end: NeXus HDF5 (/entry/data: intensity and its axes, chunked
 * and compressed), numpy's .npy, or VTK's XML ImageData (.vti, raw appended data). */
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "../io/atomic_file.h"
#include "../io/hdf5_util.h"
#include "grid.h"

#define EMPTY_NOTE "NaN: no sample within the interpolation radius of the voxel's centre"

static rsv_grid_format format_of(const char *path)
{
    const char *dot = strrchr(path, '.');
    if (dot && strcasecmp(dot, ".npy") == 0)
        return RSV_GRID_NPY;
    if (dot && strcasecmp(dot, ".vti") == 0)
        return RSV_GRID_VTI;
    return RSV_GRID_NEXUS;
}

/* ---- .npy and .vti: one stream, rows in order ----------------------------------------- */

typedef struct stream_sink {
    FILE *out;
    int64_t row;
    const char *path;
} stream_sink;

static rsv_status to_stream(void *ctx, rsv__error *err, int64_t r0, int64_t r1, const float *values)
{
    const stream_sink *s = ctx;
    const size_t n = (size_t)((r1 - r0) * s->row);
    RSV__FAIL_IF(fwrite(values, sizeof *values, n, s->out) != n, err, RSV_ERR_IO,
                 "%s: writing the grid failed", s->path);
    return RSV_OK;
}

/* numpy's format 1.0: magic, a little-endian header length, the header padded with spaces
 * to a multiple of 64 bytes and ended by a newline. */
static int npy_header(FILE *out, const rsv_grid_params *p)
{
    char dict[200];
    int n = snprintf(dict, sizeof dict,
                     "{'descr': '<f4', 'fortran_order': False, 'shape': (%lld, %lld, %lld), }",
                     (long long)p->shape[0], (long long)p->shape[1], (long long)p->shape[2]);
    const int total = (10 + n + 1 + 63) / 64 * 64;
    const int len = total - 10;
    unsigned char head[10] = {
        0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, (unsigned char)(len & 255), (unsigned char)(len >> 8)};
    if (fwrite(head, 1, 10, out) != 10 || fputs(dict, out) < 0)
        return -1;
    for (int k = 10 + n; k < total - 1; k++)
        if (fputc(' ', out) == EOF)
            return -1;
    return fputc('\n', out) == EOF ? -1 : 0;
}

static int vti_header(FILE *out, const rsv_grid_params *p, uint64_t bytes)
{
    double origin[3], spacing[3];
    for (int a = 0; a < 3; a++) {
        origin[a] = rsv_grid_centre(p, a, 0);
        spacing[a] = (p->hi[a] - p->lo[a]) / (double)p->shape[a];
    }
    const long long nx = p->shape[0] - 1, ny = p->shape[1] - 1, nz = p->shape[2] - 1;
    if (fprintf(out,
                "<?xml version=\"1.0\"?>\n"
                "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" "
                "header_type=\"UInt64\">\n"
                "  <ImageData WholeExtent=\"0 %lld 0 %lld 0 %lld\" Origin=\"%.17g %.17g %.17g\" "
                "Spacing=\"%.17g %.17g %.17g\">\n"
                "    <Piece Extent=\"0 %lld 0 %lld 0 %lld\">\n"
                "      <PointData Scalars=\"intensity\">\n"
                "        <DataArray type=\"Float32\" Name=\"intensity\" format=\"appended\" "
                "offset=\"0\"/>\n"
                "      </PointData>\n"
                "    </Piece>\n"
                "  </ImageData>\n"
                "  <AppendedData encoding=\"raw\">\n   _",
                nx, ny, nz, origin[0], origin[1], origin[2], spacing[0], spacing[1], spacing[2], nx,
                ny, nz) < 0)
        return -1;
    return fwrite(&bytes, sizeof bytes, 1, out) == 1 ? 0 : -1; /* little-endian x86-64 */
}

static rsv_status write_stream(rsv_field *f, const rsv_grid_params *p, rsv_grid_format fmt,
                               const char *path, rsv_progress_fn progress, void *user)
{
    char tmp[4200];
    FILE *out;
    RSV__TRY(rsv__temp_open(&f->err, path, tmp, sizeof tmp, "wb", &out));
    const uint64_t voxels = (uint64_t)p->shape[0] * (uint64_t)p->shape[1] * (uint64_t)p->shape[2];
    const int head = fmt == RSV_GRID_NPY ? npy_header(out, p) : vti_header(out, p, 4 * voxels);
    rsv_status st = head == 0
                        ? RSV_OK
                        : rsv__fail(&f->err, RSV_ERR_IO, "%s: writing the header failed", path);
    const rsv__grid_order order = fmt == RSV_GRID_NPY ? (rsv__grid_order){0, 1, 2}
                                                      : (rsv__grid_order){2, 1, 0};
    stream_sink s = {out, p->shape[order.inner], path};
    if (st == RSV_OK)
        st = rsv__grid_run(f, p, order, to_stream, &s, progress, user);
    if (st == RSV_OK && fmt == RSV_GRID_VTI && fputs("\n  </AppendedData>\n</VTKFile>\n", out) < 0)
        st = rsv__fail(&f->err, RSV_ERR_IO, "%s: writing the grid failed", path);
    return rsv__temp_close(&f->err, out, st, tmp, path, NULL);
}

/* ---- NeXus --------------------------------------------------------------------------- */

typedef struct nexus_sink {
    hid_t data;
    const rsv_grid_params *p;
    const char *path;
} nexus_sink;

/* Rows [r0, r1) of C order (row = i * NY + j) are at most three boxes: the rest of plane i0,
 * whole planes, the start of the last plane. */
static rsv_status to_nexus(void *ctx, rsv__error *err, int64_t r0, int64_t r1, const float *values)
{
    const nexus_sink *s = ctx;
    const int64_t ny = s->p->shape[1], nz = s->p->shape[2];
    while (r0 < r1) {
        const int64_t i = r0 / ny, j = r0 % ny;
        int64_t planes = 1, j1 = ny;
        if (j > 0 || r1 - r0 < ny) { /* part of one plane */
            j1 = r0 + (ny - j) <= r1 ? ny : j + (r1 - r0);
        } else {
            planes = (r1 - r0) / ny;
        }
        const hsize_t start[3] = {(hsize_t)i, (hsize_t)j, 0};
        const hsize_t count[3] = {(hsize_t)planes, (hsize_t)(j1 - j), (hsize_t)nz};
        hid_t fspace = H5Dget_space(s->data);
        hid_t mspace = H5Screate_simple(3, count, NULL);
        herr_t e = fspace < 0 || mspace < 0
                       ? -1
                       : H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, count, NULL);
        if (e >= 0)
            e = H5Dwrite(s->data, H5T_NATIVE_FLOAT, mspace, fspace, H5P_DEFAULT, values);
        if (mspace >= 0)
            H5Sclose(mspace);
        if (fspace >= 0)
            H5Sclose(fspace);
        if (e < 0) {
            char detail[256];
            rsv__hdf5_detail(detail, sizeof detail);
            return rsv__fail(err, RSV_ERR_IO, "%s: writing the grid failed: %s", s->path, detail);
        }
        const int64_t done = planes * ny - j + (j1 - ny);
        values += done * nz;
        r0 += done;
    }
    return RSV_OK;
}

static herr_t double_attr(hid_t obj, const char *name, double v)
{
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t e = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    return e;
}

/* The axes as NXdata wants them: "axes" = ["qx", "qy", "qz"] and their 1-D centres. */
static herr_t write_axes(hid_t data, const rsv_grid_params *p, const char *units)
{
    static const char *const q_names[3] = {"qx", "qy", "qz"}, *const hkl_names[3] = {"h", "k", "l"};
    const char *const *names = p->hkl ? hkl_names : q_names;
    herr_t e = 0;
    hid_t str = H5Tcopy(H5T_C_S1);
    H5Tset_size(str, 3);
    const hsize_t three = 3;
    hid_t sp = H5Screate_simple(1, &three, NULL);
    hid_t a = H5Acreate2(data, "axes", str, sp, H5P_DEFAULT, H5P_DEFAULT);
    static const char q_axes[3][3] = {"qx", "qy", "qz"}, hkl_axes[3][3] = {"h", "k", "l"};
    e = a < 0 ? -1 : H5Awrite(a, str, p->hkl ? hkl_axes : q_axes); /* 3 bytes each */
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(str);
    for (int ax = 0; ax < 3 && e >= 0; ax++) {
        char key[16];
        snprintf(key, sizeof key, "%s_indices", names[ax]);
        hid_t s1 = H5Screate(H5S_SCALAR);
        hid_t ia = H5Acreate2(data, key, H5T_STD_I32LE, s1, H5P_DEFAULT, H5P_DEFAULT);
        e = ia < 0 ? -1 : H5Awrite(ia, H5T_NATIVE_INT, &ax);
        if (ia >= 0)
            H5Aclose(ia);
        H5Sclose(s1);
        double *c = malloc((size_t)p->shape[ax] * sizeof *c);
        if (!c)
            return -1;
        for (int64_t i = 0; i < p->shape[ax]; i++)
            c[i] = rsv_grid_centre(p, ax, i);
        const hsize_t n = (hsize_t)p->shape[ax];
        hid_t s = H5Screate_simple(1, &n, NULL);
        hid_t d = H5Dcreate2(data, names[ax], H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT,
                             H5P_DEFAULT);
        if (e >= 0)
            e = d < 0 ? -1 : H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c);
        if (e >= 0)
            e = rsv__hdf5_write_string_attr(d, "units", units);
        if (d >= 0)
            H5Dclose(d);
        H5Sclose(s);
        free(c);
    }
    return e;
}

/* The UB matrix of an h, k, l grid: Q = 2 pi UB h. */
static herr_t write_ub(hid_t data, const double ub[9])
{
    const hsize_t dims[2] = {3, 3};
    hid_t sp = H5Screate_simple(2, dims, NULL);
    hid_t a = H5Acreate2(data, "ub_matrix", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t e = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_DOUBLE, ub);
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    return e < 0 ? e : rsv__hdf5_write_string_attr(data, "ub_convention", "Q = 2 pi UB h");
}

static rsv_status write_nexus(rsv_field *f, const rsv_grid_params *p, const char *path,
                              const char *note, rsv_progress_fn progress, void *user)
{
    rsv__hdf5_quiet();
    char tmp[4200];
    RSV__TRY(rsv__temp_create_named(&f->err, path, tmp, sizeof tmp));
    rsv_status st = RSV_OK;
    hid_t file = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t entry = file >= 0 ? rsv__hdf5_nx_group(file, "entry", "NXentry") : -1;
    hid_t data = entry >= 0 ? rsv__hdf5_nx_group(entry, "data", "NXdata") : -1;
    hid_t dset = -1, space = -1, dcpl = -1;
    /* Q in 1/angstrom (samples are kept in it, whatever the input said), or h, k, l */
    const char *units = p->hkl ? "r.l.u." : "1/angstrom";
    char interp[64], description[400];
    rsv_interp_format(&f->params, interp, sizeof interp);
    rsv_field_describe(f, description, sizeof description);
    if (data < 0 || rsv__hdf5_write_string_attr(entry, "default", "data") < 0 ||
        rsv__hdf5_write_string_attr(entry, "program", "rsv grid " RSV_VERSION_STRING) < 0 ||
        rsv__hdf5_write_string_attr(data, "signal", "intensity") < 0 ||
        write_axes(data, p, units) < 0) {
        st = rsv__fail(&f->err, RSV_ERR_IO, "%s: cannot write the NeXus groups", path);
    } else {
        const hsize_t dims[3] = {(hsize_t)p->shape[0], (hsize_t)p->shape[1], (hsize_t)p->shape[2]};
        /* chunks of one plane's 256 x 256 (at most): slabs of whole planes fill them */
        const hsize_t chunk[3] = {1, dims[1] < 256 ? dims[1] : 256, dims[2] < 256 ? dims[2] : 256};
        space = H5Screate_simple(3, dims, NULL);
        dcpl = H5Pcreate(H5P_DATASET_CREATE);
        const float nan = NAN;
        if (H5Pset_chunk(dcpl, 3, chunk) < 0 || H5Pset_shuffle(dcpl) < 0 ||
            H5Pset_deflate(dcpl, 4) < 0 || H5Pset_fill_value(dcpl, H5T_NATIVE_FLOAT, &nan) < 0)
            st = rsv__fail(&f->err, RSV_ERR_IO, "%s: cannot set up the dataset", path);
        if (st == RSV_OK)
            dset = H5Dcreate2(data, "intensity", H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl,
                              H5P_DEFAULT);
        if (st == RSV_OK &&
            (dset < 0 || rsv__hdf5_write_string_attr(dset, "units", "counts") < 0 ||
             rsv__hdf5_write_string_attr(dset, "empty", EMPTY_NOTE) < 0 ||
             rsv__hdf5_write_string_attr(dset, "interpolation", interp) < 0 ||
             rsv__hdf5_write_string_attr(dset, "field", description) < 0 ||
             double_attr(dset, "radius", f->params.radius) < 0 ||
             (note && rsv__hdf5_write_string_attr(dset, "rsv_settings", note) < 0) ||
             (p->hkl && write_ub(data, p->ub) < 0)))
            st = rsv__fail(&f->err, RSV_ERR_IO, "%s: cannot create /entry/data/intensity", path);
    }
    if (st == RSV_OK) {
        nexus_sink s = {dset, p, path};
        st = rsv__grid_run(f, p, (rsv__grid_order){0, 1, 2}, to_nexus, &s, progress, user);
    }
    if (dset >= 0)
        H5Dclose(dset);
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (space >= 0)
        H5Sclose(space);
    if (data >= 0)
        H5Gclose(data);
    if (entry >= 0)
        H5Gclose(entry);
    if (file >= 0 && H5Fclose(file) < 0 && st == RSV_OK)
        st = rsv__fail(&f->err, RSV_ERR_IO, "%s: closing the HDF5 file failed", path);
    if (file < 0 && st == RSV_OK)
        st = rsv__fail(&f->err, RSV_ERR_IO, "%s: cannot create the HDF5 file", path);
    if (st != RSV_OK) {
        rsv__temp_discard(tmp);
        return st;
    }
    return rsv__temp_commit(&f->err, tmp, path);
}

rsv_status rsv_field_grid_write(rsv_field *f, const rsv_grid_params *p, rsv_grid_format format,
                                const char *path, const char *note, rsv_progress_fn progress,
                                void *user)
{
    rsv__error_clear(&f->err);
    RSV__FAIL_IF(!path || !path[0], &f->err, RSV_ERR_ARGUMENT, "rsv_field_grid_write: no path");
    RSV__FAIL_IF(!f->built, &f->err, RSV_ERR_ARGUMENT, "the field is not built");
    char why[300];
    RSV__FAIL_IF(rsv_grid_params_check(p, why, sizeof why) != RSV_OK, &f->err, RSV_ERR_ARGUMENT,
                 "%s", why);
    RSV__FAIL_IF(format < RSV_GRID_AUTO || format > RSV_GRID_VTI, &f->err, RSV_ERR_ARGUMENT,
                 "unknown grid format %d", (int)format);
    RSV__TRY(rsv__output_check(&f->err, path));
    const rsv_grid_format fmt = format == RSV_GRID_AUTO ? format_of(path) : format;
    return fmt == RSV_GRID_NEXUS ? write_nexus(f, p, path, note, progress, user)
                                 : write_stream(f, p, fmt, path, progress, user);
}

rsv_status rsv_field_grid_npy(rsv_field *f, const rsv_grid_params *p, uint8_t **npy, size_t *length)
{
    rsv__error_clear(&f->err);
    *npy = NULL;
    *length = 0;
    char why[300];
    RSV__FAIL_IF(rsv_grid_params_check(p, why, sizeof why) != RSV_OK, &f->err, RSV_ERR_ARGUMENT,
                 "%s", why);
    char *buf = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&buf, &len);
    RSV__FAIL_IF(!out, &f->err, RSV_ERR_NOMEM, "out of memory for the grid");
    stream_sink s = {out, p->shape[2], "the grid"};
    rsv_status st = npy_header(out, p) == 0 ? RSV_OK
                                            : rsv__fail(&f->err, RSV_ERR_NOMEM, "out of memory");
    if (st == RSV_OK)
        st = rsv__grid_run(f, p, (rsv__grid_order){0, 1, 2}, to_stream, &s, NULL, NULL);
    if (fclose(out) != 0 && st == RSV_OK)
        st = rsv__fail(&f->err, RSV_ERR_NOMEM, "out of memory for the grid");
    if (st != RSV_OK) {
        free(buf);
        return st;
    }
    *npy = (uint8_t *)buf;
    *length = len;
    return RSV_OK;
}
