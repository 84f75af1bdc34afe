/* fuzz_config.c — the legacy config.txt parser (conventions §7): any text either parses into
 * settings that keep their promised ranges, or fails with a message naming the file. */
#define _GNU_SOURCE
#include <string.h>

#include "../../src/io/settings.h"
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    FILE *f = fmemopen((void *)data, size, "r");
    if (!f)
        return 0; /* fmemopen refuses size 0 */
    rsv_settings s;
    rsv_settings_init(&s);
    char error[512] = "";
    rsv_status st = rsv__settings_read_stream(&s, f, "config.txt", error, sizeof error);
    fclose(f);
    if (st == RSV_OK)
        fuzz_check_settings(&s);
    else
        FUZZ_CHECK(strncmp(error, "config.txt: ", 12) == 0);
    /* Whatever came before a bad line stays, and stays valid. */
    fuzz_check_settings(&s);
    return 0;
}
