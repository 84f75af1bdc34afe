/* camera_path.c — batch.txt camera keys (conventions §7), orbits, and a render's camera from
 * what was given (rsv_camera_resolve). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../ray/camera.h"
#include "rsv.h"

static int read_numbers(const char *line, double *v, int max)
{
    int n = 0;
    const char *p = line;
    char *end;
    for (;;) {
        while (isspace((unsigned char)*p) || *p == ',')
            p++;
        if (!*p)
            return n;
        if (n == max)
            return -1;
        v[n] = strtod(p, &end);
        if (end == p || !isfinite(v[n]))
            return -2;
        n++;
        p = end;
    }
}

rsv_status rsv_camera_path_load(const char *path, rsv_camera_key **out, size_t *count, char *error,
                                size_t size)
{
#define FAIL(st, ...)                                                                              \
    do {                                                                                           \
        if (error && size)                                                                         \
            snprintf(error, size, __VA_ARGS__);                                                    \
        free(keys);                                                                                \
        fclose(f);                                                                                 \
        return st;                                                                                 \
    } while (0)
    FILE *f = fopen(path, "r");
    if (!f) {
        if (error && size)
            snprintf(error, size, "%s: cannot open: %s", path, strerror(errno));
        return RSV_ERR_IO;
    }
    rsv_camera_key *keys = NULL;
    size_t n = 0, cap = 0, line_no = 0;
    int want_key = 1;
    char line[1024];
    while (fgets(line, sizeof line, f)) {
        line_no++;
        char *hash = strchr(line, '#');
        if (hash)
            *hash = '\0';
        double v[7];
        int got = read_numbers(line, v, 7);
        if (got == 0)
            continue;
        if (got == -2)
            FAIL(RSV_ERR_FORMAT, "%s: line %zu: not a number", path, line_no);
        if (want_key) {
            if (got != 6)
                FAIL(RSV_ERR_FORMAT, "%s: line %zu: expected a camera key 'xe ye ze xf yf zf'",
                     path, line_no);
            if (v[3] == 0 && v[4] == 0 && v[5] == 0)
                FAIL(RSV_ERR_FORMAT, "%s: line %zu: the forward vector is zero", path, line_no);
            if (n == cap) {
                cap = cap ? 2 * cap : 16;
                rsv_camera_key *p = realloc(keys, cap * sizeof *p);
                if (!p)
                    FAIL(RSV_ERR_NOMEM, "%s: out of memory", path);
                keys = p;
            }
            memcpy(keys[n].eye, v, 3 * sizeof *v);
            memcpy(keys[n].forward, v + 3, 3 * sizeof *v);
            rsv__normalize(keys[n].forward);
            keys[n].frames_to_next = 0;
            n++;
        } else {
            if (got != 1 || v[0] != floor(v[0]) || v[0] < 0 || v[0] > 1e6)
                FAIL(RSV_ERR_FORMAT,
                     "%s: line %zu: expected the frame count to the next key (0 to 1000000)", path,
                     line_no);
            keys[n - 1].frames_to_next = (int)v[0];
        }
        want_key = !want_key;
    }
    if (n == 0)
        FAIL(RSV_ERR_FORMAT, "%s: no camera keys", path);
    if (!want_key) /* ended after a key: it is the last one */
        keys[n - 1].frames_to_next = 0;
    else if (keys[n - 1].frames_to_next != 0)
        FAIL(RSV_ERR_FORMAT, "%s: line %zu: %d frames after the last key, but no key follows", path,
             line_no, keys[n - 1].frames_to_next);
    fclose(f);
    *out = keys;
    *count = n;
    return RSV_OK;
#undef FAIL
}

size_t rsv_camera_path_frames(const rsv_camera_key *keys, size_t count)
{
    size_t total = 1;
    for (size_t k = 0; k + 1 < count; k++)
        total += (size_t)keys[k].frames_to_next;
    return total;
}

/* Turns unit vector a towards b by fraction t of the angle between them. */
static void slerp(const double a[3], const double b[3], double t, double out[3])
{
    double c = rsv__dot(a, b);
    c = c > 1 ? 1 : c < -1 ? -1 : c;
    const double angle = acos(c);
    if (angle < 1e-9) { /* parallel keys: no turn */
        memcpy(out, a, 3 * sizeof *a);
        return;
    }
    double axis_b[3];          /* b's part orthogonal to a */
    if (M_PI - angle < 1e-9) { /* opposite: turn about the camera's up vector */
        rsv__camera cam;
        const double zero[3] = {0, 0, 0};
        rsv__camera_init(&cam, zero, a, 30, 1, 1);
        memcpy(axis_b, cam.r, sizeof axis_b);
    } else {
        for (int i = 0; i < 3; i++)
            axis_b[i] = b[i] - c * a[i];
        rsv__normalize(axis_b);
    }
    const double th = t * angle;
    for (int i = 0; i < 3; i++)
        out[i] = cos(th) * a[i] + sin(th) * axis_b[i];
    rsv__normalize(out);
}

