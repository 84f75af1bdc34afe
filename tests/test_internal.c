/* test_internal.c — internal pieces: the k-NN grid against brute force, Poisson deviates,
 * the sort by cell and the grid's order, the simulator's geometry helpers, atomic output
 * files. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../src/index/knn.h"
#include "../src/interp/field.h"
#include "../src/io/atomic_file.h"
#include "../src/render/annotate.h"
#include "../src/sim/random.h"
#include "../src/sim/sim.h"
#include "check.h"
#include "film_data.h"

static int accept_even(const void *ctx, size_t index, const double off[3])
{
    (void)ctx;
    (void)off;
    return index % 2 == 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void check_knn(size_t n, double cell, int clustered)
{
    float *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    rsv__rng r = rsv__rng_for(7, n, 0);
    for (size_t i = 0; i < n; i++) {
        double s = clustered && i % 3 ? 0.01 : 1.0;
        x[i] = (float)(s * rsv__uniform(&r));
        y[i] = (float)(s * rsv__uniform(&r));
        z[i] = clustered ? 0.5f : (float)rsv__uniform(&r); /* flat or 3-D */
    }
    double *all = malloc(n * sizeof *all);
    rsv__index g;
    rsv__error err;
    CHECK(rsv__index_build(&g, &err, RSV_INDEX_GRID, n, x, y, z, NULL, cell, cell, 0) == RSV_OK);
    int bad = 0;
    for (int t = 0; t < 200; t++) {
        double q[3] = {1.2 * rsv__uniform(&r) - 0.1, 1.2 * rsv__uniform(&r) - 0.1,
                       clustered ? 0.5 : rsv__uniform(&r)};
        size_t self = SIZE_MAX;
        if (t % 2) { /* query on a sample, excluding it */
            self = (size_t)(rsv__uniform(&r) * (double)n);
            q[0] = x[self];
            q[1] = y[self];
            q[2] = z[self];
        }
        const int k = 5;
        rsv__knn_result got[5];
        const double max_dist = t % 5 == 4 ? 0.05 : INFINITY;
        int found = rsv__knn_query(&g, q, self, k, max_dist, t % 4 == 3 ? accept_even : NULL, NULL,
                                   got);
        /* brute force: all accepted distances, sorted */
        size_t nb = 0;
        for (size_t i = 0; i < n; i++)
            if (i != self && !(t % 4 == 3 && i % 2))
                all[nb++] = (x[i] - q[0]) * (x[i] - q[0]) + (y[i] - q[1]) * (y[i] - q[1]) +
                            (z[i] - q[2]) * (z[i] - q[2]);
        qsort(all, nb, sizeof *all, cmp_double);
        while (nb > 0 && all[nb - 1] > max_dist * max_dist)
            nb--;
        if (nb > (size_t)k)
            nb = (size_t)k;
        bad += (size_t)found != nb;
        for (size_t i = 0; i < (size_t)found && i < nb; i++)
            bad += fabs(got[i].dist2 - all[i]) > 1e-12;
    }
    CHECK_MSG(bad == 0, "n=%zu cell=%g: %d mismatches", n, cell, bad);
    rsv__index_free(&g);
    free(all);
    free(x);
    free(y);
    free(z);
}

