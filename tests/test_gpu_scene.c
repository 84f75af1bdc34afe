/* test_gpu_scene.c — the GPU backend's per-pixel code (src/gpu/scene.h), run on the host,
 * against the CPU renderer: IDW (u = 1, 2, 1.5), anisotropy, the grid and the octree, leaf
 * mode, DVR / MIP / sum, exact / legacy / no skipping, transparency and progressive levels
 * give the CPU's pixels and counters exactly; kriging (a different solver) agrees to
 * PSNR >= 45 dB and its values to 1e-6; the nearest-K selection matches a full sort; and
 * device selection says why there is no GPU. Runs with or without a GPU: it tests the code,
 * not the card. Usage: test_gpu_scene */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/gpu/device_field.h"
#include "../src/render/gpu_scene.h"
#include "../src/render/renderer.h"
#include "check.h"
#include "film_data.h"
#include "gpu_cases.h"
#include "rsv.h"
#include "support/scene_host.h"

/* film-small, 6 frames, threshold 5 (as test_render); with `twice`, every sample twice
 * (duplicate positions: singular kriging systems, which fall back to IDW) */
static rsv_dataset *film_samples(int twice) { return film_data(6, 5, twice ? 2 : 1); }

static rsv_dataset *film(void) { return film_samples(0); }