void rsv_camera_path_at(const rsv_camera_key *keys, size_t count, size_t frame, double eye[3],
                        double forward[3])
{
    size_t k = 0;
    while (k + 1 < count && frame >= (size_t)keys[k].frames_to_next) {
        frame -= (size_t)keys[k].frames_to_next;
        k++;
    }
    if (k + 1 >= count) { /* the last key */
        memcpy(eye, keys[count - 1].eye, 3 * sizeof *eye);
        memcpy(forward, keys[count - 1].forward, 3 * sizeof *forward);
        return;
    }
    const double t = (double)frame / keys[k].frames_to_next;
    for (int a = 0; a < 3; a++)
        eye[a] = (1 - t) * keys[k].eye[a] + t * keys[k + 1].eye[a];
    slerp(keys[k].forward, keys[k + 1].forward, t, forward);
}

void rsv_camera_orbit(const double centre[3], const double eye0[3], int frames, int frame,
                      double eye[3], double forward[3])
{
    const double angle = 2 * M_PI * frame / (frames > 0 ? frames : 1);
    const double dx = eye0[0] - centre[0], dy = eye0[1] - centre[1];
    eye[0] = centre[0] + cos(angle) * dx - sin(angle) * dy;
    eye[1] = centre[1] + sin(angle) * dx + cos(angle) * dy;
    eye[2] = eye0[2];
    for (int a = 0; a < 3; a++)
        forward[a] = centre[a] - eye[a];
}

void rsv_camera_orbit_about(const double centre[3], const double axis[3], const double eye0[3],
                            int frames, int frame, double eye[3], double forward[3])
{
    double k[3] = {axis[0], axis[1], axis[2]};
    const double n = sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    if (!(n > 0) || !isfinite(n)) {
        k[0] = k[1] = 0;
        k[2] = 1;
    } else {
        for (int a = 0; a < 3; a++)
            k[a] /= n;
    }
    const double angle = 2 * M_PI * frame / (frames > 0 ? frames : 1), c = cos(angle),
                 s = sin(angle);
    const double v[3] = {eye0[0] - centre[0], eye0[1] - centre[1], eye0[2] - centre[2]};
    const double kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
    const double kxv[3] = {k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2],
                           k[0] * v[1] - k[1] * v[0]};
    for (int a = 0; a < 3; a++) { /* Rodrigues' rotation */
        eye[a] = centre[a] + v[a] * c + kxv[a] * s + k[a] * kv * (1 - c);
        forward[a] = centre[a] - eye[a];
    }
}

static int finite3(const double *v)
{
    return !v || (isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]));
}

rsv_status rsv_camera_resolve(const double lo[3], const double hi[3], double fov_deg, int width,
                              int height, const double *eye, const double *forward,
                              const double *look_at, double eye_out[3], double forward_out[3],
                              char *error, size_t size)
{
    const char *bad = forward && look_at ? "give a forward vector or a look-at point, not both"
                      : !finite3(eye) || !finite3(forward) || !finite3(look_at)
                          ? "the eye, forward and look-at vectors must be finite"
                      : !(fov_deg > 0 && fov_deg < 180)
                          ? "the field of view must be in (0, 180) degrees"
                          : NULL;
    if (bad) {
        if (error && size)
            snprintf(error, size, "%s", bad);
        return RSV_ERR_ARGUMENT;
    }
    double e[3], f[3];
    rsv_default_camera(lo, hi, fov_deg, width, height, e, f);
    if (eye)
        memcpy(e, eye, sizeof e);
    for (int a = 0; a < 3; a++)
        f[a] = forward ? forward[a] : (look_at ? look_at[a] : 0.5 * (lo[a] + hi[a])) - e[a];
    if (f[0] == 0 && f[1] == 0 && f[2] == 0) {
        const double *at = look_at ? look_at : e;
        if (error && size && forward)
            snprintf(error, size, "the forward vector is zero: the camera looks nowhere");
        else if (error && size)
            snprintf(error, size, "%s %g,%g,%g is the eye itself: the camera looks nowhere",
                     look_at ? "the look-at point" : "the data's centre", at[0], at[1], at[2]);
        return RSV_ERR_ARGUMENT;
    }
    memcpy(eye_out, e, sizeof e);
    memcpy(forward_out, f, sizeof f);
    return RSV_OK;
}
