#!/usr/bin/env bash
# The demo: simulate the film-small experiment, describe it, cut it, render it; then render
# the real measurements (../shared/data, or the repository's crops in data/ without it).
# Usage: scripts/demo.sh RSV_BINARY OUT_DIR
set -euo pipefail
rsv=${1:-build/rsv}
out=${2:-demo}
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
echo "== rsv simulate: a thin film on a Pilatus detector (film-small preset)"
"$rsv" simulate --preset film-small -o "$out/film-small.h5"
echo
echo "== rsv info: what the file holds"
"$rsv" info "$out/film-small.h5"
echo
echo "== rsv slice: the Qx-Qz plane through the rod"
"$rsv" slice "$out/film-small.h5" --threshold 10 --origin -0.1,0,2.9 --u 0.2,0,0 --v 0,0,0.4 \
  --size 300x600 -o "$out/film-small-slice.png"
echo
echo "== rsv render: the whole map, annotated"
"$rsv" render "$out/film-small.h5" --threshold 10 --tf "$here/docs/examples/film-tf.txt" \
  --size 800x800 --annotate -o "$out/film-small.png"
echo
echo "== rsv render with no settings: each one chosen from the data, and printed as flags"
"$rsv" render "$out/film-small.h5" -o "$out/film-small-default.png"
# The real measurements: the full files of ../shared/data where they are, else the
# repository's crops of them (data/README.md)
zr="$here/../shared/data/zr-dac-1idc.h5"
[ -f "$zr" ] || zr="$here/data/zr-crop.h5"
au="$here/../shared/data/au111-34idc.h5"
[ -f "$au" ] || au="$here/data/au111-crop.h5"
echo
echo "== the same on a real far-field HEDM rotation (alpha-Zr and diamond anvils, APS 1-ID-C): $zr"
"$rsv" render "$zr" -o "$out/zr-default.png"
echo
echo "== rsv info: a real measurement, the Au(111) Bragg peak from APS 34-ID-C: $au"
"$rsv" info "$au"
echo
echo "== rsv render: the Au(111) peak, its facet streaks and their thickness fringes"
"$rsv" render "$au" -o "$out/au111-default.png"
echo
echo "Open $out/film-small.png, $out/film-small-default.png, $out/film-small-slice.png,"
echo "$out/zr-default.png and $out/au111-default.png to see the results;"
echo "'rsv render FILE --view IMAGE.png' renders any of them again from the view it carries."
echo "For the interactive viewer run:  $rsv serve $out/film-small.h5 --threshold 10"
echo "and open the address it prints (http://127.0.0.1:8080/) in a browser."
