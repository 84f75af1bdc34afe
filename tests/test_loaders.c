/* test_loaders.c — every loader layout against files written independently by h5py/numpy
 * (tests/fixtures/make_fixtures.py): values and counts exact, for several batch sizes and
 * thresholds; a failed load leaves the dataset unchanged.
 * Usage: test_loaders FIXTURE_DIR */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rsv.h"

static const char *dir;

/* Reads NAME.ref.bin: rows of 4 float64. */
static double *read_ref(const char *name, size_t *rows)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s.ref.bin", dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    fseek(f, 0, SEEK_END);
    long bytes = ftell(f);
    fseek(f, 0, SEEK_SET);
    double *v = malloc((size_t)bytes);
    if (!v || fread(v, 1, (size_t)bytes, f) != (size_t)bytes) {
        fprintf(stderr, "cannot read %s\n", path);
        exit(2);
    }
    fclose(f);
    *rows = (size_t)bytes / (4 * sizeof(double));
    return v;
}

/* Loads `input` and compares with the reference filtered by the same rules. */
static void check_layout(const char *input, const char *ref_name, double threshold, size_t batch,
                         int expect_frames)
{
    size_t rows;
    double *ref = read_ref(ref_name, &rows);
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, input);
    rsv_load_options o;
    rsv_load_options_init(&o);
    o.threshold = threshold;
    o.batch_size = batch;
    rsv_dataset *ds = rsv_dataset_create(&o);
    rsv_status st = rsv_dataset_load(ds, path);
    CHECK_MSG(st == RSV_OK, "%s: %s", input, rsv_dataset_error(ds));
    if (st != RSV_OK) {
        rsv_dataset_free(ds);
        free(ref);
        return;
    }
    double origin[3];
    rsv_dataset_origin(ds, origin);
    const float *c[4];
    rsv_dataset_columns(ds, &c[0], &c[1], &c[2], &c[3]);
    size_t kept = 0, nonfinite = 0, below = 0, mismatches = 0;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double imax = -INFINITY;
    for (size_t i = 0; i < rows; i++) {
        const double *r = ref + 4 * i;
        if (isfinite(r[3]) && r[3] < threshold) { /* whatever its coordinates */
            below++;
            continue;
        }
        if (!(isfinite(r[0]) && isfinite(r[1]) && isfinite(r[2]) && isfinite(r[3]))) {
            nonfinite++;
            continue;
        }
        if (kept < rsv_dataset_count(ds)) {
            for (int a = 0; a < 3; a++) {
                mismatches += c[a][kept] != (float)(r[a] - origin[a]);
                lo[a] = fmin(lo[a], r[a]);
                hi[a] = fmax(hi[a], r[a]);
            }
            mismatches += c[3][kept] != (float)r[3];
            imax = fmax(imax, r[3]);
        }
        kept++;
    }
    rsv_load_report rep;
    rsv_dataset_report(ds, &rep);
    CHECK_MSG(rep.read == rows, "%s: read %llu of %zu", input, (unsigned long long)rep.read, rows);
    CHECK_MSG(rep.kept == kept && rsv_dataset_count(ds) == kept, "%s: kept %zu, expected %zu",
              input, rsv_dataset_count(ds), kept);
    CHECK_MSG(rep.dropped_nonfinite == nonfinite, "%s: nonfinite %llu, expected %zu", input,
              (unsigned long long)rep.dropped_nonfinite, nonfinite);
    CHECK_MSG(rep.dropped_threshold == below, "%s: below threshold %llu, expected %zu", input,
              (unsigned long long)rep.dropped_threshold, below);
    CHECK_MSG(mismatches == 0, "%s (batch %zu): %zu values differ", input, batch, mismatches);
    CHECK_MSG(rep.batches >= (rows + batch - 1) / batch, "%s: %llu batches for batch size %zu",
              input, (unsigned long long)rep.batches, batch);
    double blo[3], bhi[3], dmax;
    rsv_dataset_bounds(ds, blo, bhi);
    rsv_dataset_intensity_range(ds, NULL, &dmax);
    for (int a = 0; a < 3; a++)
        CHECK(blo[a] == lo[a] && bhi[a] == hi[a]);
    CHECK(dmax == imax);
    CHECK_MSG(rsv_dataset_has_frames(ds) == expect_frames, "%s: frames", input);
    CHECK(rsv_dataset_memory(ds) <= 16 * kept + 4096);
    rsv_dataset_free(ds);
    free(ref);
}

