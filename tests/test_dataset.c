/* test_dataset.c — the data model: filtering, counts, precision, frames, borrowing,
 * rollback and memory per sample. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rsv.h"

static void test_filtering_and_counts(void)
{
    rsv_load_options o;
    rsv_load_options_init(&o);
    o.threshold = 10;
    rsv_dataset *ds = rsv_dataset_create(&o);
    const double qx[6] = {1, 2, NAN, 4, 5, 6}, qy[6] = {0, 0, 0, INFINITY, 0, 1};
    const double qz[6] = {0, 0, 0, 0, 0, 2}, in[6] = {10, 9.99, 50, 50, -INFINITY, 1e5};
    CHECK(rsv_dataset_append(ds, 6, qx, qy, qz, in, NULL) == RSV_OK);
    rsv_load_report r;
    rsv_dataset_report(ds, &r);
    CHECK(r.read == 6);
    CHECK(r.kept == 2); /* I = 10 is kept (I < threshold is dropped), 1e5 kept */
    CHECK(r.dropped_threshold == 1);
    CHECK(r.dropped_nonfinite == 3);
    CHECK(rsv_dataset_count(ds) == 2);
    double lo[3], hi[3], imin, imax;
    rsv_dataset_bounds(ds, lo, hi);
    CHECK(lo[0] == 1 && hi[0] == 6 && lo[1] == 0 && hi[1] == 1 && lo[2] == 0 && hi[2] == 2);
    rsv_dataset_intensity_range(ds, &imin, &imax);
    CHECK(imin == 10 && imax == 1e5);
    CHECK(!rsv_dataset_has_frames(ds));
    CHECK(rsv_dataset_frame(ds, 0) == -1);
    rsv_dataset_free(ds);
}

/* |Q| ~ 4 with neighbours 1e-4 apart: coordinates must survive to ~1e-7. */
static void test_precision(void)
{
    enum { N = 2000 };
    double qx[N], qy[N], qz[N], in[N];
    for (int i = 0; i < N; i++) {
        qx[i] = 3.9 + 1e-4 * i + 1e-7 * (i % 7);
        qy[i] = -2.2 + 1e-4 * (i % 13);
        qz[i] = 1.5;
        in[i] = i;
    }
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_append(ds, N, qx, qy, qz, in, NULL) == RSV_OK);
    double origin[3];
    rsv_dataset_origin(ds, origin);
    const float *x, *y, *z, *I;
    rsv_dataset_columns(ds, &x, &y, &z, &I);
    double worst = 0;
    for (int i = 0; i < N; i++) {
        worst = fmax(worst, fabs(origin[0] + x[i] - qx[i]));
        worst = fmax(worst, fabs(origin[1] + y[i] - qy[i]));
        worst = fmax(worst, fabs(origin[2] + z[i] - qz[i]));
    }
    CHECK_MSG(worst < 2e-8, "worst reconstruction error %g", worst);
    /* The spacing of neighbours is preserved to 1e-3 relative. */
    for (int i = 1; i < N; i++)
        if (i % 7 != 0)
            CHECK_NEAR((double)x[i] - x[i - 1], qx[i] - qx[i - 1], 1e-7);
    CHECK(rsv_dataset_memory(ds) <= 16 * (size_t)N);
    rsv_dataset_free(ds);
}