static void compare_case(rsv_dataset *ds, const rsv_tf *tf, const scene_case *c)
{
    rsv_field *f = build_field(ds, c);
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = 96;
    p.height = 72;
    p.mode = c->mode;
    p.skip = c->skip;
    p.transparent = c->transparent;
    p.background[2] = 0.25;
    p.device = RSV_DEVICE_CPU;
    rsv_renderer *r = rsv_renderer_create();
    if (r)
        r->debug.lists = 0; /* the march, which the GPU mirrors */
    CHECK_MSG(rsv_renderer_setup(r, f, tf, &p) == RSV_OK, "%s: %s", c->name, rsv_renderer_error(r));
    const size_t bytes = (size_t)p.width * (size_t)p.height * 4;
    uint8_t *cpu = malloc(bytes), *host = malloc(bytes), *prog = malloc(bytes);
    rsv_render_stats st;
    CHECK(rsv_renderer_render(r, cpu, &st, NULL, NULL) == RSV_OK);

    rsv__scene sc;
    rsv__scene_from_renderer(&sc, r);
    rsv__ray_counts cnt = {0};
    memset(host, 0x5a, bytes);
    rsv__scene_render_host(&sc, host, p.width, p.height, 1, 0, 0, &cnt);
    /* the same image built from progressive levels, as the viewer asks the GPU for it */
    rsv__ray_counts pc = {0};
    for (int stride = 8; stride >= 1; stride /= 2)
        rsv__scene_render_host(&sc, prog, p.width, p.height, stride, stride != 8, 2, &pc);
    CHECK_MSG(memcmp(prog, host, bytes) == 0, "%s: progressive levels differ from one pass",
              c->name);
    CHECK_MSG(pc.rays == cnt.rays, "%s: progressive levels cast %llu rays, one pass %llu", c->name,
              (unsigned long long)pc.rays, (unsigned long long)cnt.rays);
    /* the ray mask (the renderer's, which the GPU gets too) changes no pixel and no counter */
    if (c->skip == RSV_SKIP_EXACT) {
        CHECK_MSG(sc.mask != NULL, "%s: the scene has no ray mask", c->name);
        rsv__scene open = sc;
        open.mask = NULL;
        rsv__ray_counts oc = {0};
        rsv__scene_render_host(&open, prog, p.width, p.height, 1, 0, 0, &oc);
        CHECK_MSG(memcmp(prog, host, bytes) == 0 && oc.estimates == cnt.estimates &&
                      oc.skipped == cnt.skipped && oc.terminated == cnt.terminated,
                  "%s: the scene without its ray mask differs (skipped %llu/%llu)", c->name,
                  (unsigned long long)oc.skipped, (unsigned long long)cnt.skipped);
    }

    const double db = psnr(cpu, host, bytes);
    const int worst = max_diff(cpu, host, bytes);
    CHECK_MSG(cnt.rays == st.rays && cnt.estimates == st.estimates && cnt.skipped == st.skipped &&
                  cnt.terminated == st.terminated,
              "%s: rays %llu/%llu estimates %llu/%llu skipped %llu/%llu terminated %llu/%llu",
              c->name, (unsigned long long)cnt.rays, (unsigned long long)st.rays,
              (unsigned long long)cnt.estimates, (unsigned long long)st.estimates,
              (unsigned long long)cnt.skipped, (unsigned long long)st.skipped,
              (unsigned long long)cnt.terminated, (unsigned long long)st.terminated);
    CHECK_MSG(cnt.candidates == st.candidates && cnt.neighbours == st.neighbours &&
                  cnt.fallbacks == st.fallbacks,
              "%s: candidates %llu/%llu neighbours %llu/%llu fallbacks %llu/%llu", c->name,
              (unsigned long long)cnt.candidates, (unsigned long long)st.candidates,
              (unsigned long long)cnt.neighbours, (unsigned long long)st.neighbours,
              (unsigned long long)cnt.fallbacks, (unsigned long long)st.fallbacks);
    if (rsv_cuda_available(NULL, 0)) {
        /* on a GPU machine, the device itself: the same counters, and pixels within 1 (its
         * log / exp / pow are libdevice's, a few ulp from glibc's) */
        uint8_t *gpu = malloc(bytes);
        rsv_render_params pg = p;
        pg.device = RSV_DEVICE_CUDA;
        rsv_renderer *rg = rsv_renderer_create();
        if (rg)
            rg->debug.lists = 0; /* the march, which the GPU mirrors */
        rsv_render_stats sg;
        CHECK_MSG(rsv_renderer_setup(rg, f, tf, &pg) == RSV_OK, "%s: %s", c->name,
                  rsv_renderer_error(rg));
        CHECK_MSG(rsv_renderer_render(rg, gpu, &sg, NULL, NULL) == RSV_OK, "%s: %s", c->name,
                  rsv_renderer_error(rg));
        const int gworst = max_diff(cpu, gpu, bytes);
        CHECK_MSG(sg.rays == st.rays && sg.estimates == st.estimates && sg.skipped == st.skipped &&
                      sg.candidates == st.candidates && sg.neighbours == st.neighbours,
                  "%s: GPU counters differ: estimates %llu/%llu candidates %llu/%llu", c->name,
                  (unsigned long long)sg.estimates, (unsigned long long)st.estimates,
                  (unsigned long long)sg.candidates, (unsigned long long)st.candidates);
        CHECK_MSG(c->method == RSV_INTERP_IDW ? gworst <= 1 : psnr(cpu, gpu, bytes) >= 45,
                  "%s: the GPU differs from the CPU by up to %d (PSNR %.1f dB)", c->name, gworst,
                  psnr(cpu, gpu, bytes));
        printf("%-28s GPU: max diff %d, PSNR %.1f dB, %.3f ms in the kernels\n", c->name, gworst,
               psnr(cpu, gpu, bytes), 1e3 * sg.device_seconds);
        rsv_renderer_free(rg);
        free(gpu);
    }
    if (c->method == RSV_INTERP_IDW) {
        /* the same candidates in the same order with the same arithmetic: the same bytes */
        CHECK_MSG(worst == 0, "%s: the scene differs from the CPU by up to %d (PSNR %.1f dB)",
                  c->name, worst, db);
    } else {
        CHECK_MSG(db >= 45, "%s: kriging PSNR %.1f dB < 45 (max difference %d)", c->name, db,
                  worst);
    }
    /* the picture is not empty: a test of two blank images would prove nothing */
    size_t lit = 0;
    for (size_t i = 0; i < bytes; i += 4)
        lit += cpu[i] > 0;
    CHECK_MSG(lit > 50, "%s: only %zu lit pixels", c->name, lit);
    if (strstr(c->name, "duplicates"))
        CHECK_MSG(cnt.fallbacks > 0, "%s: no singular system, the fallback is not tested", c->name);
    printf("%-28s PSNR %.1f dB, max diff %d, %llu estimates, %llu fallbacks, %zu lit pixels\n",
           c->name, db, worst, (unsigned long long)cnt.estimates, (unsigned long long)cnt.fallbacks,
           lit);
    free(cpu);
    free(host);
    free(prog);
    rsv_renderer_free(r);
    rsv_field_free(f);
}

