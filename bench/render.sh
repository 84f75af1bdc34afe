#!/usr/bin/env bash
# Render timings (issue #4; the full suite is issue #6): the film preset at 1024x1024 with
# the README's transfer function, threshold 10, r = 2x the in-layer spacing, step r/2.
# Median of 3 runs of the whole `rsv render` command (load + index + render), and the
# render alone as rsv reports it. Usage: bench/render.sh [RSV] [WORKDIR]
set -euo pipefail
rsv=${1:-build/rsv}
work=${2:-/tmp/rsv-bench}
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$work"
[ -f "$work/film.h5" ] || "$rsv" simulate --preset film -o "$work/film.h5" >/dev/null 2>&1
common=("$work/film.h5" --threshold 10 --radius 0.0036 --step 0.0018 --tf "$here/docs/examples/film-tf.txt" --size 1024x1024)
median3() { printf '%s\n' "$@" | sort -g | sed -n 2p; }
ratio() { awk "BEGIN { printf \"%.3f\", $1 / $2 }"; } # (awk, not bc: bc is not on every machine)
echo "machine: $(nproc) cores, $(date -u +%F); film 1024x1024"
printf '%-34s %10s %10s %12s\n' case "render s" "command s" "estimates"
declare -A R
for case in "default (grid, exact skip)|" "no skipping|--skip none" "legacy (octree, legacy skip)|--index octree --skip legacy" \
            "default, 1 thread|--threads 1"; do
  name=${case%%|*}; flags=${case#*|}
  rs=(); cs=(); est=
  for i in 1 2 3; do
    t0=$(date +%s.%N)
    line=$("$rsv" render "${common[@]}" $flags -o "$work/bench.png")
    t1=$(date +%s.%N)
    rs+=("$(echo "$line" | sed -n 's/.* in \([0-9.]*\) s .*/\1/p')")
    cs+=("$(awk "BEGIN { print $t1 - $t0 }")")
    est=$(echo "$line" | sed -n 's/.*rays, \([0-9]*\) estimates.*/\1/p')
  done
  R[$name]=$(median3 "${rs[@]}")
  printf '%-34s %10.3f %10.3f %12s\n' "$name" "${R[$name]}" "$(median3 "${cs[@]}")" "$est"
done
d=${R[default (grid, exact skip)]}
echo "ratios (render time): no-skip/default $(ratio "${R[no skipping]}" "$d")," \
     "legacy/default $(ratio "${R[legacy (octree, legacy skip)]}" "$d")," \
     "1 thread/2 threads $(ratio "${R[default, 1 thread]}" "$d")"
