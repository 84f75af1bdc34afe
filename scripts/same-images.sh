#!/usr/bin/env bash
# same-images.sh — renders one set of cases with two builds of rsv and compares every output
# byte for byte (issue #23: a refactor must not change a single pixel).
#
#   scripts/same-images.sh OLD_REV [NEW_REV]     builds each revision (git worktree + Release
#                                                build under $WORK/REV) and compares them;
#                                                NEW_REV defaults to the working tree's build/
#   scripts/same-images.sh --bins OLD_RSV NEW_RSV  compares two built binaries
#
# Cases: every compositing mode, interpolation (IDW u = 1, 2, 1.5, kriging, anisotropic),
# index (grid, octree, leaf mode), skipping (exact, legacy, none), both CPU paths (the
# image-order lists with a threshold, the march with all samples kept), transparency,
# figures (--annotate), slices with their CSV, probes, ray traces and movie frames, on the
# simulator's film-small and crystal presets and on the real data in ../shared/data (or the
# repository's crops in data/); RSV_NO_AVX512=1 in the environment compares the portable loops.
# Outputs go to $WORK/out-old and $WORK/out-new; the script
# prints one line a case and exits 1 if any output differs.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
WORK=${WORK:-/tmp/rsv-same}
mkdir -p "$WORK"

build_rev() { # REV -> path of its rsv
    local rev=$1 dir="$WORK/src-$1"
    if [ ! -x "$dir/build/rsv" ]; then
        rm -rf "$dir"
        git -C "$here" worktree add -f --detach "$dir" "$rev" >/dev/null 2>&1
        cmake -S "$dir" -B "$dir/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
        cmake --build "$dir/build" -j "$(nproc)" --target rsv >/dev/null 2>&1 ||
            cmake --build "$dir/build" -j "$(nproc)" >/dev/null
    fi
    echo "$dir/build/rsv"
}

if [ "${1:-}" = --bins ]; then
    old=$2 new=$3
