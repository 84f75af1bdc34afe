/* test_api_c99.c — the public header compiles as C99 -pedantic and links. */
#include <stdio.h>
#include <string.h>

#include "rsv.h"

int main(void)
{
    rsv_dataset *ds = rsv_dataset_create(NULL);
    int ok = ds != NULL && rsv_dataset_count(ds) == 0 &&
             strcmp(rsv_version_string(), RSV_VERSION_STRING) == 0;
    rsv_dataset_free(ds);
    printf("test_api_c99: %s\n", ok ? "ok" : "FAILED");
    return ok ? 0 : 1;
}
