/* write_nexus.c — writes a simulated scan as NeXus HDF5: /entry/data (NXdata) with 1-D
 * qx, qy, qz, intensity and frame columns, and the geometry under /entry/instrument and
 * /entry/sample so the file describes its own experiment. */
#define _GNU_SOURCE /* memfd_create */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "../io/atomic_file.h"
#include "../io/hdf5_util.h"
#include "rsv.h"
#include "sim.h"

static herr_t write_scalar(hid_t group, const char *name, double value, const char *units)
{
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t d = H5Dcreate2(group, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    herr_t st = d < 0 ? -1 : H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value);
    if (st >= 0 && units)
        st = rsv__hdf5_write_string_attr(d, "units", units);
    if (d >= 0)
        H5Dclose(d);
    H5Sclose(space);
    return st;
}

static const char *model_name(rsv_sim_model m)
{
    return m == RSV_MODEL_THIN_FILM ? "thin film" : m == RSV_MODEL_CRYSTAL ? "crystal" : "powder";
}

/* The metadata groups: instrument geometry and scan. */
static herr_t write_metadata(hid_t entry, const rsv_simulator *sim)
{
    const rsv_sim_params *p = &sim->p;
    herr_t st = 0;
    hid_t inst = rsv__hdf5_nx_group(entry, "instrument", "NXinstrument");
    hid_t src = inst >= 0 ? rsv__hdf5_nx_group(inst, "source", "NXsource") : -1;
    hid_t det = inst >= 0 ? rsv__hdf5_nx_group(inst, "detector", "NXdetector") : -1;
    hid_t smp = rsv__hdf5_nx_group(entry, "sample", "NXsample");
    if (inst < 0 || src < 0 || det < 0 || smp < 0)
        st = -1;
    if (st >= 0)
        st = rsv__hdf5_write_string_attr(
            inst, "geometry",
            "lab frame: x along the incident beam, z up; detector arm at two_theta in the x-z "
            "plane; pixel (col,row) at distance*arm + (col-beam_center_x)*x_pixel_size*e_col + "
            "(row-beam_center_y)*y_pixel_size*e_row, e_col = (-sin 2th, 0, cos 2th), "
            "e_row = (0,1,0); Q_lab = k (d - x); Q_sample = R_y(omega) Q_lab with "
            "R_y(w)(x,y,z) = (x cos w + z sin w, y, -x sin w + z cos w); see docs/simulation.md");
    st = st < 0 ? st : write_scalar(src, "wavelength", p->wavelength_A, "angstrom");
    st = st < 0 ? st : write_scalar(det, "distance", p->distance_mm, "mm");
    st = st < 0 ? st : write_scalar(det, "x_pixel_size", p->pixel_mm, "mm");
    st = st < 0 ? st : write_scalar(det, "y_pixel_size", p->pixel_mm, "mm");
    st = st < 0 ? st : write_scalar(det, "columns", p->detector_cols, NULL);
    st = st < 0 ? st : write_scalar(det, "rows", p->detector_rows, NULL);
    st = st < 0 ? st : write_scalar(det, "beam_center_x", p->centre_col, "pixel");
    st = st < 0 ? st : write_scalar(det, "beam_center_y", p->centre_row, "pixel");
    st = st < 0 ? st : write_scalar(det, "two_theta", p->two_theta_deg, "degree");
    st = st < 0 ? st : write_scalar(det, "module_gaps", p->module_gaps, NULL);
    st = st < 0 ? st : write_scalar(smp, "omega_start", p->omega_start_deg, "degree");
    st = st < 0 ? st : write_scalar(smp, "omega_step", p->omega_step_deg, "degree");
    st = st < 0 ? st : write_scalar(smp, "frames", p->frames, NULL);
    st = st < 0 ? st : write_scalar(smp, "seed", (double)p->seed, NULL);
    st = st < 0 ? st : rsv__hdf5_write_string_attr(smp, "model", model_name(p->model));
    st = st < 0 ? st : write_scalar(det, "min_counts", p->min_counts, "counts");
    if (st >= 0 && p->model == RSV_MODEL_CRYSTAL) { /* where every spot is: Q = UB (h, k, l) */
        double ub[3][3];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                ub[i][j] = 2 * M_PI / p->lattice_a_A * sim->orientation[i][j];
        const hsize_t dims[2] = {3, 3};
        hid_t space = H5Screate_simple(2, dims, NULL);
        hid_t d = space >= 0 ? H5Dcreate2(smp, "ub_matrix", H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                          H5P_DEFAULT, H5P_DEFAULT)
                             : -1;
        st = d >= 0 ? H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, ub) : -1;
        st = st < 0 ? st : rsv__hdf5_write_string_attr(d, "units", "1/angstrom");
        st = st < 0
                 ? st
                 : rsv__hdf5_write_string_attr(
                       d, "description", "sample-frame Q of reflection (h, k, l) = UB (h, k, l)");
        st = st < 0 ? st : write_scalar(smp, "peak_width", p->peak_width, "1/angstrom");
        st = st < 0 ? st : write_scalar(smp, "background", p->background, "counts");
        if (d >= 0)
            H5Dclose(d);
        if (space >= 0)
            H5Sclose(space);
    }
    if (smp >= 0)
        H5Gclose(smp);
    if (det >= 0)
        H5Gclose(det);
    if (src >= 0)
        H5Gclose(src);
    if (inst >= 0)
        H5Gclose(inst);
    return st;
}

