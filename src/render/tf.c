/* tf.c — transfer functions: color.txt in both forms, named colormaps, evaluation. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../io/atomic_file.h"
#include "../io/settings.h"
#include "../ray/composite.h"
#include "colormap.h"
#include "rsv.h"
#include "tf.h"

#define RAMP_START 0.15
#define COLORMAP_POINTS 65

rsv_tf *rsv_tf_create(void)
{
    rsv_tf *tf = calloc(1, sizeof *tf);
    if (tf)
        rsv_tf_set_colormap(tf, "viridis");
    return tf;
}

void rsv_tf_free(rsv_tf *tf) { free(tf); }

const char *rsv_tf_error(const rsv_tf *tf) { return tf ? tf->err.message : "no transfer function"; }

static rsv_status validate(rsv__error *err, const char *where, int n, const double *x,
                           const double (*rgba)[4])
{
    RSV__FAIL_IF(n < 1 || n > RSV_TF_MAX_POINTS, err, RSV_ERR_ARGUMENT,
                 "%s: %d control points (1 to %d)", where, n, RSV_TF_MAX_POINTS);
    for (int k = 0; k < n; k++) {
        RSV__FAIL_IF(!(x[k] >= 0 && x[k] <= 1), err, RSV_ERR_ARGUMENT,
                     "%s: point %d: x = %g is outside [0, 1]", where, k + 1, x[k]);
        RSV__FAIL_IF(k > 0 && !(x[k] > x[k - 1]), err, RSV_ERR_ARGUMENT,
                     "%s: point %d: x = %g is not greater than the previous %g", where, k + 1, x[k],
                     x[k - 1]);
        for (int c = 0; c < 4; c++)
            RSV__FAIL_IF(!(rgba[k][c] >= 0 && rgba[k][c] <= 1), err, RSV_ERR_ARGUMENT,
                         "%s: point %d: channel %d = %g is outside [0, 1]", where, k + 1, c + 1,
                         rgba[k][c]);
    }
    return RSV_OK;
}

rsv_status rsv_tf_set_points(rsv_tf *tf, int n, const double *x, const double (*rgba)[4])
{
    rsv__error_clear(&tf->err);
    RSV__TRY(validate(&tf->err, "transfer function", n, x, rgba));
    tf->n = n;
    memcpy(tf->x, x, (size_t)n * sizeof *x);
    memcpy(tf->rgba, rgba, (size_t)n * sizeof *rgba);
    return RSV_OK;
}

rsv_status rsv_tf_set_colormap_range(rsv_tf *tf, const char *name, double s_low, double s_high,
                                     double steps)
{
    rsv__error_clear(&tf->err);
    const unsigned char(*table)[3] = rsv__colormap_find(name);
    RSV__FAIL_IF(!table, &tf->err, RSV_ERR_ARGUMENT, "unknown colormap '%s' (choose %s)",
                 name ? name : "", rsv_colormap_names());
    RSV__FAIL_IF(!(s_low >= 0 && s_low < s_high && s_high <= 1), &tf->err, RSV_ERR_ARGUMENT,
                 "colormap range [%g, %g]: needs 0 <= low < high <= 1", s_low, s_high);
    RSV__FAIL_IF(!(steps >= 1 && steps <= 1e6), &tf->err, RSV_ERR_ARGUMENT,
                 "colormap depth %g steps: needs 1 to 1e6", steps);
    double x[COLORMAP_POINTS + 2], rgba[COLORMAP_POINTS + 2][4];
    int n = 0;
    if (s_low > 0) { /* the first colour, transparent, below the range */
        x[n] = 0;
        rsv__colormap_at(table, 0, rgba[n]);
        rgba[n++][3] = 0;
    }
    for (int k = 0; k < COLORMAP_POINTS; k++, n++) {
        const double u = (double)k / (COLORMAP_POINTS - 1);
        x[n] = k == COLORMAP_POINTS - 1 ? s_high : s_low + u * (s_high - s_low);
        rsv__colormap_at(table, u, rgba[n]);
        rgba[n][3] = 1 - pow(1 - sqrt(u), 1 / steps);
    }
    if (s_high < 1) { /* the last colour above it */
        x[n] = 1;
        memcpy(rgba[n], rgba[n - 1], sizeof rgba[n]);
        n++;
    }
    return rsv_tf_set_points(tf, n, x, (const double(*)[4])rgba);
}

