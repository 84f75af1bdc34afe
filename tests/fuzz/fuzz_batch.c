/* fuzz_batch.c — batch.txt camera paths (conventions §7): a parsed path has unit forward vectors,
 * finite eyes, frame counts in range, and every frame along it is a finite camera. */
#include <string.h>

#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_scratch_file(data, size, "-batch.txt");
    rsv_camera_key *keys = NULL;
    size_t n = 0;
    char error[512] = "";
    rsv_status st = rsv_camera_path_load(path, &keys, &n, error, sizeof error);
    if (st != RSV_OK) {
        FUZZ_CHECK(keys == NULL || n == 0);
        FUZZ_CHECK(strncmp(error, path, strlen(path)) == 0);
        return 0;
    }
    FUZZ_CHECK(n >= 1);
    for (size_t k = 0; k < n; k++) {
        const double *f = keys[k].forward;
        FUZZ_CHECK(fabs(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - 1) < 1e-9);
        FUZZ_CHECK(keys[k].frames_to_next >= 0 && keys[k].frames_to_next <= 1000000);
        for (int c = 0; c < 3; c++)
            FUZZ_CHECK(isfinite(keys[k].eye[c]));
    }
    FUZZ_CHECK(keys[n - 1].frames_to_next == 0);
    size_t frames = rsv_camera_path_frames(keys, n);
    FUZZ_CHECK(frames >= 1);
    /* Sample at most 64 frames spread over the path. */
    for (size_t k = 0; k < 64; k++) {
        size_t frame = k * frames / 64;
        double eye[3], fwd[3];
        rsv_camera_path_at(keys, n, frame, eye, fwd);
        double len = sqrt(fwd[0] * fwd[0] + fwd[1] * fwd[1] + fwd[2] * fwd[2]);
        for (int c = 0; c < 3; c++)
            FUZZ_CHECK(isfinite(eye[c]) && isfinite(fwd[c]));
        FUZZ_CHECK(fabs(len - 1) < 1e-6);
    }
    free(keys);
    return 0;
}
