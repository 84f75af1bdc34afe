/* fuzz_hdf5.c — HDF5 layout detection on mutated small HDF5 files. The HDF5 library's own
 * errors must come back as an RSV error naming the file (never an abort); a file that loads
 * holds finite samples. The first byte picks the object path the user named (none, a
 * column group, an (N,4) dataset, a path that is not there). */
#include <string.h>

#include <hdf5.h>

#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    static const char *const objects[] = {"", ":/entry/data", ":/samples", ":/missing/x"};
    const char *file = fuzz_scratch_file(data + 1, size - 1, ".h5");
    char path[256];
    snprintf(path, sizeof path, "%s%s", file, objects[data[0] % 4]);
    rsv_load_options opt;
    rsv_load_options_init(&opt);
    opt.batch_size = 7;
    rsv_dataset *ds = rsv_dataset_create(&opt);
    FUZZ_CHECK(ds != NULL);
    rsv_status st = rsv_dataset_load(ds, path);
    size_t n = rsv_dataset_count(ds);
    if (st != RSV_OK) {
        FUZZ_CHECK(n == 0);
        FUZZ_CHECK(strstr(rsv_dataset_error(ds), file) != NULL);
    } else {
        const float *x, *y, *z, *in;
        rsv_dataset_columns(ds, &x, &y, &z, &in);
        for (size_t i = 0; i < n; i++)
            FUZZ_CHECK(isfinite(x[i]) && isfinite(y[i]) && isfinite(z[i]) && isfinite(in[i]));
    }
    rsv_dataset_free(ds);
    /* RSV closes every HDF5 object it opened, on every path (what leaks beyond this is the
     * HDF5 library's own, tests/lsan.supp). */
    FUZZ_CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
    return 0;
}
