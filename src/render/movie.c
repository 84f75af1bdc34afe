/* movie.c — H.264 MP4 through an ffmpeg child process reading raw RGB frames on a pipe. */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "../io/atomic_file.h"
#include "rsv.h"

struct rsv_movie {
    FILE *pipe;
    char tmp[4200], path[4096];
    int width, height;
    uint8_t *rgb;
};

int rsv_movie_ffmpeg_available(void)
{
    const char *path = getenv("PATH");
    if (!path)
        return 0;
    char buf[4096];
    for (const char *p = path; *p;) {
        const char *colon = strchr(p, ':');
        size_t len = colon ? (size_t)(colon - p) : strlen(p);
        snprintf(buf, sizeof buf, "%.*s/ffmpeg", (int)len, p);
        if (len && access(buf, X_OK) == 0)
            return 1;
        p += len + (colon != NULL);
    }
    return 0;
}

rsv_movie *rsv_movie_open(const char *path, int width, int height, double fps, char *error,
                          size_t size)
{
    rsv__error err = {""};
    if (!rsv_movie_ffmpeg_available()) {
        snprintf(error, size, "ffmpeg not found on the PATH (Debian: apt-get install ffmpeg)");
        return NULL;
    }
    if (!(fps > 0 && fps <= 240)) {
        snprintf(error, size, "frame rate %g: must be in (0, 240]", fps);
        return NULL;
    }
    rsv_movie *m = calloc(1, sizeof *m);
    if (!m || strlen(path) >= sizeof m->path) {
        snprintf(error, size, "%s: out of memory or path too long", path);
        free(m);
        return NULL;
    }
    if (rsv__temp_create(&err, path, m->tmp, sizeof m->tmp) != RSV_OK) {
        snprintf(error, size, "%s", err.message);
        free(m);
        return NULL;
    }
    strcpy(m->path, path);
    m->width = width;
    m->height = height;
    m->rgb = malloc((size_t)width * (size_t)height * 3);
    char cmd[9000];
    /* yuv420p needs even sides: pad odd ones by a pixel. The file name is quoted. */
    snprintf(cmd, sizeof cmd,
             "ffmpeg -nostdin -y -loglevel error -f rawvideo -pix_fmt rgb24 -s %dx%d -r %g -i - "
             "-vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -pix_fmt yuv420p -crf 18 "
             "-movflags +faststart -f mp4 '%s'",
             width, height, fps, m->tmp);
    if (strchr(m->tmp, '\'') || !m->rgb || !(m->pipe = popen(cmd, "w"))) {
        snprintf(error, size, "%s: cannot start ffmpeg%s", path,
                 strchr(m->tmp, '\'') ? " (the path contains a quote)" : "");
        rsv__temp_discard(m->tmp);
        free(m->rgb);
        free(m);
        return NULL;
    }
    return m;
}

rsv_status rsv_movie_add(rsv_movie *m, const uint8_t *rgba)
{
    const size_t n = (size_t)m->width * (size_t)m->height;
    for (size_t p = 0; p < n; p++)
        memcpy(m->rgb + 3 * p, rgba + 4 * p, 3);
    void (*old)(int) = signal(SIGPIPE, SIG_IGN); /* a dead ffmpeg is an error, not a kill */
    size_t wrote = fwrite(m->rgb, 3, n, m->pipe);
    signal(SIGPIPE, old);
    return wrote == n ? RSV_OK : RSV_ERR_IO;
}

rsv_status rsv_movie_finish(rsv_movie *m, int commit, char *error, size_t size)
{
    if (!m)
        return RSV_OK;
    void (*old)(int) = signal(SIGPIPE, SIG_IGN);
    int status = pclose(m->pipe);
    signal(SIGPIPE, old);
    rsv_status st = RSV_OK;
    if (!commit) {
        rsv__temp_discard(m->tmp);
    } else if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        snprintf(error, size, "%s: ffmpeg failed (exit status %d)", m->path,
                 WIFEXITED(status) ? WEXITSTATUS(status) : -1);
        rsv__temp_discard(m->tmp);
        st = RSV_ERR_IO;
    } else {
        rsv__error err = {""};
        st = rsv__temp_commit(&err, m->tmp, m->path);
        if (st != RSV_OK)
            snprintf(error, size, "%s", err.message);
    }
    free(m->rgb);
    free(m);
    return st;
}