static void test_frames(void)
{
    enum { N = 100 };
    double q[N], in[N];
    int32_t fr[N];
    for (int i = 0; i < N; i++) {
        q[i] = i;
        in[i] = i % 10; /* every tenth sample below threshold 1 */
        fr[i] = i / 25;
    }
    rsv_load_options o;
    rsv_load_options_init(&o);
    o.threshold = 1;
    rsv_dataset *ds = rsv_dataset_create(&o);
    CHECK(rsv_dataset_append(ds, N / 2, q, q, q, in, fr) == RSV_OK);
    CHECK(rsv_dataset_append(ds, N / 2, q + N / 2, q + N / 2, q + N / 2, in + N / 2, fr + N / 2) ==
          RSV_OK);
    CHECK(rsv_dataset_has_frames(ds));
    CHECK(rsv_dataset_count(ds) == 90);
    const float *x;
    rsv_dataset_columns(ds, &x, NULL, NULL, NULL);
    double origin[3];
    rsv_dataset_origin(ds, origin);
    int ok = 1;
    for (size_t i = 0; i < rsv_dataset_count(ds); i++) {
        int src = (int)lround(origin[0] + x[i]);
        ok &= rsv_dataset_frame(ds, i) == src / 25;
    }
    CHECK(ok);
    CHECK(rsv_dataset_frame(ds, 90) == -1);
    /* Appending without frames makes frames unknown. */
    CHECK(rsv_dataset_append(ds, 1, q + 5, q + 5, q + 5, in + 5, NULL) == RSV_OK);
    CHECK(!rsv_dataset_has_frames(ds));
    rsv_dataset_free(ds);

    /* keep_frames = 0 drops them. */
    rsv_load_options_init(&o);
    o.keep_frames = 0;
    ds = rsv_dataset_create(&o);
    CHECK(rsv_dataset_append(ds, N, q, q, q, in, fr) == RSV_OK);
    CHECK(!rsv_dataset_has_frames(ds));
    rsv_dataset_free(ds);
}

static void test_share(void)
{
    float x[3] = {0, 1, 2}, y[3] = {0, 0, 0}, z[3] = {1, 1, 1}, in[3] = {5, 6, 7};
    const double origin[3] = {10, 20, 30};
    rsv_dataset *ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_share_f32(ds, 3, origin, x, y, z, in) == RSV_OK);
    const float *px;
    rsv_dataset_columns(ds, &px, NULL, NULL, NULL);
    CHECK(px == x); /* no copy */
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    CHECK(lo[0] == 10 && hi[0] == 12 && lo[2] == 31);
    CHECK(rsv_dataset_memory(ds) == 0);
    const double d = 1;
    CHECK(rsv_dataset_append(ds, 1, &d, &d, &d, &d, NULL) == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_dataset_error(ds), "borrows") != NULL);
    rsv_dataset_free(ds);

    in[1] = NAN;
    ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_share_f32(ds, 3, NULL, x, y, z, in) == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_dataset_error(ds), "sample 1") != NULL);
    rsv_dataset_free(ds);
}

static void test_bad_arguments(void)
{
    rsv_load_options o;
    rsv_load_options_init(&o);
    o.batch_size = 0;
    rsv_dataset *ds = rsv_dataset_create(&o);
    CHECK(rsv_dataset_load(ds, "whatever.h5") == RSV_ERR_ARGUMENT);
    CHECK(strstr(rsv_dataset_error(ds), "BATCH_SIZE") != NULL);
    rsv_dataset_free(ds);

    ds = rsv_dataset_create(NULL);
    CHECK(rsv_dataset_load(ds, "/nonexistent/dir/file.h5") == RSV_ERR_IO);
    CHECK(strstr(rsv_dataset_error(ds), "/nonexistent/dir/file.h5") != NULL);
    CHECK(strstr(rsv_dataset_error(ds), "No such file") != NULL);
    CHECK(rsv_dataset_load(ds, "") == RSV_ERR_ARGUMENT);
    CHECK(rsv_dataset_append(ds, 3, NULL, NULL, NULL, NULL, NULL) == RSV_ERR_ARGUMENT);
    CHECK(rsv_dataset_count(ds) == 0);
    rsv_dataset_free(ds);
    rsv_dataset_free(NULL); /* accepted */

    CHECK(strcmp(rsv_status_string(RSV_OK), "ok") == 0);
    CHECK(strcmp(rsv_status_string((rsv_status)99), "unknown status") == 0);
    CHECK(strcmp(rsv_version_string(), RSV_VERSION_STRING) == 0);
    CHECK(rsv_version_number() == RSV_VERSION_NUMBER);
}

int main(void)
{
    test_filtering_and_counts();
    test_precision();
    test_frames();
    test_share();
    test_bad_arguments();
    return check_report("test_dataset");
}
