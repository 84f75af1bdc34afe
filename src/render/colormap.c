/* colormap.c — lookups in the named colormaps. */
#include <string.h>

#include "colormap.h"
#include "rsv.h"

const unsigned char (*rsv__colormap_find(const char *name))[3]
{
    for (const rsv__colormap_entry *e = rsv__colormaps; name && e->name; e++)
        if (strcmp(e->name, name) == 0)
            return e->table;
    return NULL;
}

void rsv__colormap_at(const unsigned char (*table)[3], double s, double rgb[3])
{
    s = s < 0 ? 0 : s > 1 ? 1 : s;
    double x = s * 255;
    int i = (int)x;
    if (i > 254)
        i = 254;
    double f = x - i;
    for (int c = 0; c < 3; c++)
        rgb[c] = ((1 - f) * table[i][c] + f * table[i + 1][c]) / 255.0;
}

const char *rsv_colormap_names(void) { return "viridis, magma, inferno, plasma, cividis, gray"; }