/* Box occupancy against brute force, for both index kinds. */
static void check_box(void)
{
    const size_t n = 2000;
    float *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    rsv__rng r = rsv__rng_for(11, 0, 0);
    for (size_t i = 0; i < n; i++) { /* clustered: a box often misses everything */
        double c = (double)(i % 5) * 0.2;
        x[i] = (float)(c + 0.15 * rsv__uniform(&r));
        y[i] = (float)(c + 0.15 * rsv__uniform(&r));
        z[i] = (float)(0.5 * rsv__uniform(&r));
    }
    for (int kind = 0; kind < 2; kind++) {
        rsv__index ix;
        rsv__error err;
        CHECK(rsv__index_build(&ix, &err, (rsv_index_kind)kind, n, x, y, z, NULL, 0.01, 0, 1) ==
              RSV_OK);
        int bad = 0, hits = 0;
        for (int t = 0; t < 3000; t++) {
            double lo[3], hi[3], rad = 0.002 + 0.03 * rsv__uniform(&r);
            for (int a = 0; a < 3; a++) {
                lo[a] = 1.1 * rsv__uniform(&r) - 0.05;
                hi[a] = lo[a] + 0.1 * rsv__uniform(&r);
            }
            int want = 0;
            for (size_t i = 0; i < n && !want; i++) {
                double d2 = 0, p[3] = {x[i], y[i], z[i]};
                for (int a = 0; a < 3; a++) {
                    double d = p[a] < lo[a] ? lo[a] - p[a] : p[a] > hi[a] ? p[a] - hi[a] : 0;
                    d2 += d * d;
                }
                want = d2 < rad * rad;
            }
            hits += want;
            bad += rsv__index_box_occupied(&ix, lo, hi, rad) != want;
        }
        CHECK_MSG(bad == 0 && hits > 100 && hits < 2900, "kind %d: %d wrong of 3000 (%d hits)",
                  kind, bad, hits);
        rsv__index_free(&ix);
    }
    free(x);
    free(y);
    free(z);
}

/* The grid's candidate blocks against brute force: narrow cells along x with the dense
 * table, cubic cells with it, and (samples spread over a box too large for it) the hash
 * table alone. Every sample within r is in a block, the blocks come in ascending order
 * without overlap (the order the sums of conventions §3 are taken in, on the CPU and the GPU). */
typedef struct blocks_seen {
    size_t n, last_end;
    int ordered;
    unsigned char *in;
} blocks_seen;

static void note_block(void *ctx, size_t start, size_t count)
{
    blocks_seen *b = ctx;
    b->ordered &= start >= b->last_end && count > 0 && start + count <= b->n;
    b->last_end = start + count;
    for (size_t i = start; i < start + count && i < b->n; i++)
        b->in[i] = 1;
}

/* The sort by cell against a stable reference (qsort of key, then place): keys of 1 to 63
 * bits (no low pass, one, several, an even number), all in one bucket or spread, few and
 * enough for the threads (>= 65536). */
typedef struct keyed {
    uint64_t key;
    uint32_t at;
} keyed;

static int cmp_keyed(const void *a, const void *b)
{
    const keyed *p = a, *q = b;
    return p->key < q->key ? -1 : p->key > q->key ? 1 : p->at < q->at ? -1 : p->at > q->at;
}

static void check_cell_sort(void)
{
    const int widths[] = {1, 12, 16, 17, 27, 38, 49, 63};
    const size_t sizes[] = {1, 1000, 200000};
    rsv__rng g = rsv__rng_for(29, 0, 0);
    for (size_t si = 0; si < 3; si++)
        for (int wi = 0; wi < 8; wi++)
            for (int skew = 0; skew < 2; skew++) {
                const size_t n = sizes[si];
                const uint64_t max = ((uint64_t)1 << widths[wi]) - 1;
                uint64_t *keys = malloc(n * sizeof *keys), *sorted = malloc(n * sizeof *sorted);
                uint32_t *order = malloc(n * sizeof *order);
                keyed *ref = malloc(n * sizeof *ref);
                for (size_t i = 0; i < n; i++) {
                    /* skewed: a handful of keys in the top bucket, many repeats */
                    const double u = rsv__uniform(&g);
                    uint64_t k = skew ? max - (uint64_t)(u * 5) % (max + 1)
                                      : (uint64_t)(u * (double)max);
                    k = k > max ? max : k;
                    keys[i] = k;
                    ref[i] = (keyed){k, (uint32_t)i};
                }
                qsort(ref, n, sizeof *ref, cmp_keyed);
                CHECK(rsv__cell_sort(keys, n, max, sorted, order) == 0);
                size_t bad = 0;
                for (size_t i = 0; i < n; i++)
                    bad += sorted[i] != ref[i].key || order[i] != ref[i].at;
                CHECK_MSG(bad == 0, "cell sort: %zu samples, %d-bit keys, skew %d: %zu misplaced",
                          n, widths[wi], skew, bad);
                free(keys);
                free(sorted);
                free(order);
                free(ref);
            }
}

