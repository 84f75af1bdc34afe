/* view_file.h — `--view FILE`: the settings of a view saved in a PNG's `rsv:view` chunk or
 * in the viewer's JSON, read before the flags so that flags win. */
#ifndef RSV_CLI_VIEW_FILE_H
#define RSV_CLI_VIEW_FILE_H

#include "render_options.h"

/* Reads the view of `path` (a PNG with an rsv:view chunk, or a JSON view object) into the
 * settings and ro's view_* members. Returns 0, or the exit status after printing one line
 * that names the file and the member at fault. */
int view_file_apply(const char *cmd, const char *path, field_options *fo, render_options *ro);

#endif
