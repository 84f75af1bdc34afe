/* fuzz_text_samples.c — the text sample loader ('Qx Qy Qz I' lines): a load keeps only
 * finite samples above the threshold, counts what it read, and a failure names the file
 * and leaves the dataset as it was. */
#include <string.h>

#include "fuzz.h"

/* Loads data (as a .txt file) into a dataset that already holds one sample. */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_scratch_file(data, size, ".txt");
    rsv_load_options opt;
    rsv_load_options_init(&opt);
    opt.threshold = 1;
    opt.batch_size = 3; /* many batches even for small inputs */
    rsv_dataset *ds = rsv_dataset_create(&opt);
    FUZZ_CHECK(ds != NULL);
    const double one = 0.5, i0 = 10;
    FUZZ_CHECK(rsv_dataset_append(ds, 1, &one, &one, &one, &i0, NULL) == RSV_OK);
    rsv_status st = rsv_dataset_load(ds, path);
    size_t n = rsv_dataset_count(ds);
    if (st != RSV_OK) {
        FUZZ_CHECK(n == 1); /* rolled back */
        FUZZ_CHECK(strstr(rsv_dataset_error(ds), path) != NULL);
    } else {
        FUZZ_CHECK(n >= 2);
        rsv_load_report rep;
        rsv_dataset_report(ds, &rep);
        FUZZ_CHECK(rep.read + 1 >= n);
        const float *x, *y, *z, *in;
        rsv_dataset_columns(ds, &x, &y, &z, &in);
        for (size_t i = 0; i < n; i++)
            FUZZ_CHECK(isfinite(x[i]) && isfinite(y[i]) && isfinite(z[i]) && in[i] >= 1);
    }
    rsv_dataset_free(ds);
    return 0;
}