/* The grid's order, with the dense table (of a few cells, and of over 2^22, more than the
 * caches hold) and with the hash, on enough samples for every thread: the
 * samples by cell in row order and within a cell in the caller's order, the copy equal to
 * the samples in that order, first[] and the hash's cells equal to a count. */
static void check_grid_order(void)
{
    const size_t most = 600000;
    float *x = malloc(most * sizeof *x), *y = malloc(most * sizeof *y),
          *z = malloc(most * sizeof *z), *v = malloc(most * sizeof *v);
    rsv__rng g = rsv__rng_for(31, 0, 0);
    /* far: a second cluster 1e3 away, no dense table; the third box: 1000 x 100 x 45 cells */
    const struct {
        size_t n;
        int far;
        double side[3];
    } cases[] = {{150000, 0, {0.05, 0.05, 0.01}},
                 {150000, 1, {0.05, 0.05, 0.01}},
                 {most, 0, {0.4995, 0.1995, 0.0895}}};
    for (int c = 0; c < 3; c++) {
        const size_t n = cases[c].n;
        const int far = cases[c].far;
        for (size_t i = 0; i < n; i++) {
            const double off = far ? 1e3 * (double)(i % 2) : 0;
            x[i] = (float)(off + cases[c].side[0] * rsv__uniform(&g));
            y[i] = (float)(off + cases[c].side[1] * rsv__uniform(&g));
            z[i] = (float)(off + cases[c].side[2] * (double)(int)(20 * rsv__uniform(&g)) / 20);
            v[i] = (float)i;
        }
        rsv__index ix;
        rsv__error err;
        CHECK(rsv__index_build(&ix, &err, RSV_INDEX_GRID, n, x, y, z, v, 0.001, 0.002, 4) ==
              RSV_OK);
        const rsv__cell_grid *gr = &ix.grid;
        const size_t total = rsv__grid_box_cells(gr);
        CHECK_MSG((gr->first != NULL) == !far && (c < 2 || total > ((size_t)1 << 22)),
                  "case %d: dense table %d, %zu cells", c, gr->first != NULL, total);
        unsigned char *seen = calloc(n, 1);
        size_t bad = 0, cells = 0, prev_cell = 0;
        for (size_t d = 0; d < n; d++) {
            const uint32_t s = ix.perm[d];
            const size_t cell = rsv__grid_linear(gr, rsv__grid_axis(gr, 0, x[s]),
                                                 rsv__grid_axis(gr, 1, y[s]),
                                                 rsv__grid_axis(gr, 2, z[s]));
            bad += s >= n || seen[s] || ix.x[d] != x[s] || ix.y[d] != y[s] || ix.z[d] != z[s] ||
                   ix.v[d] != v[s];
            if (s < n)
                seen[s] = 1;
            if (d > 0)
                bad += cell < prev_cell || (cell == prev_cell && s < ix.perm[d - 1]);
            if (d == 0 || cell != prev_cell) {
                if (gr->first)
                    bad += gr->first[cell] != d || (d > 0 && gr->first[prev_cell + 1] != d);
                else {
                    const uint32_t c = rsv__grid_find(gr, rsv__grid_axis(gr, 0, x[s]),
                                                      rsv__grid_axis(gr, 1, y[s]),
                                                      rsv__grid_axis(gr, 2, z[s]));
                    bad += c != cells || gr->start[c] != d;
                }
                cells++;
            }
            prev_cell = cell;
        }
        CHECK_MSG(bad == 0 && cells == gr->cells, "case %d: %zu wrong places, %zu cells of %zu", c,
                  bad, cells, gr->cells);
        free(seen);
        rsv__index_free(&ix);
    }
    free(x);
    free(y);
    free(z);
    free(v);
}

