#!/usr/bin/env bash
# Foundation measurements (issue #2): simulate time, load throughput next to `cat`, and the
# peak RSS of loading. Usage: bench/foundation.sh [RSV] [WORKDIR] [--full]
# --full also simulates and loads the full 121 M-sample sparse preset (3.9 GB of disk).
set -euo pipefail
rsv=${1:-build/rsv}
work=${2:-/tmp/rsv-bench}
full=${3:-}
mkdir -p "$work"

median3() { printf '%s\n' "$@" | sort -g | sed -n 2p; }
calc() { awk "BEGIN { print $* }"; } # (awk, not bc: bc is not on every machine)
secs() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); calc "$t1 - $t0"; }
rss_mb() { /usr/bin/time -f '%M' "$@" 2>&1 >/dev/null | tail -1 | awk '{printf "%.0f", $1/1024}'; }

simulate() { # name preset args...
  local name=$1; shift
  [ -f "$work/$name.h5" ] || "$rsv" simulate "$@" -o "$work/$name.h5" >/dev/null 2>&1
}

echo "machine: $(nproc) cores, $(awk '/MemTotal/{printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(date -u +%F)"
printf '%-34s %10s\n' "case" "median s"
for preset in film-small film; do
  rm -f "$work/sim-$preset.h5"
  t=()
  for i in 1 2 3; do t+=("$(secs "$rsv" simulate --preset "$preset" -o "$work/sim-$preset.h5")"); done
  printf '%-34s %10.3f\n' "simulate $preset" "$(median3 "${t[@]}")"
done
cp "$work/sim-film.h5" "$work/film.h5"
simulate sparse30 --preset sparse --frames 13
if [ "$full" = "--full" ]; then
  t=$(secs "$rsv" simulate --preset sparse -o "$work/sparse.h5")
  printf '%-34s %10.3f\n' "simulate sparse (121 M)" "$t"
fi

echo
printf '%-28s %9s %9s %9s %8s %9s %9s\n' "load (rsv info --no-spacing)" "MB" "cat s" "load s" "ratio" "MB/s" "RSS MB"
for case in "film:0" "sparse30:10" "sparse30-b1e6:10" ${full:+"sparse:10"}; do
  name=${case%%:*}; thr=${case##*:}; file=$name; extra=()
  if [ "$name" = "sparse30-b1e6" ]; then file=sparse30; extra=(--batch-size 1000000); fi
  f="$work/$file.h5"
  mb=$(du -m --apparent-size "$f" | cut -f1)
  c=(); l=()
  for i in 1 2 3; do
    c+=("$(secs cat "$f")")
    l+=("$(secs "$rsv" info --no-spacing --threshold "$thr" "${extra[@]}" "$f")")
  done
  cm=$(median3 "${c[@]}"); lm=$(median3 "${l[@]}")
  rss=$(rss_mb "$rsv" info --no-spacing --threshold "$thr" "${extra[@]}" "$f")
  printf '%-28s %9s %9.3f %9.3f %8.1f %9.0f %9s\n' "$name thr $thr" "$mb" "$cm" "$lm" \
    "$(calc "$lm / $cm")" "$(calc "$mb / $lm")" "$rss"
done
echo
echo "kept-sample memory (16 B a sample); the read block is at most 2^20 samples (36 MB):"
"$rsv" info --no-spacing "$work/film.h5" | grep -E '^(samples|memory)'
"$rsv" info --no-spacing --threshold 10 "$work/sparse30.h5" | grep -E '^(samples|memory)'
