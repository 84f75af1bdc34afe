/* fuzz_color.c — color.txt in both forms (x r g b a; legacy r g b a): a parsed transfer
 * function has sorted positions in [0, 1] and channels in [0, 1], and evaluates to finite
 * colours everywhere; a bad file fails with a message. */
#define _GNU_SOURCE
#include <string.h>

#include "../../src/io/settings.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    /* The first byte picks COLOR_BANDS (0: any), as config.txt would. */
    int bands = data[0] % 4 == 0 ? 0 : data[0] % 40;
    FILE *f = fmemopen((void *)(data + 1), size - 1, "r");
    if (!f)
        return 0;
    rsv_tf *tf = rsv_tf_create();
    FUZZ_CHECK(tf != NULL);
    rsv_status st = rsv__tf_read_stream(tf, f, "color.txt", bands);
    fclose(f);
    if (st != RSV_OK) {
        FUZZ_CHECK(strncmp(rsv_tf_error(tf), "color.txt", 9) == 0);
    } else {
        int n = rsv_tf_count(tf);
        FUZZ_CHECK(n >= 1 && n <= RSV_TF_MAX_POINTS);
        double prev = -1;
        for (int k = 0; k < n; k++) {
            double x, rgba[4];
            rsv_tf_point(tf, k, &x, rgba);
            FUZZ_CHECK(fuzz_in(x, 0, 1) && x >= prev);
            prev = x;
            for (int c = 0; c < 4; c++)
                FUZZ_CHECK(fuzz_in(rgba[c], 0, 1));
        }
        for (int k = -2; k <= 66; k++) {
            double rgba[4];
            rsv_tf_eval(tf, k / 64.0, rgba);
            for (int c = 0; c < 4; c++)
                FUZZ_CHECK(fuzz_in(rgba[c], 0, 1));
        }
    }
    rsv_tf_free(tf);
    return 0;
}