static void check_all_layouts(void)
{
    static const struct {
        const char *input, *ref;
        int frames;
    } cases[] = {
        {"cols_f32.h5", "cols_f32", 1},           /* NXdata, signal names 'counts', frames */
        {"cols_f64_gzip.h5", "cols_f64_gzip", 0}, /* Qx/Qy/Qz/I, chunked gzip + shuffle */
        {"matrix_f64.h5", "matrix_f64", 0},       /* (N,4) float64 */
        {"matrix_f32_gzip.h5", "matrix_f32_gzip", 0},
        {"int_counts.h5", "int_counts", 0}, /* uint16 intensities */
        {"two_matrices.h5:/b", "two_matrices_b", 0},
        {"two_groups.h5:/e2/data", "two_groups_e2", 0},
        {"good.csv", "good", 0},
        {"good.txt", "good_txt", 0},
    };
    const size_t batches[] = {10000000, 1000, 7};
    const double thresholds[] = {0, 1000};
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++)
        for (size_t b = 0; b < 3; b++)
            for (size_t t = 0; t < 2; t++)
                check_layout(cases[i].input, cases[i].ref, thresholds[t], batches[b],
                             cases[i].frames);
}

/* A failed load leaves what was loaded before untouched. */
static void check_rollback(void)
{
    static const char *const bad[] = {"truncated.h5", "three.csv", "garbage.txt", "none.h5",
                                      "mismatch.h5",  "long.txt",  "not_hdf5.h5"};
    char path[1024];
    rsv_dataset *ds = rsv_dataset_create(NULL);
    snprintf(path, sizeof path, "%s/good.csv", dir);
    CHECK(rsv_dataset_load(ds, path) == RSV_OK);
    rsv_load_report before, after;
    rsv_dataset_report(ds, &before);
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, bad[i]);
        rsv_status st = rsv_dataset_load(ds, path);
        CHECK_MSG(st == RSV_ERR_FORMAT, "%s: status %d", bad[i], (int)st);
        CHECK_MSG(strstr(rsv_dataset_error(ds), bad[i]) != NULL, "%s: message '%s' lacks the file",
                  bad[i], rsv_dataset_error(ds));
        rsv_dataset_report(ds, &after);
        CHECK(after.read == before.read && after.kept == before.kept);
        CHECK(rsv_dataset_count(ds) == before.kept);
    }
    /* Loading a second good file appends. */
    snprintf(path, sizeof path, "%s/good.txt", dir);
    CHECK(rsv_dataset_load(ds, path) == RSV_OK);
    CHECK(rsv_dataset_count(ds) == before.kept + 298);
    rsv_dataset_free(ds);
}

/* rsv_load_options_check: a bad columns' choice is refused with its reason, a good one not. */
static void check_options_check(void)
{
    rsv_load_options o;
    rsv_load_options_init(&o);
    char why[256];
    CHECK(rsv_load_options_check(&o, why, sizeof why) == RSV_OK && why[0] == '\0');
    strcpy(o.columns, "qx,qy,qz");
    CHECK(rsv_load_options_check(&o, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "three columns"));
    strcpy(o.columns, "h, k ,l,5");
    CHECK_MSG(rsv_load_options_check(&o, why, sizeof why) == RSV_OK, "%s", why);
    o.batch_size = 0;
    CHECK(rsv_load_options_check(&o, why, sizeof why) == RSV_ERR_ARGUMENT &&
          strstr(why, "BATCH_SIZE"));
    /* a load with a bad choice fails before it reads the file */
    rsv_load_options_init(&o);
    strcpy(o.columns, "0,1,2,2");
    rsv_dataset *ds = rsv_dataset_create(&o);
    CHECK(rsv_dataset_load(ds, "/no/such/file.txt") == RSV_ERR_ARGUMENT &&
          strstr(rsv_dataset_error(ds), "Qz and I are the same column"));
    rsv_dataset_free(ds);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_loaders FIXTURE_DIR\n");
        return 2;
    }
    dir = argv[1];
    check_all_layouts();
    check_rollback();
    check_options_check();
    return check_report("test_loaders");
}
