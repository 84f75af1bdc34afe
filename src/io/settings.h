/* settings.h — parsing settings and colour files from streams (internal; the
 * server parses uploaded text with these). */
#ifndef RSV_IO_SETTINGS_H
#define RSV_IO_SETTINGS_H

#include <stdio.h>

#include "rsv.h"

/* rsv_settings_read_config() over an open stream; `name` names it in messages. */
rsv_status rsv__settings_read_stream(rsv_settings *s, FILE *f, const char *name, char *error,
                                     size_t size);

/* rsv_tf_load() over an open stream. */
rsv_status rsv__tf_read_stream(rsv_tf *tf, FILE *f, const char *name, int color_bands);

#endif
