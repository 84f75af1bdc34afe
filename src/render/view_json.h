/* view_json.h — a render's view as JSON, for the `rsv:view` chunk (internal). */
#ifndef RSV_VIEW_JSON_H
#define RSV_VIEW_JSON_H

#include "rsv.h"

/* The keyword of the PNG chunk that holds the view (rsv.h names it for programs). */
#define RSV__VIEW_KEY RSV_VIEW_PNG_KEY

/* The view of a set-up renderer as one line of JSON (free with cJSON_free), or NULL (not
 * set up, out of memory). offset and figure (may be NULL): where the view lies in an
 * annotated figure, and the figure's size; annotation (may be NULL, copied): what the
 * figure draws ("annotation"). */
struct cJSON;
char *rsv__view_json(const rsv_renderer *r, const int offset[2], const int figure[2],
                     const struct cJSON *annotation);

#endif
