#!/bin/sh
# The viewer's server (src/server/) is built on the public API: it includes rsv.h, its own
# headers and, of the library's internals, only src/core/error.h (the error record
# and one-line failures every part of librsv reports with). Any other "../" include fails.
set -eu
cd "$(dirname "$0")/../src/server"
found=$(grep -n '#include "\.\./' ./*.c ./*.h | grep -v '"\.\./core/error_internal\.h"' || true)
if [ -n "$found" ]; then
    echo "src/server reaches into the library's internals:" >&2
    echo "$found" >&2
    exit 1
fi
echo "src/server: public API only (and core/error.h)"