typedef struct column_out {
    const char *name;
    hid_t file_type, mem_type;
    const char *units;
    hid_t id;
} column_out;

rsv_status rsv_simulator_write(rsv_simulator *sim, const char *path, int threads,
                               rsv_sim_report *report)
{
    rsv__error_clear(&sim->err);
    rsv__hdf5_quiet();
    double t0 = rsv__now();
    char tmp[4200];
    RSV__TRY(rsv__temp_create_named(&sim->err, path, tmp, sizeof tmp));
#ifdef _OPENMP
    if (threads > 0)
        omp_set_num_threads(threads);
#else
    (void)threads;
#endif
    const rsv_sim_params *p = &sim->p;
    const hsize_t per_frame = sim->pixels;
    const int sparse = p->min_counts > 0; /* only the pixels with counts >= min_counts */
    hsize_t total = sparse ? 0 : per_frame * (hsize_t)p->frames;
    const hsize_t unlimited = H5S_UNLIMITED;
    rsv_status st = RSV_OK;
    double *q = NULL;
    float *in = NULL;
    int32_t *fr = NULL;
    hid_t file = -1, entry = -1, data = -1, dcpl = -1, fspace = -1;
    hid_t coord_type = p->float64 ? H5T_IEEE_F64LE : H5T_IEEE_F32LE;
    column_out cols[5] = {{"qx", coord_type, H5T_NATIVE_DOUBLE, "1/angstrom", -1},
                          {"qy", coord_type, H5T_NATIVE_DOUBLE, "1/angstrom", -1},
                          {"qz", coord_type, H5T_NATIVE_DOUBLE, "1/angstrom", -1},
                          {"intensity", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, "counts", -1},
                          {"frame", H5T_STD_I32LE, H5T_NATIVE_INT32, NULL, -1}};

    file = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) {
        st = rsv__fail(&sim->err, RSV_ERR_IO, "%s: cannot create the HDF5 file", path);
        goto done;
    }
    entry = rsv__hdf5_nx_group(file, "entry", "NXentry");
    data = entry >= 0 ? rsv__hdf5_nx_group(entry, "data", "NXdata") : -1;
    if (data < 0 || rsv__hdf5_write_string_attr(entry, "default", "data") < 0 ||
        rsv__hdf5_write_string_attr(data, "signal", "intensity") < 0 ||
        rsv__hdf5_write_string_attr(entry, "program", "rsv simulate " RSV_VERSION_STRING) < 0 ||
        write_metadata(entry, sim) < 0) {
        st = rsv__fail(&sim->err, RSV_ERR_IO, "%s: cannot write the NeXus groups", path);
        goto done;
    }
    fspace = H5Screate_simple(1, &total, sparse ? &unlimited : NULL);
    dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (p->compress || sparse) { /* a dataset that grows must be chunked */
        hsize_t chunk = per_frame < (1u << 18) ? per_frame : (1u << 18);
        H5Pset_chunk(dcpl, 1, &chunk);
    }
    if (p->compress) {
        H5Pset_shuffle(dcpl);
        H5Pset_deflate(dcpl, 4);
    }
    for (int c = 0; c < 5; c++) {
        cols[c].id = H5Dcreate2(data, cols[c].name, cols[c].file_type, fspace, H5P_DEFAULT, dcpl,
                                H5P_DEFAULT);
        if (cols[c].id < 0 || (cols[c].units && rsv__hdf5_write_string_attr(cols[c].id, "units",
                                                                            cols[c].units) < 0)) {
            st = rsv__fail(&sim->err, RSV_ERR_IO, "%s: cannot create dataset %s", path,
                           cols[c].name);
            goto done;
        }
    }
    q = malloc(3 * per_frame * sizeof *q);
    in = malloc(per_frame * sizeof *in);
    fr = malloc(per_frame * sizeof *fr);
    if (!q || !in || !fr) {
        st = rsv__fail(&sim->err, RSV_ERR_NOMEM, "out of memory for one frame (%llu pixels)",
                       (unsigned long long)per_frame);
        goto done;
    }
    rsv_sim_report rep = {0};
    for (int a = 0; a < 3; a++) {
        rep.q_lo[a] = INFINITY;
        rep.q_hi[a] = -INFINITY;
    }
    hsize_t written = 0;
    for (int f = 0; f < p->frames && st == RSV_OK; f++) {
        rsv_simulator_frame(sim, f, q, q + per_frame, q + 2 * per_frame, in);
        hsize_t count = 0;
        for (hsize_t i = 0; i < per_frame; i++) {
            if (sparse && !(in[i] >= p->min_counts))
                continue;
            for (int a = 0; a < 3; a++) { /* kept pixels packed to the front (count <= i) */
                double v = q[a * per_frame + i];
                q[a * per_frame + count] = v;
                rep.q_lo[a] = v < rep.q_lo[a] ? v : rep.q_lo[a];
                rep.q_hi[a] = v > rep.q_hi[a] ? v : rep.q_hi[a];
            }
            in[count] = in[i];
            fr[count] = f;
            rep.intensity_max = in[i] > rep.intensity_max ? in[i] : rep.intensity_max;
            count++;
        }
        hsize_t start = written;
        written += count;
        if (count == 0)
            continue;
        if (sparse) {
            for (int c = 0; c < 5 && st == RSV_OK; c++)
                if (H5Dset_extent(cols[c].id, &written) < 0)
                    st = rsv__fail(&sim->err, RSV_ERR_IO, "%s: growing %s failed", path,
                                   cols[c].name);
            H5Sclose(fspace);
            fspace = H5Screate_simple(1, &written, &unlimited);
        }
        hid_t mspace = H5Screate_simple(1, &count, NULL);
        H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &start, NULL, &count, NULL);
        const void *bufs[5] = {q, q + per_frame, q + 2 * per_frame, in, fr};
        for (int c = 0; c < 5 && st == RSV_OK; c++)
            if (H5Dwrite(cols[c].id, cols[c].mem_type, mspace, fspace, H5P_DEFAULT, bufs[c]) < 0) {
                char detail[256];
                rsv__hdf5_detail(detail, sizeof detail);
                st = rsv__fail(&sim->err, RSV_ERR_IO, "%s: writing frame %d of %s failed: %s", path,
                               f, cols[c].name, detail);
            }
        H5Sclose(mspace);
    }
    rep.samples = st == RSV_OK ? written : 0;
    rep.frames = p->frames;
    if (report)
        *report = rep;
