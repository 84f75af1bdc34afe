/* scene_host.c — the GPU's per-pixel code run on the host (tests only): the pixels of one
 * progressive level, as rsv__gpu_render_level computes them on the device, so that the
 * tests compare the GPU's code with the CPU renderer pixel for pixel. */
#ifdef _OPENMP
#include <omp.h>
#endif

#include "scene_host.h"

void rsv__scene_render_host(const rsv__scene *sc, uint8_t *rgba, int width, int height, int stride,
                            int skip_coarser, int threads, rsv__ray_counts *cnt)
{
    const int paths = rsv__scene_paths(sc);
    const long count = rsv__level_count(width, height, stride);
#pragma omp parallel num_threads(threads > 0 ? threads : omp_get_max_threads())
    {
        rsv__ray_counts mine = {0};
#pragma omp for schedule(dynamic, 64)
        for (long n = 0; n < count; n++) {
            int i, j;
            if (rsv__level_pixel(width, height, stride, skip_coarser, n, &i, &j))
                rsv__scene_pixel(sc, paths, i, j,
                                 rgba + 4 * ((size_t)j * (size_t)width + (size_t)i), &mine);
        }
#pragma omp critical(rsv_scene_counts)
        rsv__ray_counts_sum(cnt, &mine);
    }
}