else
    [ $# -ge 1 ] || { sed -n 2,16p "$0"; exit 2; }
    old=$(build_rev "$1")
    if [ $# -ge 2 ]; then new=$(build_rev "$2"); else new=$here/build/rsv; fi
fi
old=$(realpath "$old"); new=$(realpath "$new")
[ -x "$old" ] && [ -x "$new" ] || { echo "same-images: $old or $new is not built" >&2; exit 2; }

data=$WORK/data
mkdir -p "$data"
[ -f "$data/film-small.h5" ] || "$old" simulate --preset film-small -o "$data/film-small.h5" >/dev/null
[ -f "$data/crystal.h5" ] || "$old" simulate --preset crystal --frames 48 -o "$data/crystal.h5" >/dev/null
pick() { # the full shared file, else the repository's crop
    if [ -f "$here/../shared/data/$1" ]; then echo "$here/../shared/data/$1"; else echo "$here/data/$2"; fi
}
au=$(pick au111-34idc.h5 au111-crop.h5)
zr=$(pick zr-dac-1idc.h5 zr-crop.h5)
[ -f "$data/points.csv" ] || /usr/bin/python3 - "$data/film-small.h5" "$data/points.csv" <<'PY'
import sys, h5py, numpy as np  # 200 points near the brightest samples (a small offset off each)
d = h5py.File(sys.argv[1], "r")["/entry/data"]
i = np.argsort(d["intensity"][:])[::-1][:20000:100]
p = np.stack([d[a][:][i] for a in ("qx", "qy", "qz")], 1) + 3e-4
np.savetxt(sys.argv[2], p, delimiter=",", fmt="%.9g")
PY
printf '1 0.8 0.5 -1 -0.8 -0.5\n3\n1.1 0.7 0.6 -1.1 -0.7 -0.6\n' >"$data/path.txt"

# NAME|ARGS (OUT is the output's stem; the command runs in the case's directory)
cases=(
  "film-default|render $data/film-small.h5 -o OUT.png --size 160"
  "film-all|render $data/film-small.h5 -o OUT.png --size 160 --threshold 0"
  "film-mip|render $data/film-small.h5 -o OUT.png --size 128 --mode mip"
  "film-sum|render $data/film-small.h5 -o OUT.png --size 128 --mode sum --threshold 0"
  "film-idw2|render $data/film-small.h5 -o OUT.png --size 128 --interp idw2"
  "film-idw15|render $data/film-small.h5 -o OUT.png --size 128 --interp idw:1.5"
  "film-kriging|render $data/film-small.h5 -o OUT.png --size 64 --interp kriging --kriging-max 16"
  "film-aniso|render $data/film-small.h5 -o OUT.png --size 128 --aniso 1,0.2,0,0.2,2,0,0,0,1"
  "film-octree|render $data/film-small.h5 -o OUT.png --size 128 --index octree"
  "film-leaf|render $data/film-small.h5 -o OUT.png --size 96 --index octree --neighbours leaf"
  "film-legacy|render $data/film-small.h5 -o OUT.png --size 128 --skip legacy --index octree"
  "film-none|render $data/film-small.h5 -o OUT.png --size 128 --skip none"
  "film-transparent|render $data/film-small.h5 -o OUT.png --size 128 --transparent --background 0.2,0.3,0.4"
  "film-annotate|render $data/film-small.h5 -o OUT.png --size 240 --annotate"
  "film-median|render $data/film-small.h5 -o OUT.png --size 96 --median"
  "film-trace|render $data/film-small.h5 -o OUT.png --size 64 --trace-ray 32,30 --trace-file OUT.csv"
  "film-slice|slice $data/film-small.h5 -o OUT.png --size 96 --csv OUT.csv"
  "film-probe|probe $data/film-small.h5 --points $data/points.csv"
  "film-movie|movie $data/film-small.h5 --path $data/path.txt -o OUT.mp4 --size 64 --frames-dir OUT.frames"
  "crystal-default|render $data/crystal.h5 -o OUT.png --size 160"
  "crystal-all|render $data/crystal.h5 -o OUT.png --size 128 --threshold 0"
  "crystal-mip|render $data/crystal.h5 -o OUT.png --size 128 --mode mip --index octree"
  "crystal-idw2-none|render $data/crystal.h5 -o OUT.png --size 128 --interp idw2 --skip none"
  "au-default|render $au -o OUT.png --size 200"
  "au-all|render $au -o OUT.png --size 128 --threshold 0"
  "au-kriging|render $au -o OUT.png --size 48 --interp kriging"
  "au-annotate|render $au -o OUT.png --size 256 --annotate"
  "au-slice|slice $au -o OUT.png --size 80"
  "zr-default|render $zr -o OUT.png --size 200"
  "zr-sum|render $zr -o OUT.png --size 128 --mode sum"
  "zr-octree-mip|render $zr -o OUT.png --size 128 --mode mip --index octree"
)

run_all() { # RSV OUTDIR
    local bin=$1 out=$2
    rm -rf "$out"
    mkdir -p "$out"
    for c in "${cases[@]}"; do
        local name=${c%%|*} args=${c#*|}
        mkdir -p "$out/$name"
        (cd "$out/$name" && eval "\"$bin\" ${args//OUT/$name} --quiet" >stdout.txt 2>/dev/null ||
            eval "\"$bin\" ${args//OUT/$name}" >stdout.txt 2>stderr.txt || echo "exit $?" >>stdout.txt)
        rm -f "$out/$name/$name.mp4" # (ffmpeg's container stamps its version; the frames are compared)
    done
}

run_all "$old" "$WORK/out-old"
run_all "$new" "$WORK/out-new"
bad=0
for c in "${cases[@]}"; do
    name=${c%%|*}
    if diff -r -q -x stderr.txt "$WORK/out-old/$name" "$WORK/out-new/$name" >/dev/null; then
        n=$(find "$WORK/out-new/$name" -type f ! -name stderr.txt | wc -l)
        printf 'same     %-18s (%d files)\n' "$name" "$n"
    else
        printf 'DIFFERS  %-18s\n' "$name"
        { diff -r -q -x stderr.txt "$WORK/out-old/$name" "$WORK/out-new/$name" || true; } | sed "s/^/         /" | head -5
        bad=1
    fi
done
[ $bad = 0 ] && echo "same-images: every output equal byte for byte (${#cases[@]} cases)"
exit $bad