done:
    if (st != RSV_OK && file >= 0) {
        /* the file is discarded. Closing it writes its metadata and sets its length, and a
         * close that fails (the disk still full) leaves the file open in the HDF5 1.10
         * library, whose clean-up at exit then crashes (h5py#914): so its descriptor (the
         * default sec2 driver's handle) is pointed at an anonymous file in memory first, where
         * the writes succeed (sparse: only what is written takes memory) */
        void *fd = NULL;
        const int sink = memfd_create("rsv-discarded", MFD_CLOEXEC);
        if (sink >= 0 && H5Fget_vfd_handle(file, H5P_DEFAULT, &fd) >= 0 && fd)
            (void)dup2(sink, *(int *)fd);
        if (sink >= 0)
            close(sink);
    }
    for (int c = 0; c < 5; c++)
        if (cols[c].id >= 0)
            H5Dclose(cols[c].id);
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (fspace >= 0)
        H5Sclose(fspace);
    if (data >= 0)
        H5Gclose(data);
    if (entry >= 0)
        H5Gclose(entry);
    if (file >= 0 && H5Fclose(file) < 0 && st == RSV_OK)
        st = rsv__fail(&sim->err, RSV_ERR_IO, "%s: closing the HDF5 file failed (disk full?)",
                       path);
    free(q);
    free(in);
    free(fr);
    if (st != RSV_OK) {
        rsv__temp_discard(tmp);
        return st;
    }
    RSV__TRY(rsv__temp_commit(&sim->err, tmp, path));
    if (report) {
        struct stat sb;
        report->bytes = stat(path, &sb) == 0 ? (uint64_t)sb.st_size : 0;
        report->seconds = rsv__now() - t0;
    }
    return RSV_OK;
}