/* Point values: the scene's estimate against rsv_field_probe (the CPU's estimate). */
static void compare_points(rsv_dataset *ds, const scene_case *c, double tol)
{
    rsv_field *f = build_field(ds, c);
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    enum { N = 400 };
    double *xyz = malloc(3 * N * sizeof *xyz), *v = malloc(N * sizeof *v);
    uint32_t *nb = malloc(N * sizeof *nb);
    unsigned seed = 12345;
    for (int i = 0; i < 3 * N; i++) {
        seed = seed * 1103515245u + 12345u;
        const int a = i % 3;
        xyz[i] = lo[a] + (hi[a] - lo[a]) * ((seed >> 8) & 0xffff) / 65535.0;
    }
    CHECK(rsv_field_probe(f, N, xyz, v, nb) == RSV_OK);
    rsv__scene sc;
    memset(&sc, 0, sizeof sc);
    sc.ix = f->ix;
    sc.in = f->in;
    const int paths = rsv__scene_paths(&sc);
    int nonzero = 0, bad = 0;
    double worst = 0;
    for (int i = 0; i < N; i++) {
        const double q[3] = {xyz[3 * i] - f->origin[0], xyz[3 * i + 1] - f->origin[1],
                             xyz[3 * i + 2] - f->origin[2]};
        rsv__ray_counts cnt = {0};
        uint32_t n = 0;
        const double s = rsv__scene_estimate(&sc, paths, q, &n, &cnt);
        const double rel = fabs(s - v[i]) / fmax(fabs(v[i]), 1);
        worst = rel > worst ? rel : worst;
        bad += rel > tol || n != nb[i];
        nonzero += v[i] != 0;
    }
    CHECK_MSG(bad == 0, "%s: %d of %d points differ (worst relative %.3g, tolerance %g)", c->name,
              bad, N, worst, tol);
    CHECK_MSG(nonzero > 20, "%s: only %d of %d points have neighbours", c->name, nonzero, N);
    free(xyz);
    free(v);
    free(nb);
    rsv_field_free(f);
}

static int compare_entry(const void *a, const void *b)
{
    const double *x = a, *y = b;
    if (x[0] != y[0])
        return x[0] < y[0] ? -1 : 1;
    return x[1] < y[1] ? -1 : x[1] > y[1];
}

/* rsv__knn_insert keeps the K smallest (d2, index), ascending, ties by index. */
/* DVR's transparent estimates (at or below v_clear) skip s and the TF: the same pixels and
 * counters as evaluating every one, with exact and legacy skipping, and v_clear covers real
 * intensities for a TF transparent below s = 0.4. */
static void clear_intensities(rsv_dataset *ds)
{
    rsv_tf *tf = rsv_tf_create();
    const double x[4] = {0, 0.4, 0.7, 1};
    const double rgba[4][4] = {{0, 0, 1, 0},
                               {0.2, 0.5, 1, 0},
                               {0.9, 0.5, 0.1, 0.3},
                               {1, 1, 0.8, 0.9}};
    CHECK(rsv_tf_set_points(tf, 4, x, rgba) == RSV_OK);
    for (int legacy = 0; legacy < 2; legacy++) {
        const scene_case c = {
            "clear", RSV_INTERP_IDW, legacy ? RSV_INDEX_OCTREE : RSV_INDEX_GRID, 0, 1,
            0,       RSV_MODE_DVR,   legacy ? RSV_SKIP_LEGACY : RSV_SKIP_EXACT,  0, 16};
        rsv_field *f = build_field(ds, &c);
        rsv_render_params p;
        rsv_render_params_init(&p);
        p.width = 80;
        p.height = 64;
        p.skip = c.skip;
        p.device = RSV_DEVICE_CPU;
        rsv_renderer *r = rsv_renderer_create();
        if (r)
            r->debug.lists = 0; /* the march, which the GPU mirrors */
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
        const size_t bytes = (size_t)p.width * (size_t)p.height * 4;
        uint8_t *fast = malloc(bytes), *full = malloc(bytes);
        rsv__scene sc;
        rsv__scene_from_renderer(&sc, r);
        const double vmax = f->i_max; /* (field.h) */
        CHECK_MSG(sc.comp.v_clear > 1 && sc.comp.v_clear < pow(vmax, 0.4) &&
                      sc.comp.v_clear > 0.999 * pow(vmax, 0.4),
                  "v_clear %g for I_max %g, s0 0.4", sc.comp.v_clear, vmax);
        rsv__ray_counts a = {0}, b = {0};
        rsv__scene_render_host(&sc, fast, p.width, p.height, 1, 0, 2, &a);
        sc.comp.v_clear = -1; /* every estimate through s and the TF */
        rsv__scene_render_host(&sc, full, p.width, p.height, 1, 0, 2, &b);
        int lit = 0;
        for (size_t k = 0; k < bytes; k += 4)
            lit += full[k] + full[k + 1] + full[k + 2] > 30;
        CHECK_MSG(memcmp(fast, full, bytes) == 0 && a.estimates == b.estimates &&
                      a.skipped == b.skipped && a.terminated == b.terminated && lit > 20,
                  "legacy %d: the fast path changed the image (lit %d) or the counts", legacy, lit);
        free(fast);
        free(full);
        rsv_renderer_free(r);
        rsv_field_free(f);
    }
    rsv_tf_free(tf);
}