/* The index's build out of memory: under address-space limits from a little above what the
 * process holds to enough, each build of a grid (dense and hashed) and an octree over 5 x 10^5
 * samples either succeeds or fails with RSV_ERR_NOMEM and a message saying so, and frees
 * what it took (the next, larger limit succeeds once there is room). In a child process;
 * not under ASan or TSan (gcc's and clang's spellings), whose shadow memory needs more
 * address space than any limit here leaves. */
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SANITIZED 1
#endif
#endif

#ifdef SANITIZED
static void check_index_nomem(void) {}
#else
static long address_space(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    long pages = 0;
    if (f) {
        if (fscanf(f, "%ld", &pages) != 1)
            pages = 0;
        fclose(f);
    }
    return pages * sysconf(_SC_PAGESIZE);
}

static void check_index_nomem(void)
{
    fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
#ifdef _OPENMP
        omp_set_num_threads(1); /* no thread stacks to map under the limit */
#endif
        const size_t n = 500000;
        float *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
        rsv__rng g = rsv__rng_for(37, 0, 0);
        for (size_t i = 0; i < n; i++) {
            x[i] = (float)(0.1 * rsv__uniform(&g));
            y[i] = (float)(0.1 * rsv__uniform(&g));
            z[i] = (float)(0.1 * rsv__uniform(&g));
        }
        int bad = 0, nomem = 0, ok = 0;
        for (int kind = 0; kind < 3; kind++) {
            if (kind == 1) /* half the samples 10^3 away: no dense table */
                for (size_t i = 0; i < n; i += 2)
                    z[i] += 1e3f;
            int last_ok = 0;
            for (long extra = 1 << 20; extra <= 97L << 20; extra += 6 << 20) {
                const long held = address_space();
                struct rlimit rl = {(rlim_t)(held + extra), (rlim_t)(held + extra)}, none;
                getrlimit(RLIMIT_AS, &none);
                rl.rlim_max = none.rlim_max;
                if (setrlimit(RLIMIT_AS, &rl) != 0)
                    break;
                rsv__index ix;
                rsv__error err;
                err.message[0] = 0;
                const rsv_status st = rsv__index_build(&ix, &err,
                                                       kind == 2 ? RSV_INDEX_OCTREE
                                                                 : RSV_INDEX_GRID,
                                                       n, x, y, z, NULL, 0.002, 0.004, 4);
                rl.rlim_cur = none.rlim_cur;
                setrlimit(RLIMIT_AS, &rl);
                if (st == RSV_OK) {
                    ok++;
                    last_ok = 1;
                    rsv__index_free(&ix);
                } else {
                    nomem++;
                    bad += st != RSV_ERR_NOMEM || !strstr(err.message, "out of memory");
                    if (bad)
                        fprintf(stderr, "kind %d, %ld MiB more: status %d, '%s'\n", kind,
                                extra >> 20, (int)st, err.message);
                }
            }
            bad += !last_ok;
        }
        _exit(bad || nomem == 0 || ok == 0 ? 1 : 0);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    CHECK_MSG(WIFEXITED(status) && WEXITSTATUS(status) == 0,
              "the index out of memory: a build neither succeeded nor said so (status %d)", status);
}
#endif

