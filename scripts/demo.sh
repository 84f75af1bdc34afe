#!/usr/bin/env bash
# The demo: simulate the film-small experiment, then describe it with rsv info.
# Usage: scripts/demo.sh RSV_BINARY OUT_DIR
set -euo pipefail
rsv=${1:-build/rsv}
out=${2:-demo}
mkdir -p "$out"
echo "== rsv simulate: a thin film on a Pilatus detector (film-small preset)"
"$rsv" simulate --preset film-small -o "$out/film-small.h5"
echo
echo "== rsv info: what the file holds"
"$rsv" info "$out/film-small.h5"
if [ -f ../shared/data/au111-34idc.h5 ]; then
  echo
  echo "== rsv info: a real measurement, the Au(111) Bragg peak from APS 34-ID-C"
  "$rsv" info ../shared/data/au111-34idc.h5
fi
echo
echo "Demo files are in $out/. Rendering (rsv render) and the browser viewer (rsv serve)"
echo "are not built yet: see the open issues."