rsv_status rsv_tf_set_colormap(rsv_tf *tf, const char *name)
{
    rsv__error_clear(&tf->err);
    const unsigned char(*table)[3] = rsv__colormap_find(name);
    RSV__FAIL_IF(!table, &tf->err, RSV_ERR_ARGUMENT, "unknown colormap '%s' (choose %s)",
                 name ? name : "", rsv_colormap_names());
    double x[COLORMAP_POINTS], rgba[COLORMAP_POINTS][4];
    for (int k = 0; k < COLORMAP_POINTS; k++) {
        x[k] = (double)k / (COLORMAP_POINTS - 1);
        rsv__colormap_at(table, x[k], rgba[k]);
        double ramp = x[k] > RAMP_START ? (x[k] - RAMP_START) / (1 - RAMP_START) : 0;
        rgba[k][3] = ramp * ramp;
    }
    return rsv_tf_set_points(tf, COLORMAP_POINTS, x, (const double(*)[4])rgba);
}

double rsv_normalised_intensity(double v, double i_max)
{
    return rsv__normalised(v, i_max > 1 ? 1 / log(i_max) : 0);
}

void rsv_tf_eval(const rsv_tf *tf, double s, double rgba[4])
{
    rsv__tf_eval(tf->x, (const double(*)[4])tf->rgba, tf->n, s, rgba);
}

int rsv_tf_count(const rsv_tf *tf) { return tf->n; }

void rsv_tf_point(const rsv_tf *tf, int k, double *x, double rgba[4])
{
    if (k < 0 || k >= tf->n)
        return;
    *x = tf->x[k];
    memcpy(rgba, tf->rgba[k], 4 * sizeof *rgba);
}

double rsv__tf_max_alpha(const struct rsv_tf *tf, double s0, double s1)
{
    double v[4];
    rsv_tf_eval(tf, s0, v);
    double best = v[3];
    rsv_tf_eval(tf, s1, v);
    best = v[3] > best ? v[3] : best;
    for (int k = 0; k < tf->n; k++)
        if (tf->x[k] > s0 && tf->x[k] < s1 && tf->rgba[k][3] > best)
            best = tf->rgba[k][3];
    return best;
}