static void check_rows(void)
{
    const size_t n = 3000;
    const double r = 0.004;
    float *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    rsv__rng g = rsv__rng_for(13, 0, 0);
    /* far 1e4: narrow cells would need over 2^21 cells along x, cubic ones not (the cell
     * stays 2r); far 1e5: cubic ones too (the cells grow to the least side that fits) */
    const double cells_max = (double)(RSV__GRID_AXIS_CELLS - 4);
    struct {
        int fine;
        double far;
        int dense;
        double side_x;
    } cases[] = {{4, 0, 1, 2 * r / 4},
                 {1, 0, 1, 2 * r},
                 {4, 10, 0, 2 * r},
                 {4, 1e4, 0, 2 * r},
                 {4, 1e5, 0, (1e5 + 0.05) / cells_max}};
    for (int c = 0; c < 5; c++) {
        for (size_t i = 0; i < n; i++) { /* a slab, and with `far` a second cluster far off */
            const double off = cases[c].far * (double)(i % 2);
            x[i] = (float)(off + 0.05 * rsv__uniform(&g));
            y[i] = (float)(off + 0.05 * rsv__uniform(&g));
            z[i] = (float)(off + 0.01 * rsv__uniform(&g));
        }
        rsv__index ix;
        rsv__error err;
        CHECK(rsv__index_build(&ix, &err, RSV_INDEX_GRID, n, x, y, z, NULL, r, 2 * r,
                               cases[c].fine) == RSV_OK);
        const double want_x = cases[c].side_x,
                     want_yz = cases[c].fine > 1 && cases[c].dense ? 2 * r : want_x;
        CHECK_MSG((ix.grid.first != NULL) == cases[c].dense &&
                      fabs(ix.grid.side[0] - want_x) <= 1e-6 * want_x &&
                      fabs(ix.grid.side[1] - want_yz) <= 1e-6 * want_yz &&
                      ix.grid.side[2] == ix.grid.side[1] &&
                      ix.grid.dims[0] < RSV__GRID_AXIS_CELLS &&
                      ix.grid.dims[1] < RSV__GRID_AXIS_CELLS,
                  "case %d: dense %d, sides %g %g %g", c, ix.grid.first != NULL, ix.grid.side[0],
                  ix.grid.side[1], ix.grid.side[2]);
        blocks_seen b = {n, 0, 1, malloc(n)};
        int missing = 0, disorder = 0;
        for (int t = 0; t < 500; t++) {
            double q[3];
            const size_t near = (size_t)(rsv__uniform(&g) * (double)n);
            q[0] = ix.x[near] + (rsv__uniform(&g) - 0.5) * 4 * r;
            q[1] = ix.y[near] + (rsv__uniform(&g) - 0.5) * 4 * r;
            q[2] = ix.z[near] + (rsv__uniform(&g) - 0.5) * 4 * r;
            memset(b.in, 0, n);
            b.last_end = 0;
            b.ordered = 1;
            rsv__index_candidates(&ix, q, r, note_block, &b);
            disorder += !b.ordered;
            for (size_t i = 0; i < n; i++)
                missing += rsv__dist2(ix.x[i], ix.y[i], ix.z[i], q) < r * r && !b.in[i];
        }
        CHECK_MSG(missing == 0 && disorder == 0,
                  "case %d: %d neighbours missing, %d queries out of order", c, missing, disorder);
        free(b.in);
        rsv__index_free(&ix);
    }
    free(x);
    free(y);
    free(z);
}

static void check_poisson(double mu)
{
    const int n = 200000;
    double sum = 0, sum2 = 0;
    int negative = 0, fractional = 0;
    for (int i = 0; i < n; i++) {
        rsv__rng r = rsv__rng_for(99, 3, (uint64_t)i);
        double k = rsv__poisson(&r, mu);
        negative += k < 0;
        fractional += k != floor(k);
        sum += k;
        sum2 += k * k;
    }
    double mean = sum / n, var = sum2 / n - mean * mean;
    /* 6 standard errors: the mean's is sqrt(mu/n), the variance's about mu*sqrt(2/n). */
    CHECK_MSG(fabs(mean - mu) < 6 * sqrt(mu / n), "mu=%g: mean %g", mu, mean);
    CHECK_MSG(fabs(var - mu) < 6 * mu * sqrt(2.0 / n) + 6 * sqrt(mu / n), "mu=%g: var %g", mu, var);
    CHECK(negative == 0 && fractional == 0);
}