static void knn_selection(void)
{
    unsigned seed = 7;
    for (int round = 0; round < 50; round++) {
        const int n = 1 + round * 7, k = 1 + round % RSV__GPU_KRIGING_MAX;
        double(*all)[2] = malloc((size_t)n * sizeof *all);
        rsv__knn knn = {0};
        for (int i = 0; i < n; i++) {
            seed = seed * 1103515245u + 12345u;
            const double d2 = (double)((seed >> 16) % 13); /* many ties */
            all[i][0] = d2;
            /* odd rounds insert the indices backwards: equal d2 with a smaller index arriving
             * later, as a grid's cell order gives */
            rsv__knn_insert(&knn, k, d2, (uint32_t)(round % 2 ? n - 1 - i : i));
            all[i][1] = round % 2 ? n - 1 - i : i;
        }
        qsort(all, (size_t)n, sizeof *all, compare_entry);
        const int expect = n < k ? n : k;
        CHECK_MSG(knn.count == expect, "round %d: kept %d, expected %d", round, knn.count, expect);
        for (int i = 0; i < expect && i < knn.count; i++)
            CHECK_MSG(knn.d2[i] == all[i][0] && knn.idx[i] == (uint32_t)all[i][1],
                      "round %d, rank %d: (%g, %u) instead of (%g, %g)", round, i, knn.d2[i],
                      knn.idx[i], all[i][0], all[i][1]);
        free(all);
    }
}

/* A field rebuilt under a set-up renderer: rendering refuses (the macrocells and the GPU's
 * copy of the samples are of the old build) until the renderer is set up again. */
static void rebuilt_field(rsv_dataset *ds, const rsv_tf *tf)
{
    const scene_case c = idw_case("rebuilt");
    rsv_field *f = build_field(ds, &c);
    rsv_render_params p;
    rsv_render_params_init(&p);
    p.width = p.height = 8;
    rsv_renderer *r = rsv_renderer_create();
    if (r)
        r->debug.lists = 0; /* the march, which the GPU mirrors */
    uint8_t px[8 * 8 * 4];
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    CHECK(rsv_renderer_render(r, px, NULL, NULL, NULL) == RSV_OK);
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.01;
    CHECK(rsv_field_build(f, ds, &fp) == RSV_OK);
    CHECK(rsv_renderer_render(r, px, NULL, NULL, NULL) == RSV_ERR_ARGUMENT);
    CHECK_MSG(strstr(rsv_renderer_error(r), "the field was rebuilt"), "'%s'",
              rsv_renderer_error(r));
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    CHECK(rsv_renderer_render(r, px, NULL, NULL, NULL) == RSV_OK);
    rsv_renderer_free(r);
    rsv_field_free(f);
}

/* Without a GPU, the field's upload fails; the failure is kept, so a second set-up does not
 * try again (each viewer frame would), and a rebuild forgets it. */