rsv_status rsv_tf_load(rsv_tf *tf, const char *path, int color_bands)
{
    rsv__error_clear(&tf->err);
    FILE *f = fopen(path, "r");
    RSV__FAIL_IF(!f, &tf->err, RSV_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    rsv_status st = rsv__tf_read_stream(tf, f, path, color_bands);
    fclose(f);
    return st;
}

rsv_status rsv_tf_parse(rsv_tf *tf, const char *text, size_t length, const char *name,
                        int color_bands)
{
    rsv__error_clear(&tf->err);
    if (!name)
        name = "color.txt";
    RSV__FAIL_IF(length == 0, &tf->err, RSV_ERR_FORMAT, "%s: no colour lines", name);
    FILE *f = fmemopen((void *)text, length, "r");
    RSV__FAIL_IF(!f, &tf->err, RSV_ERR_NOMEM, "%s: cannot read the text: %s", name,
                 strerror(errno));
    rsv_status st = rsv__tf_read_stream(tf, f, name, color_bands);
    fclose(f);
    return st;
}

rsv_status rsv__tf_read_stream(rsv_tf *tf, FILE *f, const char *path, int color_bands)
{
    rsv__error_clear(&tf->err);
    double *px = malloc((RSV_TF_MAX_POINTS + 1) * sizeof *px);
    double(*prgba)[4] = malloc((RSV_TF_MAX_POINTS + 1) * sizeof *prgba);
    char line[1024];
    int n = 0, form = 0; /* 5: x r g b a; 4: legacy r g b a */
    size_t line_no = 0;
    rsv_status st = (px && prgba) ? RSV_OK : rsv__fail(&tf->err, RSV_ERR_NOMEM, "out of memory");
    while (st == RSV_OK && fgets(line, sizeof line, f)) {
        line_no++;
        if (!strchr(line, '\n') && !feof(f)) {
            st = rsv__fail(&tf->err, RSV_ERR_FORMAT, "%s: line %zu: longer than %zu characters",
                           path, line_no, sizeof line - 2);
            break;
        }
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        double v[6];
        int count = 0;
        char *p = line, *end;
        while (count < 6) {
            while (isspace((unsigned char)*p) || *p == ',')
                p++;
            if (!*p)
                break;
            v[count] = strtod(p, &end);
            if (end == p || !isfinite(v[count])) {
                st = rsv__fail(&tf->err, RSV_ERR_FORMAT, "%s: line %zu: not a number near '%.16s'",
                               path, line_no, p);
                break;
            }
            count++;
            p = end;
        }
        if (st != RSV_OK)
            break;
        if (count == 0)
            continue;
        if (count != 4 && count != 5) {
            st = count > 5 ? rsv__fail(&tf->err, RSV_ERR_FORMAT,
                                       "%s: line %zu: expected 'x r g b a' or 'r g b a', found "
                                       "more than 5 numbers",
                                       path, line_no)
                           : rsv__fail(&tf->err, RSV_ERR_FORMAT,
                                       "%s: line %zu: expected 'x r g b a' or 'r g b a', found "
                                       "%d numbers",
                                       path, line_no, count);
            break;
        }
        if (form == 0)
            form = count;
        if (count != form) {
            st = rsv__fail(&tf->err, RSV_ERR_FORMAT,
                           "%s: line %zu: %d numbers, but earlier lines have %d (do not mix the "
                           "'x r g b a' and 'r g b a' forms)",
                           path, line_no, count, form);
            break;
        }
        if (n == RSV_TF_MAX_POINTS) {
            st = rsv__fail(&tf->err, RSV_ERR_FORMAT, "%s: more than %d control points", path,
                           RSV_TF_MAX_POINTS);
            break;
        }
        const double *c = count == 5 ? v + 1 : v;
        for (int k = 0; k < 4 && st == RSV_OK; k++)
            if (!(c[k] >= 0 && c[k] <= 255))
                st = rsv__fail(&tf->err, RSV_ERR_FORMAT,
                               "%s: line %zu: channel %c = %g is outside 0-255", path, line_no,
                               "rgba"[k], c[k]);
        if (st != RSV_OK)
            break;
        px[n] = count == 5 ? v[0] : 0;
        for (int k = 0; k < 4; k++)
            prgba[n][k] = c[k] / 255.0;
        if (count == 5 && n > 0 && !(px[n] > px[n - 1])) {
            st = rsv__fail(&tf->err, RSV_ERR_FORMAT,
                           "%s: line %zu: x = %g is not greater than the previous %g (x must "
                           "increase strictly)",
                           path, line_no, px[n], px[n - 1]);
            break;
        }
        if (count == 5 && !(px[n] >= 0 && px[n] <= 1)) {
            st = rsv__fail(&tf->err, RSV_ERR_FORMAT, "%s: line %zu: x = %g is outside [0, 1]", path,
                           line_no, px[n]);
            break;
        }
        n++;
    }
    if (st == RSV_OK && n == 0)
        st = rsv__fail(&tf->err, RSV_ERR_FORMAT, "%s: no colour lines", path);
    if (st == RSV_OK && form == 4) {
        if (color_bands > 0 && n != color_bands)
            st = rsv__fail(&tf->err, RSV_ERR_FORMAT, "%s: %d colour lines, but COLOR_BANDS is %d",
                           path, n, color_bands);
        for (int k = 0; k < n; k++)
            px[k] = n > 1 ? (double)k / (n - 1) : 0;
    }
    if (st == RSV_OK) {
        tf->n = n;
        memcpy(tf->x, px, (size_t)n * sizeof *px);
        memcpy(tf->rgba, prgba, (size_t)n * sizeof *prgba);
    }
    free(px);
    free(prgba);
    return st;
}

rsv_status rsv_tf_save(rsv_tf *tf, const char *path)
{
    rsv__error_clear(&tf->err);
    char tmp[4200], backup[4200];
    FILE *out;
    RSV__TRY(rsv__temp_open(&tf->err, path, tmp, sizeof tmp, "w", &out));
    fprintf(out, "# RSV transfer function: x r g b a (channels 0-255)\n");
    for (int k = 0; k < tf->n; k++)
        fprintf(out, "%.6f %.3f %.3f %.3f %.3f\n", tf->x[k], 255 * tf->rgba[k][0],
                255 * tf->rgba[k][1], 255 * tf->rgba[k][2], 255 * tf->rgba[k][3]);
    /* never lose the previous version: it stays as path~ */
    snprintf(backup, sizeof backup, "%s~", path);
    return rsv__temp_close(&tf->err, out, RSV_OK, tmp, path, backup);
}

rsv_status rsv_tf_set_colormap_counts(rsv_tf *tf, const char *name, double low, double high,
                                      double steps, double i_max)
{
    rsv__error_clear(&tf->err);
    const double s_low = rsv_normalised_intensity(low, i_max);
    const double s_high = high >= i_max ? 1
                                        : rsv_normalised_intensity(high, i_max); /* not 1-1e-16 */
    RSV__FAIL_IF(!(s_low < s_high), &tf->err, RSV_ERR_EMPTY,
                 "%g,%g: on the log scale of conventions §4 (I_max %g) the range is empty", low,
                 high, i_max);
    return rsv_tf_set_colormap_range(tf, name, s_low, s_high, steps);
}