static void check_geometry(void)
{
    rsv_sim_params p;
    CHECK(rsv_sim_params_init(&p, "film") == RSV_OK);
    double d[3];
    rsv__sim_pixel_direction(&p, (int)p.centre_col, (int)p.centre_row, d);
    double tth = p.two_theta_deg * M_PI / 180; /* the centre pixel lies on the arm */
    CHECK_NEAR(d[0], cos(tth), 1e-12);
    CHECK_NEAR(d[2], sin(tth), 1e-12);
    /* Rotation keeps lengths and maps the specular Q onto +z at omega = theta. */
    double theta = tth / 2, lab[3] = {-sin(theta), 0, cos(theta)}, s[3];
    rsv__sim_to_sample(theta, lab, s);
    CHECK_NEAR(s[0], 0, 1e-15);
    CHECK_NEAR(s[2], 1, 1e-15);
    /* Pilatus gaps: 487 columns, then 7 gap columns; 195 rows, then 17. */
    CHECK(!rsv__sim_in_gap(486, 194) && rsv__sim_in_gap(487, 0) && rsv__sim_in_gap(493, 0));
    CHECK(!rsv__sim_in_gap(494, 0) && rsv__sim_in_gap(0, 195) && !rsv__sim_in_gap(0, 212));
    CHECK(rsv_sim_params_init(&p, "no-such-preset") == RSV_ERR_ARGUMENT);
    char why[256];
    CHECK(rsv_sim_params_init(&p, "film") == RSV_OK);
    p.wavelength_A = -1;
    CHECK(rsv_simulator_create(&p, why, sizeof why) == NULL && strstr(why, "wavelength"));
    CHECK(rsv_sim_params_init(&p, "sparse") == RSV_OK);
    rsv_simulator *sim = rsv_simulator_create(&p, why, sizeof why);
    CHECK(sim && rsv_simulator_frame_samples(sim) == 3 * 8 * 487 * 195);
    rsv_simulator_free(sim);
}

/* Entries of dir other than . and .. */
static int dir_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    for (struct dirent *e; d && (e = readdir(d));)
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    if (d)
        closedir(d);
    return n;
}