static void gpu_copy_failure(rsv_dataset *ds)
{
    if (rsv_cuda_available(NULL, 0))
        return; /* the upload works there: test_gpu_scene's GPU comparisons cover it */
    const scene_case c = idw_case("gpu copy");
    rsv_field *f = build_field(ds, &c);
    const struct rsv__gpu_samples *g = (const struct rsv__gpu_samples *)1;
    rsv__error e1 = {""}, e2 = {""};
    const rsv_status s1 = rsv__field_gpu_samples(f, &e1, &g);
    CHECK(s1 != RSV_OK && g == NULL && e1.message[0]);
    CHECK(f->device.status == s1); /* kept */
    CHECK(rsv__field_gpu_samples(f, &e2, &g) == s1 && strcmp(e1.message, e2.message) == 0);
    rsv_field_params fp;
    rsv_field_params_init(&fp);
    fp.radius = 0.0072;
    CHECK(rsv_field_build(f, ds, &fp) == RSV_OK);
    CHECK(f->device.status == RSV_OK); /* forgotten with the old index */
    rsv_field_free(f);
}

/* Every pixel belongs to exactly one progressive level, and a warp's 32 pixels lie in one
 * 8 x 4 tile of its level. */
static void level_pixels(void)
{
    const int W = 37, H = 23;
    int *seen = calloc((size_t)W * H, sizeof *seen);
    for (int stride = 16; stride >= 1; stride /= 2) {
        const long count = rsv__level_count(W, H, stride);
        CHECK(count % 32 == 0); /* whole warps of 8 x 4 tiles */
        for (long n = 0; n < count; n++) {
            int i, j;
            if (rsv__level_pixel(W, H, stride, stride != 16, n, &i, &j)) {
                CHECK(i >= 0 && i < W && j >= 0 && j < H);
                if (i >= 0 && i < W && j >= 0 && j < H)
                    seen[j * W + i]++;
            }
        }
    }
    int wrong = 0;
    for (int i = 0; i < W * H; i++)
        wrong += seen[i] != 1;
    for (long n = 0; n < 32; n++) { /* the first warp of the full level: columns 0-7, rows 0-3 */
        int i = -1, j = -1;
        CHECK(rsv__level_pixel(W, H, 1, 0, n, &i, &j) && i == n % 8 && j == n / 8);
    }
    CHECK_MSG(wrong == 0, "%d pixels computed other than once over the levels", wrong);
    free(seen);
}

/* Device selection: CUDA says why it cannot be had; AUTO renders on the CPU with a note;
 * the GPU refuses kriging beyond its neighbour cap. */
static void device_choice(rsv_dataset *ds, const rsv_tf *tf)
{
    scene_case c = idw_case("device");
    rsv_field *f = build_field(ds, &c);
    rsv_render_params p;
    rsv_render_params_init(&p);
    CHECK(p.device == RSV_DEVICE_AUTO);
    p.width = p.height = 16;
    rsv_renderer *r = rsv_renderer_create();
    if (r)
        r->debug.lists = 0; /* the march, which the GPU mirrors */
    char info[256];
    const int gpu = rsv_cuda_available(info, sizeof info);
    CHECK(strlen(info) > 0);
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    rsv_device_info d;
    rsv_renderer_device_info(r, &d);
    if (gpu) {
        CHECK(d.device == RSV_DEVICE_CUDA && d.note[0] == 0 && d.upload_bytes > 0);
    } else {
        CHECK(d.device == RSV_DEVICE_CPU);
        CHECK_MSG(strstr(d.note, info) && strstr(d.note, "rendering on the CPU"), "note '%s'",
                  d.note);
        p.device = RSV_DEVICE_CUDA;
        CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_ERR_UNSUPPORTED);
        CHECK_MSG(strstr(rsv_renderer_error(r), "cannot render on the GPU") &&
                      strstr(rsv_renderer_error(r), info),
                  "error '%s'", rsv_renderer_error(r));
    }
    p.device = RSV_DEVICE_CPU;
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    rsv_renderer_device_info(r, &d);
    CHECK(d.device == RSV_DEVICE_CPU && d.note[0] == 0 && strcmp(d.name, "CPU") == 0);
    p.device = (rsv_device)7;
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_renderer_error(r), "unknown device 7") != NULL);
    rsv_renderer_free(r);
    rsv_field_free(f);

    c.method = RSV_INTERP_KRIGING;
    c.kriging_max = RSV__GPU_KRIGING_MAX + 1;
    f = build_field(ds, &c);
    r = rsv_renderer_create();
    if (r)
        r->debug.lists = 0; /* the march, which the GPU mirrors */
    p.device = RSV_DEVICE_CPU;
    CHECK(rsv_renderer_setup(r, f, tf, &p) == RSV_OK);
    char why[256] = "";
    CHECK(rsv__scene_unsupported(r, why, sizeof why) == 1);
    CHECK_MSG(strstr(why, "at most 64 neighbours") && strstr(why, "KRIGING_MAX is 65"), "'%s'",
              why);
    rsv_field_free(f);
    rsv_renderer_free(r);
}

