#!/bin/sh
# Runs the viewer's end-to-end test: simulates film-small, then node + playwright-core drive
# Debian's Chromium. Usage: run.sh RSV WORKDIR
set -eu
here=$(cd "$(dirname "$0")" && pwd)
rsv=$1
work=$2/e2e
mkdir -p "$work"
[ -d "$here/node_modules/playwright-core" ] || { echo "run.sh: playwright-core missing: run 'make test' (npm install in tests/e2e)" >&2; exit 1; }
[ -x /usr/bin/chromium ] || { echo "run.sh: /usr/bin/chromium missing (scripts/install-deps.sh installs it)" >&2; exit 1; }
[ -f "$work/film-small.h5" ] || "$rsv" simulate --preset film-small -o "$work/film-small.h5" >/dev/null
exec node "$here/viewer.test.mjs" "$rsv" "$work/film-small.h5"
