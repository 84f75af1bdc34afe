/* png_compare — PSNR and largest channel difference of two PNGs of the same size (RGB;
 * alpha ignored), for bench/gpu-check.sh. Usage: png_compare A.png B.png [MIN_DB]; exits 1
 * when the PSNR is below MIN_DB (or the images cannot be compared), 0 otherwise. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static unsigned char *load(const char *path, png_image *img)
{
    memset(img, 0, sizeof *img);
    img->version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(img, path)) {
        fprintf(stderr, "png_compare: %s: %s\n", path, img->message);
        return NULL;
    }
    img->format = PNG_FORMAT_RGB;
    unsigned char *px = malloc(PNG_IMAGE_SIZE(*img));
    if (!px || !png_image_finish_read(img, NULL, px, 0, NULL)) {
        fprintf(stderr, "png_compare: %s: %s\n", path, px ? img->message : "out of memory");
        free(px);
        png_image_free(img);
        return NULL;
    }
    return px;
}

int main(int argc, char **argv)
{
    if (argc < 3 || argc > 4) {
        fprintf(stderr, "usage: png_compare A.png B.png [MIN_DB]\n");
        return 2;
    }
    png_image a, b;
    unsigned char *pa = load(argv[1], &a), *pb = pa ? load(argv[2], &b) : NULL;
    if (!pa || !pb)
        return 1;
    if (a.width != b.width || a.height != b.height) {
        fprintf(stderr, "png_compare: %ux%u vs %ux%u\n", a.width, a.height, b.width, b.height);
        return 1;
    }
    const size_t n = (size_t)a.width * a.height * 3;
    double se = 0;
    int worst = 0;
    size_t differ = 0;
    for (size_t i = 0; i < n; i++) {
        const int d = abs((int)pa[i] - (int)pb[i]);
        se += (double)d * d;
        worst = d > worst ? d : worst;
        differ += d != 0;
    }
    const double db = se == 0 ? INFINITY : 10 * log10(255.0 * 255.0 / (se / (double)n));
    printf("PSNR %.1f dB, max difference %d, %.4f%% of channels differ\n", db, worst,
           100.0 * (double)differ / (double)n);
    free(pa);
    free(pb);
    return argc == 4 && !(db >= atof(argv[3])) ? 1 : 0;
}
