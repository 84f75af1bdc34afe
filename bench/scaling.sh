#!/usr/bin/env bash
# scaling.sh — how a whole `rsv render` grows with the work (issue #24), so that a user can
# predict a run: the whole command's time (and its rays' share) against the samples kept,
# 10^5 to 10^8 (the film preset with 1 to 1050 frames of ~95 k samples: the same physics
# and density, a longer rocking scan), and against the image side, 256 to 4096 (all 5.7 M
# film samples). Each point is the median of RUNS whole commands (rsv render --timings); the
# fitted exponent is the least-squares slope of log(time) against log(work).
#   bench/scaling.sh [--rsv build/rsv] [--work /tmp/rsv-scaling] [--runs 3] [--max-frames 1050]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
rsv=$here/build/rsv
work=/tmp/rsv-scaling
runs=3
max_frames=1050
while [ $# -gt 0 ]; do
  case $1 in
    --rsv) rsv=$2; shift ;;
    --work) work=$2; shift ;;
    --runs) runs=$2; shift ;;
    --max-frames) max_frames=$2; shift ;;
    *) echo "bench/scaling.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[ -x "$rsv" ] || { echo "bench/scaling.sh: $rsv not built (run make)" >&2; exit 1; }
mkdir -p "$work"
tf=$here/docs/examples/film-tf.txt
common=(--threshold 0 --radius 0.0036 --step 0.0018 --tf "$tf")

# median NAME CMD...: prints "whole rays samples" of the median of $runs runs
median() {
  for _ in $(seq "$runs"); do
    "$@" --quiet --timings 2>/dev/null |
      sed -n 's/^timings: .* rays \([0-9.]*\) s.* whole \([0-9.]*\) s (\([0-9]*\) samples)/\2 \1 \3/p'
  done | sort -g | awk '{a[NR]=$0} END {print a[int((NR+1)/2)]}'
}
# fit: reads "x t" lines, prints the slope of log t against log x
fit() {
  awk '{x = log($1); y = log($2); n++; sx += x; sy += y; sxx += x * x; sxy += x * y}
       END {if (n > 1) printf "%.2f", (n * sxy - sx * sy) / (n * sxx - sx * sx); else print "n/a"}'
}

echo "RSV scaling: $(nproc) cores, $(date -u +%F), $("$rsv" --version | head -1), $runs runs a point"
echo
echo "| samples kept | frames | whole s | rays s | whole / sample |"
echo "|---:|---:|---:|---:|---:|"
pts_whole=""
pts_rays=""
frame_list=$(printf '%s\n' 1 10 105 1050 "$max_frames" | awk -v m="$max_frames" '$1 <= m' | sort -gu)
for frames in $frame_list; do
  f=$work/film-$frames.h5
  [ -f "$f" ] || "$rsv" simulate --preset film --frames "$frames" -o "$f" >/dev/null 2>&1
  read -r whole rays n < <(median "$rsv" render "$f" "${common[@]}" --size 1024 -o "$work/s.png")
  printf '| %s | %s | %s | %s | %.0f ns |\n' "$n" "$frames" "$whole" "$rays" \
    "$(echo "$whole / $n * 1000000000" | bc -l)"
  pts_whole+="$n $whole"$'\n'
  pts_rays+="$n $rays"$'\n'
done
echo
echo "fitted exponent, samples kept (1024²): whole $(printf '%s' "$pts_whole" | fit), rays $(printf '%s' "$pts_rays" | fit)"
echo
echo "| image side | whole s | rays s |"
echo "|---:|---:|---:|"
film=$work/film-60.h5
[ -f "$film" ] || "$rsv" simulate --preset film -o "$film" >/dev/null 2>&1
side_whole=""
side_rays=""
for side in 256 512 1024 2048 4096; do
  read -r whole rays _ < <(median "$rsv" render "$film" "${common[@]}" --size "$side" -o "$work/s.png")
  printf '| %s | %s | %s |\n' "$side" "$whole" "$rays"
  side_whole+="$side $whole"$'\n'
  side_rays+="$side $rays"$'\n'
done
echo
echo "fitted exponent, image side (5.7 M samples): whole $(printf '%s' "$side_whole" | fit), rays $(printf '%s' "$side_rays" | fit)"
