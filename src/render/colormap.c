/* colormap.c — lookups in the named colormaps, and their names: every list of names (the
 * public accessors, error messages, the CLI's help, the viewer's menu through /api/info) comes
 * from the one table of colormap_tables.c. */
#include <pthread.h>
#include <stdio.h>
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

int rsv_colormap_count(void)
{
    int n = 0;
    while (rsv__colormaps[n].name)
        n++;
    return n;
}

const char *rsv_colormap_name(int index)
{
    return index >= 0 && index < rsv_colormap_count() ? rsv__colormaps[index].name : NULL;
}

/* The names joined by ", ", made once (the table is constant). */
static char names_joined[256];
static pthread_once_t names_once = PTHREAD_ONCE_INIT;

static void join_names(void)
{
    size_t used = 0;
    for (int i = 0; rsv__colormaps[i].name && used < sizeof names_joined; i++)
        used += (size_t)snprintf(names_joined + used, sizeof names_joined - used, "%s%s",
                                 i ? ", " : "", rsv__colormaps[i].name);
}

const char *rsv_colormap_names(void)
{
    pthread_once(&names_once, join_names);
    return names_joined;
}
