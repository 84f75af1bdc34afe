/* colormap.h — named colormaps as 256-entry tables (internal). */
#ifndef RSV_COLORMAP_H
#define RSV_COLORMAP_H

typedef struct rsv__colormap_entry {
    const char *name;
    const unsigned char (*table)[3];
} rsv__colormap_entry;

/* Terminated by a {NULL, NULL} entry. */
extern const rsv__colormap_entry rsv__colormaps[];

/* The table of `name`, or NULL. */
const unsigned char (*rsv__colormap_find(const char *name))[3];

/* Linear interpolation in the table at s in [0, 1] (clamped): rgb in [0, 1]. */
void rsv__colormap_at(const unsigned char (*table)[3], double s, double rgb[3]);

#endif