static int file_says(const char *path, const char *text)
{
    char buf[32] = "";
    FILE *f = fopen(path, "r");
    int same = f && fgets(buf, sizeof buf, f) && strcmp(buf, text) == 0;
    if (f)
        fclose(f);
    return same;
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

/* Both kinds of temporary file: unnamed (O_TMPFILE; nothing in the directory until the
 * commit) and named (".NAME.rsv-tmp-XXXXXX"). */
/* 1 under tests/no_links.c (test_internal no-links): no O_TMPFILE, no hard links */
static int no_links;

static void check_atomic_file(int named)
{
    char dir[] = "/tmp/rsv-atomic-XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    char target[256], tmp[512], backup[300];
    snprintf(target, sizeof target, "%s/out.h5", dir);
    snprintf(backup, sizeof backup, "%s~", target);
    write_text(target, "previous");
    rsv__error err;
    rsv_status (*create)(rsv__error *, const char *, char *,
                         size_t) = named ? rsv__temp_create_named : rsv__temp_create;
    CHECK(create(&err, target, tmp, sizeof tmp) == RSV_OK);
    if (named || no_links) /* without O_TMPFILE an unnamed temporary falls back to a name */
        CHECK(strncmp(tmp, dir, strlen(dir)) == 0 && strstr(tmp, ".out.h5.rsv-tmp-"));
    else /* the machines this runs on have O_TMPFILE */
        CHECK(strncmp(tmp, "/proc/self/fd/", 14) == 0 && dir_entries(dir) == 1);
    write_text(tmp, "half");
    rsv__temp_discard(tmp); /* a failed write: the old file is untouched, nothing left */
    CHECK(dir_entries(dir) == 1 && file_says(target, "previous"));

    CHECK(create(&err, target, tmp, sizeof tmp) == RSV_OK);
    write_text(tmp, "new");
    CHECK(rsv__temp_commit(&err, tmp, target) == RSV_OK);
    CHECK(file_says(target, "new") && dir_entries(dir) == 1);

    /* with a backup: the previous version is kept, an older backup replaced (without hard
     * links, by renaming the previous version) */
    for (int round = 0; round < 2; round++) {
        CHECK(create(&err, target, tmp, sizeof tmp) == RSV_OK);
        write_text(tmp, round ? "third" : "second");
        CHECK(rsv__temp_commit_with_backup(&err, tmp, target, backup) == RSV_OK);
        CHECK(file_says(target, round ? "third" : "second"));
        CHECK(file_says(backup, round ? "second" : "new") && dir_entries(dir) == 2);
    }
    CHECK(create(&err, dir, tmp, sizeof tmp) == RSV_ERR_IO); /* a directory */
    char missing[300];
    snprintf(missing, sizeof missing, "%s/no/such/dir/x.h5", dir);
    CHECK(create(&err, missing, tmp, sizeof tmp) == RSV_ERR_IO);
    CHECK(strstr(err.message, "no/such/dir") != NULL);
    unlink(target);
    unlink(backup);
    CHECK(rmdir(dir) == 0);
}

/* Named temporaries: a dead process's leftover is removed by the next write of the same
 * target, a live one's is not; rsv_discard_temporaries() removes the writes in progress. */
static void check_stale_temporaries(void)
{
    char dir[] = "/tmp/rsv-stale-XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    pid_t child = fork();
    if (child == 0)
        _exit(0);
    waitpid(child, NULL, 0); /* its pid is now free: a dead writer */
    char dead[512], alive[512], target[300], tmp[600];
    snprintf(target, sizeof target, "%s/sim.h5", dir);
    snprintf(dead, sizeof dead, "%s/.sim.h5.rsv-tmp-%ld-abcdef", dir, (long)child);
    snprintf(alive, sizeof alive, "%s/.sim.h5.rsv-tmp-%ld-abcdef", dir, (long)getppid());
    write_text(dead, "partial");
    write_text(alive, "in progress elsewhere");
    struct timeval old[2] = {{time(NULL) - 120, 0}, {time(NULL) - 120, 0}};
    CHECK(utimes(dead, old) == 0 && utimes(alive, old) == 0); /* untouched for 2 minutes */
    rsv__error err;
    CHECK(rsv__temp_create_named(&err, target, tmp, sizeof tmp) == RSV_OK);
    struct stat st;
    CHECK(stat(dead, &st) != 0 && stat(alive, &st) == 0 && stat(tmp, &st) == 0);
    rsv_discard_temporaries();
    CHECK(stat(tmp, &st) != 0 && stat(alive, &st) == 0);
    rsv__temp_discard(tmp);
    unlink(alive);
    CHECK(rmdir(dir) == 0);
}

/* The candidate loop's AVX-512 variant against the portable one: at points near samples, on
 * samples (distance 0), between layers, with the grid and the octree, IDW powers 1 and 2 and
 * kriging (whose neighbours are gathered through the same pre-filter), the same value bit
 * for bit, the same neighbours and candidates. */
static void check_simd_idw(void)
{
    if (rsv__simd_best() != RSV__SIMD_AVX512) {
        printf("test_internal: this CPU has no AVX-512F (or RSV_NO_AVX512 is set): the AVX-512 "
               "candidate loop is not compared here\n");
        return;
    }
    rsv_dataset *ds = film_data(4, 5, 1);
    for (int variant = 0; variant < 4; variant++) {
        rsv_field_params fp;
        rsv_field_params_init(&fp);
        fp.radius = variant == 2 ? 0.011 : 0.0072;
        fp.power = variant == 1 ? 2 : 1;
        fp.index = variant == 2 ? RSV_INDEX_OCTREE : RSV_INDEX_GRID;
        if (variant == 3)
            fp.method = RSV_INTERP_KRIGING;
        rsv_field *f = rsv_field_create();
        CHECK(rsv_field_build(f, ds, &fp) == RSV_OK);
        const rsv__index *ix = &f->ix;
        rsv__interp in = f->in;
        rsv__scratch s0 = {0}, s1 = {0};
        rsv__rng rng = rsv__rng_for(11, (uint64_t)variant, 0);
        int differ = 0, lit = 0;
        const int points = variant == 3 ? 1500 : 4000;
        for (int k = 0; k < points; k++) {
            const size_t i = (size_t)(rsv__uniform(&rng) * (double)ix->n) % ix->n;
            const double jitter = k % 4 == 0 ? 0 : fp.radius * (k % 4);
            double q[3] = {ix->x[i], ix->y[i], ix->z[i]};
            for (int a = 0; a < 3; a++)
                q[a] += jitter * (rsv__uniform(&rng) - 0.5);
            uint32_t n0 = 0, n1 = 0;
            int fb0 = 0, fb1 = 0;
            in.simd = RSV__SIMD_NONE;
            const double v0 = rsv__estimate(&in, &s0, q, &n0, &fb0);
            in.simd = RSV__SIMD_AVX512;
            const double v1 = rsv__estimate(&in, &s1, q, &n1, &fb1);
            differ += memcmp(&v0, &v1, sizeof v0) != 0 || n0 != n1 || fb0 != fb1;
            lit += n0 > 1;
        }
        CHECK_MSG(differ == 0, "variant %d: %d of %d estimates differ between the loops", variant,
                  differ, points);
        CHECK_MSG(s0.tested == s1.tested && s0.within == s1.within,
                  "variant %d: candidates %llu / %llu, within r %llu / %llu", variant,
                  (unsigned long long)s0.tested, (unsigned long long)s1.tested,
                  (unsigned long long)s0.within, (unsigned long long)s1.within);
        CHECK_MSG(lit > points / 2, "variant %d: only %d points with several neighbours", variant,
                  lit);
        rsv__scratch_free(&s0);
        rsv__scratch_free(&s1);
        rsv_field_free(f);
    }
    rsv_dataset_free(ds);
}

/* Axis tick labels: the step's decimals, more where a GRID_BASE puts ticks off its multiples
 * (they were rounded to the step's decimals: 2.75 read "2.8"). */
static void check_tick_labels(void)
{
    static const struct {
        double v, step;
        const char *want;
    } cases[] = {
        {2.8, 0.1, "2.8"},
        {2.75, 0.1, "2.75"},
        {0.15, 0.1, "0.15"},
        {-0.7, 0.1, "-0.7"},
        {3, 0.5, "3.0"},
        {2, 1, "2"},
        {1.5, 1, "1.5"},
        {0.004, 0.002, "0.004"},
        {0.1 + 0.2, 0.1, "0.3"},
        {2.85, 0.1, "2.85"},
        {-0.125, 0.05, "-0.125"},
        {12, 5, "12"},
        {0.0036, 0.0012, "0.0036"},
        {5, 0, "5"},
        {0.25, -1, "0.25"},
        {-1.4e-16, 0.1, "0.0"},
        {12345.6, 1000, "12345.6"},
        {99999.99975, 5e-6, "99999.999750"},
        {-0.93 + 0.93, 0.1, "0.0"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        char buf[32];
        rsv__format_tick(cases[i].v, cases[i].step, buf, sizeof buf);
        CHECK_MSG(strcmp(buf, cases[i].want) == 0, "tick %.17g step %g: '%s', expected '%s'",
                  cases[i].v, cases[i].step, buf, cases[i].want);
    }
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "no-links") == 0) {
        /* under the shim: only what it changes (and check that it is in place) */
        no_links = 1;
        CHECK_MSG(link("/nonexistent-a", "/nonexistent-b") != 0 && errno == EPERM,
                  "no-links: run with LD_PRELOAD=no_links.so");
        check_atomic_file(0);
        check_atomic_file(1);
        check_stale_temporaries();
        return check_report("test_internal no-links");
    }
    check_knn(1, 0.1, 0);
    check_knn(50, 0.05, 0);
    check_knn(3000, 0.05, 0);
    check_knn(3000, 0.5, 1);   /* coarse cells, flat clustered data */
    check_knn(3000, 0.002, 1); /* fine cells: long ring searches */
    check_box();
    check_cell_sort();
    check_grid_order();
    check_index_nomem();
    check_rows();
    check_poisson(0.3);
    check_poisson(4.5);
    check_poisson(12);
    check_poisson(250);
    check_poisson(1e5);
    check_geometry();
    check_atomic_file(0);
    check_atomic_file(1);
    check_stale_temporaries();
    check_simd_idw();
    check_tick_labels();
    return check_report("test_internal");
}