int main(void)
{
    rsv_dataset *ds = film();
    rsv_tf *tf = rsv_tf_create();
    const double x[4] = {0, 0.3, 0.6, 1};
    const double rgba[4][4] = {{0, 0, 0, 0},
                               {0.1, 0.2, 0.9, 0.05},
                               {0.9, 0.5, 0.1, 0.3},
                               {1, 1, 0.8, 0.9}};
    CHECK(rsv_tf_set_points(tf, 4, x, rgba) == RSV_OK);
    const scene_case cases[] = {
        {"idw1 grid dvr exact", RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 1, 0, RSV_MODE_DVR,
         RSV_SKIP_EXACT, 0, 16},
        {"idw2 grid mip none", RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 2, 0, RSV_MODE_MIP, RSV_SKIP_NONE,
         0, 16},
        {"idw1.5 grid sum exact", RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 1.5, 0, RSV_MODE_SUM,
         RSV_SKIP_EXACT, 0, 16},
        {"idw1 aniso grid dvr exact", RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 1, 1, RSV_MODE_DVR,
         RSV_SKIP_EXACT, 0, 16},
        {"idw1 grid dvr transparent", RSV_INTERP_IDW, RSV_INDEX_GRID, 0, 1, 0, RSV_MODE_DVR,
         RSV_SKIP_EXACT, 1, 16},
        {"idw1 octree dvr legacy", RSV_INTERP_IDW, RSV_INDEX_OCTREE, 0, 1, 0, RSV_MODE_DVR,
         RSV_SKIP_LEGACY, 0, 16},
        {"idw1 octree leaf dvr", RSV_INTERP_IDW, RSV_INDEX_OCTREE, 1, 1, 0, RSV_MODE_DVR,
         RSV_SKIP_NONE, 0, 16},
        {"idw2 octree mip exact", RSV_INTERP_IDW, RSV_INDEX_OCTREE, 0, 2, 0, RSV_MODE_MIP,
         RSV_SKIP_EXACT, 0, 16},
        {"kriging16 grid dvr exact", RSV_INTERP_KRIGING, RSV_INDEX_GRID, 0, 1, 0, RSV_MODE_DVR,
         RSV_SKIP_EXACT, 0, 16},
        {"kriging64 aniso grid mip", RSV_INTERP_KRIGING, RSV_INDEX_GRID, 0, 1, 1, RSV_MODE_MIP,
         RSV_SKIP_EXACT, 0, 64},
        {"kriging8 octree sum", RSV_INTERP_KRIGING, RSV_INDEX_OCTREE, 0, 1, 0, RSV_MODE_SUM,
         RSV_SKIP_NONE, 0, 8},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++)
        compare_case(ds, tf, &cases[i]);
    /* duplicate positions: singular systems, IDW over the same neighbours on both */
    rsv_dataset *twice = film_samples(1);
    const scene_case dup = {"kriging16 duplicates",
                            RSV_INTERP_KRIGING,
                            RSV_INDEX_GRID,
                            0,
                            1,
                            0,
                            RSV_MODE_DVR,
                            RSV_SKIP_EXACT,
                            0,
                            16};
    compare_case(twice, tf, &dup);
    rebuilt_field(twice, tf);
    gpu_copy_failure(twice);
    rsv_dataset_free(twice);
    compare_points(ds, &cases[0], 1e-12);
    compare_points(ds, &cases[3], 1e-12);
    compare_points(ds, &cases[6], 1e-12);
    compare_points(ds, &cases[8], 1e-6);
    compare_points(ds, &cases[9], 1e-6);
    knn_selection();
    clear_intensities(ds);
    level_pixels();
    device_choice(ds, tf);
    rsv_tf_free(tf);
    rsv_dataset_free(ds);
    return check_report("test_gpu_scene");
}
