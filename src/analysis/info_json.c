/* info_json.c — what `rsv info --json` prints about a dataset (rsv_dataset_info_json): one
 * JSON object for the CLI and the Python package's Samples.info(). */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rsv.h"

static cJSON *vec3(const double v[3]) { return cJSON_CreateDoubleArray(v, 3); }

char *rsv_dataset_info_json(const rsv_dataset *ds, const rsv_intensity_stats *stats,
                            const rsv_spacing *spacing, const rsv_suggestion *g)
{
    rsv_load_report rep;
    rsv_dataset_report(ds, &rep);
    const rsv_load_report *L = &rep;
    double lo[3], hi[3];
    rsv_dataset_bounds(ds, lo, hi);
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "source", rsv_dataset_source(ds));
    cJSON_AddStringToObject(root, "units", rsv_dataset_units(ds));
    cJSON *samples = cJSON_AddObjectToObject(root, "samples");
    cJSON_AddNumberToObject(samples, "read", (double)L->read);
    cJSON_AddNumberToObject(samples, "kept", (double)L->kept);
    cJSON *dropped = cJSON_AddObjectToObject(samples, "dropped");
    cJSON_AddNumberToObject(dropped, "threshold", (double)L->dropped_threshold);
    cJSON_AddNumberToObject(dropped, "nonfinite", (double)L->dropped_nonfinite);
    cJSON *load = cJSON_AddObjectToObject(root, "load");
    cJSON_AddNumberToObject(load, "seconds", L->seconds);
    cJSON_AddNumberToObject(load, "bytes_read", (double)L->bytes_read);
    cJSON_AddNumberToObject(load, "batches", (double)L->batches);
    cJSON_AddNumberToObject(load, "mb_per_s",
                            L->seconds > 0 ? (double)L->bytes_read / 1e6 / L->seconds : 0.0);
    cJSON_AddNumberToObject(root, "memory_bytes", (double)rsv_dataset_memory(ds));
    cJSON_AddBoolToObject(root, "frames_known", rsv_dataset_has_frames(ds));
    cJSON *bounds = cJSON_AddObjectToObject(root, "bounds");
    cJSON_AddItemToObject(bounds, "lo", vec3(lo));
    cJSON_AddItemToObject(bounds, "hi", vec3(hi));
    cJSON *in = cJSON_AddObjectToObject(root, "intensity");
    cJSON_AddNumberToObject(in, "min", stats->min);
    cJSON_AddNumberToObject(in, "max", stats->max);
    cJSON_AddNumberToObject(in, "mean", stats->mean);
    cJSON *pct = cJSON_AddObjectToObject(in, "percentiles");
    for (int p = 0; p < RSV_PERCENTILE_COUNT; p++) {
        char key[16];
        snprintf(key, sizeof key, "p%g", rsv_percentile_levels()[p]);
        cJSON_AddNumberToObject(pct, key, stats->percentile[p]);
    }
    if (spacing) {
        cJSON *sp = cJSON_AddObjectToObject(root, "spacing");
        cJSON_AddNumberToObject(sp, "in_layer", spacing->in_layer);
        cJSON_AddNumberToObject(sp, "between_layer", spacing->between_layer);
        cJSON_AddStringToObject(sp, "method",
                                spacing->method == RSV_SPACING_FRAMES ? "frames" : "knn");
        cJSON_AddNumberToObject(sp, "probes", (double)spacing->probes);
        cJSON_AddNumberToObject(sp, "suggested_radius", spacing->suggested_radius);
        cJSON_AddNumberToObject(sp, "suggested_step", spacing->suggested_step);
    }
    if (g) {
        cJSON *c = cJSON_AddObjectToObject(root, "chosen");
        cJSON_AddNumberToObject(c, "background", g->background);
        cJSON_AddNumberToObject(c, "background_sigma", g->background_sigma);
        cJSON_AddItemToObject(c, "frame_background",
                              cJSON_CreateDoubleArray(g->frame_background, 2));
        cJSON_AddNumberToObject(c, "threshold", g->threshold);
        cJSON_AddNumberToObject(c, "signal", (double)g->signal);
        cJSON_AddNumberToObject(c, "bright", g->bright);
        cJSON_AddNumberToObject(c, "in_layer", g->spacing.in_layer);
        cJSON_AddNumberToObject(c, "between_layer", g->spacing.between_layer);
        cJSON_AddNumberToObject(c, "radius", g->radius);
        cJSON_AddNumberToObject(c, "step", g->step);
        cJSON_AddNumberToObject(c, "tf_low", g->tf_low);
        cJSON_AddNumberToObject(c, "tf_high", g->tf_high);
        cJSON_AddNumberToObject(c, "feature_size", g->feature_size);
        cJSON_AddNumberToObject(c, "feature_steps", g->feature_steps);
        cJSON *b = cJSON_AddObjectToObject(c, "signal_bounds");
        cJSON_AddItemToObject(b, "lo", vec3(g->lo));
        cJSON_AddItemToObject(b, "hi", vec3(g->hi));
        cJSON_AddNumberToObject(c, "seconds", g->seconds);
    }
    char *text = cJSON_Print(root); /* NULL if any of it ran out of memory */
    cJSON_Delete(root);
    if (!text)
        return NULL;
    char *out = strdup(text); /* the caller frees it with free() */
    cJSON_free(text);
    return out;
}
